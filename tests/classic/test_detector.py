"""The fiducial detector: ArUco pose within 2 cm and 2° at 2 m, no pose without a marker."""

import math

import numpy as np
import pytest

from deckland.classic.detector import FiducialDetector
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
