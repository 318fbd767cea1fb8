"""The deck-motion predictor: on a sea-state-4 hull it predicts the next seconds of heave
better than holding the last height, its touchdown rule waits for a quiet deck, and the
hierarchy's touchdown timed by it lands later and softer than landing at once."""

import math

import numpy as np
import pytest

from deckland.agents.heave import HeavePredictor, HeaveTimer, land_now, predicted_touchdown
from deckland.sim.platforms import make_platform
from deckland.studies.heave_timing import touchdown_trial


def _heave(seed: int, seconds: float, dt: float = 0.1):
    hull = make_platform("usv-sea-state-4", 1, (2.0, 2.0))
    hull.reset(np.array([0]), np.random.default_rng(seed))
    t = np.arange(0.0, seconds, dt)
    return t, np.array([hull.pose(s)[0][0, 2] for s in t])


def test_it_predicts_sea_state_4_heave_better_than_holding_the_last_height():
    errors, held = [], []
    for seed in range(6):
        t, z = _heave(seed, 64.0)
        noisy = z + np.random.default_rng(seed).normal(0.0, 0.02, len(z))  # a range finder
        predictor = HeavePredictor()
        now = int(60.0 / 0.1)
        for s, h in zip(t[:now], noisy[:now], strict=True):
            predictor.add(s, h)
        fit = predictor.fit()
        ahead = slice(now, now + 30)  # the next 3 s: a touchdown from about 1.5 m
        errors.append(np.sqrt(np.mean((fit.height(t[ahead]) - z[ahead]) ** 2)))
        held.append(np.sqrt(np.mean((noisy[now - 1] - z[ahead]) ** 2)))
    assert np.mean(errors) < 0.75 * np.mean(held), (np.mean(errors), np.mean(held))


def test_no_fit_before_enough_of_the_deck_has_been_seen():
    predictor = HeavePredictor(min_span=20.0)
    for s in np.arange(0.0, 10.0, 0.1):
        predictor.add(s, math.sin(s))
    assert predictor.fit() is None
    assert land_now(predictor.fit(), 10.0, 0.5, 2.5, 1.0)  # a calm deck needs no timing
    with pytest.raises(ValueError, match="in time order"):
        predictor.add(5.0, 0.0)


def test_the_touchdown_rule_waits_while_the_deck_rises_to_meet_the_drone():
    # A deck heaving 0.8 m at 8 s below a drone hovering 1.2 m above its mean.
    predictor = HeavePredictor()
    omega = 2 * math.pi / 8.0
    for s in np.arange(0.0, 40.0, 0.1):
        predictor.add(s, 0.8 * math.sin(omega * s) - 1.2)
    fit = predictor.fit()
    impacts = {}
    for start in np.arange(40.0, 48.0, 0.5):
        impacts[start] = predicted_touchdown(fit, start, 0.5)[1]
        true_contact = start + predicted_touchdown(fit, start, 0.5)[0]
        true_impact = 0.5 + 0.8 * omega * math.cos(omega * true_contact)
        assert impacts[start] == pytest.approx(true_impact, abs=0.1)
    hardest = max(impacts, key=impacts.get)
    softest = min(impacts, key=impacts.get)
    assert impacts[hardest] > 1.0 > 0.8 > impacts[softest]
    assert not land_now(fit, hardest, 0.5, 2.5, 1.0)
    assert land_now(fit, softest, 0.5, 2.5, 1.0)


