"""The last-descent trials behind the deck-following figure: one row per test and
descent, its touchdowns counted, a trace of the range finder over the deck, and a plot."""

import numpy as np

from deckland.agents.hierarchy import FOLLOWING_HOLD_SECONDS
from deckland.bench.suites import SPLITS, sea_landing_tests
from deckland.studies.heave_timing import (
    FOLLOWING_CHOICES,
    HOVER_SECONDS,
    _counts,
    following_markdown,
    following_trial,
    following_trials,
    plot_following,
    touchdown_trial,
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


def test_a_deck_that_rises_into_the_hovering_drone_is_not_counted_as_its_descent():
    """At sea state 5 the deck can rise into the drone hovering at the trial's start height
    (validation seed 3 does, seed 0 does not). That trial ends there, and the last
    descent's counts leave it out: a strike in the hover says nothing of the descent."""
    kwargs = sea_landing_tests("validation", (5,), (0.0,))[0].kwargs
    struck, flown = (
        following_trial(SPLITS["validation"] + k, FOLLOWING_HOLD_SECONDS, True, **kwargs)
        for k in (3, 0)
    )
    assert struck["struck_hovering"] and struck["impact_speed"] > 1.0
    assert struck["trace"][-1, 0] < HOVER_SECONDS  # it ended in the hover
    assert not flown["struck_hovering"] and flown["trace"][-1, 0] > HOVER_SECONDS
    counts = _counts([struck, flown])
    assert counts["struck_hovering"] == 1 and counts["touchdowns"] == 1
    assert counts["over_limit"] == 0  # the strike's hard touch is not the descent's
    assert counts["mean_impact_speed"] == flown["impact_speed"]


def test_the_touchdown_trial_ends_where_the_deck_strikes_the_hovering_drone():
    """The hierarchy's touchdown trial on Landing-v0 hovers its 20 s in 4-s steps: a deck
    that rises into the drone there (validation seed 3 at sea state 5) ends the trial
    before the touchdown, in every timing alike."""
    kwargs = sea_landing_tests("validation", (5,), (0.0,))[0].kwargs
    for settings in (None, {}):
        trial = touchdown_trial(SPLITS["validation"] + 3, settings, **kwargs)
        assert trial["struck_hovering"] and trial["time"] < HOVER_SECONDS
        assert trial["waits"] == 0  # the timer never got to wait
    assert not touchdown_trial(SPLITS["validation"], None, **kwargs)["struck_hovering"]
