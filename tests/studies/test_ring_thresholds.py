"""The touchdown ring detector's threshold study: the pad scores above bare ground."""

from deckland.studies.ring_thresholds import ring_scores, threshold_table


def test_the_pad_scores_above_bare_ground_and_the_table_counts_both_errors():
    scores = ring_scores("train", "static", 1.5, frames=6, seed=50_000)
    assert len(scores["pad"]) == len(scores["ground"]) == 6
    assert scores["pad"].mean() > scores["ground"].mean() + 0.1
    row = {"height": 1.5, "textures": "train", "platform": "static", "threshold": 0.3, **scores}
    table = threshold_table([row])
    assert "| 1.5 | train | static | 6 |" in table
