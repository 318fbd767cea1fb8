"""The last-descent trials behind the deck-following figure: one row per test and
descent, its touchdowns counted, a trace of the range finder over the deck, and a plot."""

import numpy as np

from deckland.studies.heave_timing import (
    FOLLOWING_CHOICES,
    following_markdown,
    following_trials,
    plot_following,
)


def test_each_last_descent_is_counted_traced_and_plotted(tmp_path):
    rows = following_trials("validation", 1, states=(4,), winds=(0.0,), progress=False)
    assert [r["variant"] for r in rows] == list(FOLLOWING_CHOICES)
    for row in rows:
        t, reading, pad = row["trace"].T
        # 10-Hz readings from the hover to the touchdown, the range closing to the deck.
        assert np.all(np.diff(t) > 0) and t[0] < 1.0 and t[-1] > 20.0
        seen = np.isfinite(reading)  # an echo may drop out
        assert reading[seen][-1] < 0.6 < reading[seen][len(t) // 4]
        assert np.ptp(pad) > 0.1  # a sea-state-4 deck heaves
        assert row["landed"] + row["over_limit"] + row["off_pad"] >= 1  # it touched down
    text = following_markdown(rows, "validation")
    assert text.count("| sea state 4 |") == len(FOLLOWING_CHOICES)
    plot_following(rows, "sea state 4", tmp_path / "plot.png")
    assert (tmp_path / "plot.png").stat().st_size > 10_000
