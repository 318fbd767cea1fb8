"""The damped-spring controller: the thesis's damping formulas, dead bands, output ranges."""

import math

import numpy as np
import pytest

from deckland.classic.controller import DampedSpringController, SpringParams


def test_damping_coefficients_follow_the_thesis_formulas():
    p = SpringParams()
    assert p.c_rp == pytest.approx(0.65 * 2 * math.sqrt(0.3 * 0.525))
    assert p.c_direct == pytest.approx(2 * math.sqrt(5.0 * 0.525))


def test_dead_bands_send_zero_and_outputs_stay_in_range():
    controller = DampedSpringController()
    inside = controller.compute(
        0.2, {"error": [0.05, -0.08, 0.5, math.radians(3)], "velocity": [0, 0, 0, 0]}
    )
    assert np.all(inside == 0.0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        u = controller.compute(0.2, {"error": rng.normal(0, 5, 4), "velocity": rng.normal(0, 2, 4)})
        assert np.all(u[:3] >= -1) and np.all(u[:3] <= 1)
        assert SpringParams().max_gaz_drop <= u[3] <= SpringParams().max_gaz_rise
    # Forward error → positive pitch (index 1); left error → positive roll (index 0).
    u = controller.compute(0.2, {"error": [2.0, 0.0, 0, 0], "velocity": [0, 0, 0, 0]})
    assert u[1] > 0 and u[0] == 0
