"""The bottom camera on a gimbal: level whatever the drone's roll and pitch, turning with
its yaw, in the frames, the pad's projection, the camera tier's motion blur and the env."""

import math

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.bench.suites import GROUPS, SUITES
from deckland.sim.vehicle import ATT, POS, RATES
from deckland.sim.world import World, WorldConfig
from deckland.training.config import TrainConfig

from ..helpers import one_drone_world


def _world(texture_folder, gimbal):
    return one_drone_world(texture_folder, gimbal=gimbal)


def _frame(world, rpy, position=(1.0, -0.5, 12.0)):
    world.vehicles.state[0, POS] = position
    world.vehicles.state[0, ATT] = rpy
    return world.image(0).astype(np.float64)


def test_a_gimbal_camera_sees_as_a_level_one_whatever_the_tilt(flat_texture_folder):
    world = _world(flat_texture_folder, gimbal=True)
    level = _frame(world, (0.0, 0.0, 0.4))
    tilted = _frame(world, (0.3, -0.25, 0.4))
    assert np.array_equal(level, tilted)
    # The same tilt turns a body-fixed camera's view: the pad leaves its place.
    fixed = _world(flat_texture_folder, gimbal=False)
    assert np.abs(_frame(fixed, (0.3, -0.25, 0.4)) - _frame(fixed, (0.0, 0.0, 0.4))).max() > 50


def test_a_gimbal_camera_still_turns_with_the_yaw(flat_texture_folder):
    world = _world(flat_texture_folder, gimbal=True)
    axis_down = np.array([0.0, 0.0, -1.0])
    for yaw in (0.0, 1.0, -2.5):
        world.vehicles.state[0, ATT] = (0.2, 0.3, yaw)
        _, rotation = world.camera_pose(0)
        assert np.allclose(rotation[:, 2], axis_down)
        # The image's top (camera −y) points along the drone's heading.
        assert np.allclose(-rotation[:, 1], [math.cos(yaw), math.sin(yaw), 0.0])


def test_the_pad_projects_below_a_tilted_gimbal_drone(flat_texture_folder):
    world = World(1, WorldConfig(command_noise=False, drift=False, gimbal=True))
    env_core_pad = world.pad_pose()[0][0]
    world.vehicles.state[0, POS] = env_core_pad + (0.0, 0.0, 15.0)
    world.vehicles.state[0, ATT] = (0.35, -0.3, 0.7)
    centre, rotation = world.camera_pose(0)
    in_camera = rotation.T @ (env_core_pad - centre)
    # Straight below the lens: on the optical axis, at the pad's depth.
    assert np.allclose(in_camera[:2], 0.0, atol=1e-9) and in_camera[2] == pytest.approx(15.0)


def _euler_rates(rpy, rates):
    """d(roll, pitch, yaw)/dt of ZYX Euler angles for body rates (p, q, r)."""
    roll, pitch, _ = rpy
    p, q, r = rates
    turn = q * math.sin(roll) + r * math.cos(roll)
    return np.array(
        [
            p + turn * math.tan(pitch),
            q * math.cos(roll) - r * math.sin(roll),
            turn / math.cos(pitch),
        ]
    )


@pytest.mark.parametrize("gimbal", [False, True])
def test_the_motion_blur_turns_the_camera_as_its_pose_turns(gimbal):
    world = World(1, WorldConfig(gimbal=gimbal, camera_tier="real"))
    config = world.cameras["bottom"]
    rpy, rates = np.array([0.1, 0.34, 0.5]), np.array([0.8, -0.3, 0.2])
    world.vehicles.state[0, ATT], world.vehicles.state[0, RATES] = rpy, rates
    rotation = config.rotation(rpy)
    motion = world._camera_motion(0, config, rotation, np.array([0, 0, 10.0]), 0.0)
    # The camera's own turn, from its pose a moment later: R(t)ᵀ Ṙ = [ω]×.
    dt = 1e-6
    change = rotation.T @ (config.rotation(rpy + _euler_rates(rpy, rates) * dt) - rotation) / dt
    expected = np.array([change[2, 1], change[0, 2], change[1, 0]])
    assert np.allclose(motion.angular_velocity, expected, atol=1e-4)
    if gimbal:  # a level camera turns about its optical axis alone
        assert np.allclose(motion.angular_velocity[:2], 0.0, atol=1e-4)


def test_in_a_steady_wind_the_gimbal_camera_looks_at_the_point_below_the_drone():
    kwargs = {"textures": "water-train", "platform": "usv-sea-state-0", "wind": 6.0}
    pixels = {}
    for gimbal in (False, True):
        env = gym.make("deckland/Landing-v0", gimbal=gimbal, **kwargs)
        env.reset(seed=3)
        core = env.unwrapped.core
        for _ in range(3):
            env.step(4)  # hover: the drone leans into the wind to hold its place
        below = core.world.uav_position[[0]] * (1, 1, 0)
        below[0, 2] = core.world.surface_height(core.world.uav_position)[0]
        pixels[gimbal] = core.pad_pixels(np.array([0]), below)[0]
        tilt = np.degrees(np.abs(core.world.uav_attitude[0, :2])).max()
        env.close()
    assert tilt > 5.0  # the wind really tilts it
    centre = 41.5
    assert np.allclose(pixels[True], centre, atol=0.5)
    assert np.abs(pixels[False] - centre).max() > 5.0


def test_every_sea_test_has_the_gimbal_and_the_thesis_tests_do_not():
    for suite in GROUPS["sea"]:
        assert all(test.kwargs.get("gimbal") is True for test in SUITES[suite])
    for suite in GROUPS["thesis"]:
        assert not any(test.kwargs.get("gimbal") for test in SUITES[suite])


def test_training_takes_the_gimbal_into_its_world():
    assert TrainConfig(gimbal=True).world_kwargs()["gimbal"] is True
    assert "gimbal" not in TrainConfig().world_kwargs()


def test_a_gimbal_that_is_not_a_flag_is_refused_by_name():
    with pytest.raises(ValueError, match="gimbal"):
        gym.make("deckland/Landing-v0", gimbal="yes")
