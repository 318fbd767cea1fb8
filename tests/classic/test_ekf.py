"""The deck EKF: convergence on a constant velocity, prediction through a 5 s loss."""

import math

import numpy as np

from deckland.classic.ekf import DeckEKF


def _track(speed=(0.1, -0.05, 0.0), seconds=20.0, hz=50.0, seed=0):
    rng = np.random.default_rng(seed)
    ekf = DeckEKF()
    truth = []
    for k in range(int(seconds * hz)):
        t = k / hz
        p = np.array(speed) * t + np.array([1.0, 2.0, 0.3])
        att = np.array([0.05 * math.sin(1.3 * t), 0.0, 0.4])
        ekf.update(
            t,
            p + rng.normal(0, 0.02, 3),
            att + rng.normal(0, 0.005, 3),
            np.array(speed) + rng.normal(0, 0.02, 3),
        )
        truth.append((t, p))
    return ekf, truth


def test_ekf_converges_on_constant_velocity():
    ekf, truth = _track()
    t, p = truth[-1]
    assert np.linalg.norm(ekf.x[0:3] - p) < 0.02
    assert np.linalg.norm(ekf.x[6:9] - [0.1, -0.05, 0.0]) < 0.02
    assert np.allclose(ekf.P, ekf.P.T)
    assert np.all(np.linalg.eigvalsh(ekf.P) > 0)


def test_ekf_prediction_after_a_5s_loss_stays_within_20cm():
    ekf, truth = _track(seconds=10.0)
    t_obs = 10.0 - 1 / 50.0
    # No odometry for 5 s: extrapolate from the stored estimates.
    predicted_motion = ekf.motion_since(t_obs, t_obs + 5.0)
    true_motion = np.array([0.1, -0.05, 0.0]) * 5.0
    # Bound: 5 s × the velocity error left by 0.02 m/s odometry noise, with margin.
    assert np.linalg.norm(predicted_motion - true_motion) < 0.20
    # Looking up an earlier time stamp returns that instant's estimate.
    past = ekf.estimate_at(5.0)
    assert (
        np.linalg.norm(past[0:3] - (np.array([1.0, 2.0, 0.3]) + np.array([0.5, -0.25, 0]))) < 0.05
    )