def test_a_held_descent_hovers_between_holds_and_a_deck_that_meets_it_then_closes_alone():
    """hold and period: the continuous landing's set-points descend for 2 s of every 4 and
    hover for the rest, so a deck met in a hover closes at its own speed; the touchdown
    rule then times a different start than for a descent to contact."""
    predictor = HeavePredictor()
    omega = 2 * math.pi / 8.0
    for s in np.arange(0.0, 40.0, 0.1):
        predictor.add(s, 0.8 * math.sin(omega * s) - 1.2)
    fit = predictor.fit()
    met, differs = set(), False
    for start in np.arange(40.0, 48.0, 0.25):
        after, impact = predicted_touchdown(fit, start, 0.5, hold=2.0, period=4.0)
        contact = start + after
        descended = (after // 4.0) * 2.0 + min(after % 4.0, 2.0)
        deck = 0.8 * math.sin(omega * contact) - 1.2
        assert -0.5 * descended == pytest.approx(deck, abs=0.05)
        descending = after % 4.0 < 2.0
        met.add("descending" if descending else "hovering")
        deck_speed = 0.8 * omega * math.cos(omega * contact)
        assert impact == pytest.approx(deck_speed + 0.5 * descending, abs=0.1)
        differs |= land_now(fit, start, 0.5, 2.5, 1.0) != land_now(
            fit, start, 0.5, 2.5, 1.0, hold=2.0, period=4.0
        )
    assert met == {"descending", "hovering"} and differs
    timer = HeaveTimer(hold=2.0, period=4.0)
    assert (timer.hold, timer.period) == (2.0, 4.0)
    for bad in ({"hold": 2.0}, {"hold": 5.0, "period": 4.0}, {"hold": -1.0, "period": 4.0}):
        with pytest.raises(ValueError, match="a held descent needs 0 < hold <= period"):
            HeaveTimer(**bad)


def _history(times, ranges, climbs):
    return {"range_history": np.column_stack([times, ranges, climbs])}


def test_the_timer_follows_the_deck_while_the_drone_itself_descends():
    """Heights are the drone's dead-reckoned height minus the range, so the drone's own
    descent does not show up as deck motion."""
    timer = HeaveTimer()
    t = np.arange(0.0, 30.0, 0.1)
    deck = 0.3 * np.sin(2 * math.pi * t / 8.0)
    drone = 6.0 - 0.2 * t  # descending at 0.2 m/s
    for start in range(0, len(t), 40):  # one macro-step's rows at a time
        rows = slice(max(start - 79, 0), start + 1)
        timer.observe(_history(t[rows], drone[rows] - deck[rows], np.full(len(t[rows]), -0.2)))
    heights = np.asarray(timer.predictor.heights)
    assert heights.std() == pytest.approx(deck[: len(heights)].std(), rel=0.1)
    assert timer.moving and timer.step_seconds == pytest.approx(4.0)


def test_the_timer_starts_again_after_a_gap_and_lands_at_once_on_a_calm_deck():
    timer = HeaveTimer()
    timer.observe(_history([0.0, 0.1, 0.2], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]))
    timer.observe(_history([5.0], [2.0], [0.0]))  # above reach: one row per step
    assert len(timer.predictor.heights) == 1
    calm = np.arange(5.1, 10.0, 0.1)  # too short a series to fit
    timer.observe(_history(calm, np.full(len(calm), 2.0), np.zeros(len(calm))))
    assert timer.predictor.fit() is None and not timer.moving and timer.land_now()
    heaving = HeaveTimer()  # a deck heaving 0.3 m, seen too briefly to fit: wait
    t = np.arange(0.0, 10.0, 0.1)
    heaving.observe(_history(t, 2.0 - 0.3 * np.sin(2 * math.pi * t / 8), np.zeros(len(t))))
    assert heaving.predictor.fit() is None and heaving.moving and not heaving.land_now()


def _touchdown(seed: int, timed: bool):
    trial = touchdown_trial(
        seed, {} if timed else None, platform="usv-sea-state-4", textures="water-train"
    )
    return trial["impact_speed"], trial["time"], trial["waits"]


def test_the_heave_timed_touchdown_lands_later_and_softer_than_landing_at_once():
    """Issue 16: on fixed sea-state-4 cases (seeds 0-11) the hierarchy's touchdown, timed to
    the deck's predicted heave, breaks the 1 m/s limit less often than the same hierarchy
    landing as soon as it is centred; where landing at once broke it, the timed touchdown
    comes later, none harder (within 0.05 m/s) and softer on average."""
    at_once = np.array([_touchdown(seed, timed=False) for seed in range(12)])
    timed = np.array([_touchdown(seed, timed=True) for seed in range(12)])
    hard = at_once[:, 0] > 1.0
    assert hard.sum() >= 3 and (timed[:, 0] > 1.0).sum() < hard.sum()
    assert np.all(timed[hard, 0] <= at_once[hard, 0] + 0.05)  # none harder
    assert timed[hard, 0].mean() < at_once[hard, 0].mean() - 0.05  # softer
    assert timed[hard, 1].mean() > at_once[hard, 1].mean() + 2.0  # later, by seconds
    assert timed[:, 2].sum() >= 1  # the timer itself held a touchdown back


def test_on_a_calm_sea_the_timed_touchdown_lands_as_at_once():
    """Sea state 0 and 1: the heights the timer sees spread less than its calm bound, so
    the touchdown neither steps down nor waits."""
    for state in (0, 1):
        kwargs = {"platform": f"usv-sea-state-{state}", "textures": "water-train"}
        at_once = touchdown_trial(0, None, **kwargs)
        timed = touchdown_trial(0, {}, **kwargs)
        assert timed["waits"] == 0
        assert timed["time"] == pytest.approx(at_once["time"])
        assert timed["impact_speed"] == pytest.approx(at_once["impact_speed"])
