"""The drone model: displacement of a macro-action, rocking, drift, noise."""

import numpy as np
import pytest

from deckland.sim.vehicle import VehicleConfig, Vehicles, _uniform, normalised_to_setpoints


def _drone(noise=False, drift=False, yaw=0.0):
    v = Vehicles(1, noise=noise, drift=drift)
    v.reset(np.array([0]), np.array([[0.0, 0.0, 10.0]]), np.array([yaw]), np.array([7], np.uint64))
    return v


def test_half_metre_per_second_for_two_seconds_moves_one_metre():
    v = _drone()
    record = np.zeros((1, 200, 6))
    v.advance(np.array([[0.5, 0, 0, 0]]), 2.0, np.zeros(1), record)
    v.advance(np.zeros((1, 4)), 6.0, np.zeros(1))
    assert abs(v.position[0, 0] - 1.0) <= 0.2
    assert abs(v.position[0, 1]) < 1e-6 and abs(v.position[0, 2] - 10.0) < 1e-3
    # It pitches nose-down to accelerate: the camera rocks with it.
    assert record[0, :, 4].max() > 0.05


def test_heading_frame_commands_follow_yaw():
    v = _drone(yaw=np.pi / 2)
    v.advance(np.array([[0.5, 0, 0, 0]]), 2.0, np.zeros(1))
    v.advance(np.zeros((1, 4)), 6.0, np.zeros(1))
    assert abs(v.position[0, 1] - 1.0) <= 0.2 and abs(v.position[0, 0]) < 1e-3


@pytest.mark.parametrize("drift, moves", [(True, True), (False, False)])
def test_drift_moves_a_drone_commanded_to_hover(drift, moves):
    v = _drone(drift=drift)
    v.advance(np.zeros((1, 4)), 20.0, np.zeros(1))
    displacement = np.linalg.norm(v.position[0] - [0.0, 0.0, 10.0])
    assert (displacement > 0.05) == moves
    if not moves:
        assert displacement == 0.0


def test_noise_is_reproducible_per_seed_and_batch_independent():
    a, b = _drone(noise=True, drift=True), _drone(noise=True, drift=True)
    batch = Vehicles(3, noise=True, drift=True)
    batch.reset(
        np.arange(3), np.tile([0.0, 0.0, 10.0], (3, 1)), np.zeros(3), np.array([1, 7, 9], np.uint64)
    )
    cmd = np.array([[0.3, -0.2, 0.1, 0.2]])
    for v in (a, b):
        v.advance(cmd, 7.0, np.zeros(1))
    batch.advance(np.repeat(cmd, 3, 0), 7.0, np.zeros(3))
    assert np.array_equal(a.state, b.state)
    assert np.array_equal(batch.state[1], a.state[0])  # same seed, same path, any batch
    assert not np.array_equal(batch.state[0], a.state[0])


def test_noise_and_drift_have_zero_mean_so_a_hovering_drone_holds_its_place():
    # A numba type promotion once made every draw negative: drones sank 0.025 m/s, drifted
    # backwards and right and turned, all the same way. Over 64 drones and 120 s of hover
    # the means must stay near zero (unbiased noise gives ~0.1 m; the bug gave -4.8 m).
    n = 64
    v = Vehicles(n, noise=True, drift=True)
    v.reset(
        np.arange(n), np.tile([0.0, 0.0, 20.0], (n, 1)), np.zeros(n), np.arange(n, dtype=np.uint64)
    )
    for _ in range(60):
        v.advance(np.zeros((n, 4)), 2.0, np.zeros(n))
    mean_shift = (v.position - [0.0, 0.0, 20.0]).mean(axis=0)
    assert np.all(np.abs(mean_shift) < 0.5), mean_shift
    assert abs(v.state[:, 8].mean()) < 0.2  # yaw
    assert v.position[:, 2].std() > 0.05  # and the drift does move each drone


def test_drift_draws_are_not_the_command_noise_of_the_same_step():
    """The drift once took its key from the step counter, (counter | 2**62) * 4, which wraps
    to counter * 4: every drift was the same step's noise draw scaled. Its own stream now."""
    v = _drone(noise=True, drift=True)
    v.advance(np.zeros((1, 4)), 0.01, np.zeros(1))  # one physics step: the first drift draw
    config = VehicleConfig()
    drift = v.drift[0] / config.drift
    noise_of_step_0 = np.array([_uniform(np.uint64(7), np.uint64(a)) for a in range(4)])
    assert np.all(np.abs(drift) <= 1.0) and np.any(drift != 0.0)
    assert not np.allclose(drift, noise_of_step_0)
    # Over many drones the two draws are uncorrelated.
    n = 256
    batch = Vehicles(n, noise=True, drift=True)
    seeds = np.arange(1, n + 1, dtype=np.uint64)
    batch.reset(np.arange(n), np.tile([0.0, 0.0, 10.0], (n, 1)), np.zeros(n), seeds)
    batch.advance(np.zeros((n, 4)), 0.01, np.zeros(n))
    noise = np.array([_uniform(s, np.uint64(0)) for s in seeds])
    assert abs(np.corrcoef(batch.drift[:, 0], noise)[0, 1]) < 0.2


def test_floor_contact_stops_the_drone():
    v = _drone()
    contact = v.advance(np.array([[0, 0, -0.5, 0]]), 30.0, np.full(1, 2.0))
    assert contact[0] and v.position[0, 2] == pytest.approx(2.0, abs=0.01)


def test_normalised_interface_maps_onto_caps():
    config = VehicleConfig()
    sp = normalised_to_setpoints(np.array([0.5, -1.0, 2.0, 0.9]), config)
    # (roll, pitch, yaw, gaz) → (vx, vy, vz, yaw rate); gaz 0.9 m/s is capped at 0.5.
    assert np.allclose(sp, [-1.0, 0.5, config.max_speed_z, 1.0])


def test_config_rejects_nan_and_slow_physics():
    with pytest.raises(ValueError, match="mass"):
        VehicleConfig(mass=float("nan"))
    with pytest.raises(ValueError, match="physics_hz"):
        VehicleConfig(physics_hz=50.0)
