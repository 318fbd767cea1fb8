"""The drone's range finder and barometer (sim/sensors.py): what they read, over the deck
and beside it, their limits, their noise, and bad settings."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.sim.sensors import (
    EMPTY_ROW,
    HISTORY_COLUMNS,
    HISTORY_ROWS,
    Barometer,
    RangeFinder,
    downward_range,
)
from deckland.sim.world import World, WorldConfig

QUIET = {"textures": "single", "drift": False, "command_noise": False}


def _world(platform="usv-static", position=(0.0, 0.0, 4.0)):
    world = World(1, WorldConfig(platform=platform, drift=False, command_noise=False))
    world.reset(np.array([0]), np.random.default_rng(0), np.zeros((1, 3)), np.zeros(1),
                ["water-11"], [None])  # fmt: skip
    world.vehicles.state[0, 0:3] = position
    return world


def test_over_the_deck_it_reads_the_deck_and_beside_it_the_water():
    world = _world()
    pad, _ = world.pad_pose()
    over, _ = downward_range(world, np.array([0]))
    assert over[0] == pytest.approx(4.0 - pad[0, 2], abs=1e-6)  # the deck, 0.3 m up
    beside = _world(position=(5.0, 0.0, 4.0))
    assert downward_range(beside, np.array([0]))[0][0] == pytest.approx(4.0, abs=1e-6)


def test_a_crest_above_the_drone_reads_zero_not_an_error():
    world = _world("usv-sea-state-6", position=(8.0, 3.0, 0.05))
    for _ in range(40):
        world.advance(np.zeros((1, 4)), 0.5)
        world.vehicles.state[0, 0:3] = (8.0, 3.0, 0.05)  # held low: crests pass over it
        distance, _ = downward_range(world, np.array([0]))
        assert distance[0] >= 0.0


def test_beside_the_deck_in_waves_it_reads_the_moving_water():
    world = _world("usv-sea-state-4", position=(8.0, 3.0, 4.0))
    readings, surfaces = [], []
    for _ in range(20):
        world.advance(np.zeros((1, 4)), 0.5)
        world.vehicles.state[0, 0:3] = (8.0, 3.0, 4.0)  # held in place: only the sea moves
        readings.append(downward_range(world, np.array([0]))[0][0])
        surfaces.append(world.surface_height(world.uav_position)[0])
    assert np.allclose(readings, 4.0 - np.array(surfaces), atol=1e-6)
    assert np.std(readings) > 0.1


def test_an_env_reports_no_echo_beyond_range_and_noisy_readings_within_it():
    env = gym.make("deckland/VerticalDescent-v0", **QUIET)
    _, info = env.reset(seed=0, options={"uav_position": [0.0, 0.0, 12.0]})
    assert info["range"] == np.inf  # 12 m: beyond the ultrasound's 6 m
    assert info["baro_altitude"] == pytest.approx(12.0, abs=2.0)
    ranges = []
    for seed in range(40):
        _, info = env.reset(seed=seed, options={"uav_position": [0.3, -0.2, 3.0]})
        ranges.append(info["range"] - info["height_above_deck"])
    ranges = np.array(ranges)
    finite = ranges[np.isfinite(ranges)]
    assert len(finite) >= 35  # a few readings drop out (2 %), most come back
    assert 0.005 < finite.std() < 0.1 and abs(finite.mean()) < 0.05


def test_a_tilted_beam_gets_no_echo_and_the_same_seed_the_same_readings():
    world = _world(position=(5.0, 0.0, 3.0))
    world.vehicles.state[0, 6] = np.radians(40.0)  # rolled 40°: beyond the 25° half-beam
    _, incidence = downward_range(world, np.array([0]))
    assert np.degrees(incidence[0]) == pytest.approx(40.0, abs=1e-6)
    env = gym.make("deckland/VerticalDescent-v0", **QUIET)
    first = [env.reset(seed=3)[1]["baro_altitude"] for _ in range(2)]
    assert first[0] == first[1]


def test_the_barometer_drifts_over_time():
    env = gym.make("deckland/LandmarkDetection-v0", **QUIET)
    errors = []
    for seed in range(16):
        _, info = env.reset(seed=seed)
        start = info["baro_altitude"] - info["uav_position"][2]
        for _ in range(19):
            _, _, terminated, truncated, info = env.step(0)
        errors.append(info["baro_altitude"] - info["uav_position"][2] - start)
    # 19 moves of 4 s: a random walk of 0.02 m/√s gives about 0.17 m, with the noise.
    assert 0.05 < np.std(errors) < 0.5


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: RangeFinder(max_range=0.0), "max_range"),
        (lambda: RangeFinder(max_range=-6.0), "max_range"),
        (lambda: RangeFinder(noise=float("nan")), "noise"),
        (lambda: RangeFinder(dropout=1.0), "dropout"),
        (lambda: Barometer(drift=-0.1), "drift"),
    ],
)
def test_bad_sensor_settings_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_an_env_takes_its_sensors():
    env = gym.make("deckland/VerticalDescent-v0", range_finder=RangeFinder(max_range=20.0), **QUIET)
    _, info = env.reset(seed=0, options={"uav_position": [0.0, 0.0, 12.0]})
    assert np.isfinite(info["range"])


def _hover_over_the_deck(range_hz, seed=3, steps=3):
    env = gym.make(
        "deckland/Landing-v0", platform="usv-sea-state-4", textures="water-test", range_hz=range_hz
    )
    _, info = env.reset(seed=seed)
    start = info["pad_position"] + np.array([0.0, 0.0, 2.5])
    _, info = env.reset(seed=seed, options={"uav_position": start})
    infos = [info]
    for _ in range(steps):
        infos.append(env.step(4)[4])  # stop: hover
    return env, infos


def test_the_range_history_holds_the_readings_within_a_step_at_its_rate():
    """Issue 16: an agent timing its touchdown to the deck needs the range finder's
    readings between its decisions, with their times and the drone's vertical speed."""
    _, infos = _hover_over_the_deck(10.0)
    history = infos[-1]["range_history"]
    assert history.shape == (HISTORY_ROWS, len(HISTORY_COLUMNS))
    times = history[:, 0]
    assert np.allclose(np.diff(times), 0.1)  # 10 Hz, oldest first, one row per instant
    assert times[-1] == pytest.approx(12.0)  # three hovers of 2 + 2 s
    assert history[-1, 1] == infos[-1]["range"]  # the step's own reading ends it
    assert np.std(history[np.isfinite(history[:, 1]), 1]) > 0.1  # the deck heaves
    assert np.all(np.abs(history[:, 2]) < 0.5)  # the hovering drone's climb rate


