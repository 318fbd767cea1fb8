"""The deck-motion predictor: on a sea-state-4 hull it predicts the next seconds of heave
better than holding the last height, and its touchdown rule waits for a quiet deck."""

import math

import numpy as np
import pytest

from deckland.agents.heave import HeavePredictor, land_now, predicted_touchdown
from deckland.sim.platforms import make_platform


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
