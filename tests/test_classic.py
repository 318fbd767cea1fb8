"""The classic pipeline: detector, EKF, damped spring, the landing loop, the AR-tracker."""

import math

import numpy as np
import pytest

from deckland.classic.ar_agent import ARTrackerAgent
from deckland.classic.controller import DampedSpringController, SpringParams
from deckland.classic.detector import FiducialDetector
from deckland.classic.ekf import DeckEKF
from deckland.classic.scenario import FlightConfig, fly
from deckland.sim.world import World, WorldConfig


def _aruco_world(position, yaw=0.4, texture="asphalt-11"):
    world = World(
        1,
        WorldConfig(
            platform="static", marker="aruco", camera="ardrone", command_noise=False, drift=False
        ),
    )
    world.reset(
        np.array([0]),
        np.random.default_rng(0),
        np.array([position]),
        np.array([yaw]),
        [texture],
        [None],
    )
    return world


def test_aruco_pose_within_2cm_and_2deg_at_2m():
    world = _aruco_world([0.3, -0.2, 2.01])
    detector = FiducialDetector(world.cameras["bottom"], 0.30)
    pose = detector.detect(world.image(0, "bottom"))
    assert pose is not None
    centre, rotation = world.camera_pose(0, "bottom")
    pad, deck = world.pad_pose()
    true_t = rotation.T @ (pad[0] - centre)
    true_r = rotation.T @ deck[0]
    assert np.linalg.norm(pose.translation - true_t) < 0.02
    angle = math.degrees(math.acos(np.clip((np.trace(pose.rotation @ true_r.T) - 1) / 2, -1, 1)))
    assert angle < 2.0
    assert abs(pose.distance - np.linalg.norm(true_t)) < 0.02


def test_no_detection_without_a_marker():
    world = _aruco_world([25.0, 25.0, 2.0])  # far from the marker: ground only in view
    detector = FiducialDetector(world.cameras["bottom"], 0.30)
    assert detector.detect(world.image(0, "bottom")) is None
    assert detector.detect(np.zeros((240, 320), np.uint8)) is None


def test_detector_bad_input():
    with pytest.raises(ValueError, match="intrinsics"):
        FiducialDetector(None, 0.3)
    camera = World(1).cameras["front"]
    for size in (0.0, -0.3, float("nan")):
        with pytest.raises(ValueError, match="marker_size"):
            FiducialDetector(camera, size)


def test_unknown_scenario():
    with pytest.raises(ValueError, match="usv-roll-pitch"):
        FlightConfig(scenario="aircraft-carrier")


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


@pytest.mark.parametrize("scenario", ["static", "usv-roll-pitch"])
def test_full_landing(scenario):
    result, log = fly(FlightConfig(scenario=scenario, max_seconds=90), seed=1)
    assert result.landed, result
    assert result.touchdown_error < 0.3
    assert "bottom" in log.camera and log.camera[0] == "front"
    assert log.phase[-1] == "touchdown"


def test_ar_tracker_triggers_above_the_pad():
    import gymnasium as gym

    import deckland  # noqa: F401

    env = gym.make(
        "deckland/LandmarkDetection-v0", textures=["grass-12"], drift=False, command_noise=False
    )
    agent = ARTrackerAgent("detection")
    obs, _ = env.reset(seed=0, options={"uav_position": [0.2, -0.3, 20.01], "uav_yaw": 0.0})
    assert agent.act(obs) == 4
    obs, _ = env.reset(seed=0, options={"uav_position": [3.0, 1.0, 20.01], "uav_yaw": 0.0})
    assert agent.act(obs) == 1  # the pad is behind: go backward


def test_ar_tracker_descent_measures_offsets_with_the_altimeter():
    import gymnasium as gym

    import deckland  # noqa: F401
    from deckland.agents.expert import body_offsets

    env = gym.make("deckland/VerticalDescent-v0", textures=["grass-12"], drift=False)
    agent = ARTrackerAgent("descent")
    for height, dx in ((2.4, 0.6), (8.0, 1.5)):
        obs, info = env.reset(seed=0, options={"uav_position": [dx, 0.3, height], "uav_yaw": 0.0})
        agent.reset()
        agent.observe(info)
        measured = agent.offset(obs[-1])
        true = body_offsets(info["offset"], info["uav_yaw"])[0] * [1, -1]  # (forward, right)
        # Within a pixel's ground footprint plus a little (0.04 m at 2.4 m, 0.14 m at 8 m).
        assert measured is not None and np.all(np.abs(measured - true) < 0.25), (measured, true)