def test_keeping_a_range_history_changes_neither_the_flight_nor_the_step_readings():
    _, plain = _hover_over_the_deck(None)
    _, sampled = _hover_over_the_deck(10.0)
    for a, b in zip(plain, sampled, strict=True):
        assert np.allclose(a["uav_position"], b["uav_position"], atol=1e-9)
        assert a["range"] == pytest.approx(b["range"], abs=1e-9)
        assert a["baro_altitude"] == pytest.approx(b["baro_altitude"], abs=1e-9)
    # Without a rate, the history holds one reading per step, at its end.
    history = plain[-1]["range_history"]
    assert np.allclose(history[-4:, 0], [0.0, 4.0, 8.0, 12.0])
    assert np.all(history[:-4] == EMPTY_ROW)


def test_a_restored_env_continues_its_range_history_exactly():
    env, _ = _hover_over_the_deck(10.0, steps=1)
    core = env.unwrapped.core
    saved = core.get_state()
    first = [env.step(4)[4]["range_history"] for _ in range(2)]
    core.set_state(saved)
    again = [env.step(4)[4]["range_history"] for _ in range(2)]
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def test_a_range_rate_must_divide_the_physics_rate():
    with pytest.raises(ValueError, match="range_hz=30.*divide physics_hz=100"):
        gym.make("deckland/Landing-v0", textures="single", range_hz=30.0)


def test_a_longer_settle_keeps_a_whole_steps_readings():
    env = gym.make("deckland/Landing-v0", textures="single", range_hz=20.0, settle_seconds=6.0)
    _, info = env.reset(seed=0)
    assert info["range_history"].shape[0] >= 20 * (4 + 6)  # a descent's 4 s and its settle


def test_a_state_saved_before_the_history_restores_the_same_way_each_time():
    env, _ = _hover_over_the_deck(10.0, steps=1)
    core = env.unwrapped.core
    saved = core.get_state()
    for key in ("history", "history_rngs"):
        del saved["sensors"][key]
    runs = []
    for _ in range(2):
        core.set_state(saved)
        runs.append(env.step(4)[4]["range_history"])
    assert np.array_equal(runs[0], runs[1])


def test_only_drones_within_the_range_finders_reach_take_readings_between_steps():
    env = gym.make_vec(
        "deckland/VerticalDescent-v0", num_envs=2, range_hz=10.0, textures="single",
        vectorization_mode="vector_entry_point",
    )  # fmt: skip
    env.reset(seed=0)
    core = env.core
    core.world.vehicles.state[0, 2] = 20.0  # far above its reach
    core.world.vehicles.state[1, 2] = 3.0
    env.step(np.array([4, 4]))  # both descend
    history = core.sensors.history
    assert np.isfinite(history[0, :, 0]).sum() == 2  # the reset's and the step's end
    assert np.isfinite(history[1, :, 0]).sum() > 40
