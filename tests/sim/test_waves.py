"""Irregular seas (sim/waves.py) and the vessel in them: the spectrum's energy and peak,
the deck's motion against the response model, every episode its own sea, bad input."""

import math

import numpy as np
import pytest

from deckland.sim.platforms import SeaStateVessel, make_platform
from deckland.sim.waves import SEA_STATES, HullModel, Sea, hull_response, jonswap

DECK = (1.35, 0.98)


@pytest.mark.parametrize("gamma", [1.0, 3.3])
@pytest.mark.parametrize("state", [2, 4, 6])
def test_the_spectrum_holds_the_sea_states_height_and_peaks_at_its_period(state, gamma):
    hs, tp = SEA_STATES[state]
    omega = np.linspace(1e-3, 30, 300_001)
    spectrum = jonswap(omega, hs, tp, gamma)
    assert 4 * math.sqrt(np.trapezoid(spectrum, omega)) == pytest.approx(hs, rel=0.05)
    assert 2 * math.pi / omega[np.argmax(spectrum)] == pytest.approx(tp, rel=0.01)


def test_the_peak_enhancement_sharpens_the_spectrum_at_the_peak():
    omega = np.array([2 * math.pi / 8.8])
    assert jonswap(omega, 1.88, 8.8, 3.3)[0] > 1.5 * jonswap(omega, 1.88, 8.8, 1.0)[0]


def _predicted_heave_rms(vessel: SeaStateVessel) -> np.ndarray:
    """The response model's RMS heave of each drawn sea: Σ a²/2 |H|² over the components
    (their frequencies all differ, so the cross terms average out)."""
    sea = vessel.sea
    relative = sea.direction - vessel.heading[:, None]
    response = hull_response(sea.k, relative, sea.omega, vessel.hull)["heave"]
    return np.sqrt(np.sum(sea.amplitude**2 / 2 * np.abs(response) ** 2, axis=1))


@pytest.mark.parametrize("state", [3, 5])
def test_the_decks_rms_heave_matches_the_response_model(state):
    n = 8
    vessel = SeaStateVessel(n, DECK, state=state, drift_speed=0.0)
    vessel.reset(np.arange(n), np.random.default_rng(state))
    times = np.arange(0.0, 1800.0, 0.25)
    heights = np.array([vessel.pose(np.full(n, t))[0][:, 2] for t in times])
    simulated = heights.std(axis=0)
    assert simulated == pytest.approx(_predicted_heave_rms(vessel), rel=0.1)
    # A small hull in waves far longer than itself follows the surface: RMS heave ≈ Hs/4.
    assert simulated.mean() == pytest.approx(SEA_STATES[state][0] / 4, rel=0.1)


def test_every_episode_is_its_own_sea_and_a_seed_repeats_it():
    vessel = make_platform("usv-sea-state-4", 2, DECK)
    vessel.reset(np.arange(2), np.random.default_rng(7))
    first = vessel.pose(np.full(2, 30.0))[0]
    assert not np.allclose(first[0], first[1])  # two envs, two seas
    again = make_platform("usv-sea-state-4", 2, DECK)
    again.reset(np.arange(2), np.random.default_rng(7))
    assert np.array_equal(again.pose(np.full(2, 30.0))[0], first)
    # The components' frequencies are drawn inside their bands, so a sea never repeats:
    # no two components share a frequency.
    assert len(np.unique(vessel.sea.omega[0])) == vessel.sea.omega.shape[1] >= 32


def test_long_waves_move_the_hull_with_the_water_and_short_ones_average_out():
    hull = HullModel()
    long_k, short_k = np.array([0.01]), np.array([20.0])  # 630 m and 0.3 m waves
    direction = np.array([0.0])
    long_wave = hull_response(long_k, direction, np.sqrt(9.81 * long_k), hull)
    short_wave = hull_response(short_k, direction, np.sqrt(9.81 * short_k), hull)
    assert abs(long_wave["heave"][0]) == pytest.approx(1.0, abs=0.01)
    assert abs(long_wave["pitch"][0]) == pytest.approx(long_k[0], rel=0.01)  # the slope
    assert abs(short_wave["heave"][0]) < 0.05
    assert abs(hull_response(long_k, direction, np.sqrt(9.81 * long_k), hull)["roll"][0]) < 1e-9


def test_the_water_under_the_drone_rises_and_falls_with_the_waves():
    from deckland.sim.world import World, WorldConfig

    world = World(1, WorldConfig(platform="usv-sea-state-4"))
    world.reset(np.array([0]), np.random.default_rng(0), np.array([[5.0, 0.0, 10.0]]),
                np.zeros(1), ["water-11"], [None])  # fmt: skip
    heights = []
    for _ in range(40):
        world.advance(np.zeros((1, 4)), 0.5)
        heights.append(world.surface_height(np.array([[5.0, 0.0]]))[0])
    assert np.std(heights) > 0.2  # Hs 1.88 m: the surface moves by decimetres


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Sea(1, 9), "unknown sea state"),
        (lambda: Sea(1, 3, spectrum="bretschneider"), "unknown wave spectrum"),
        (lambda: Sea(1, 3, components=8), "at least 32"),
        (lambda: SeaStateVessel(1, DECK, state=3, speed=-1.0), "speed"),
        (lambda: make_platform("usv-sea-state-9", 1, DECK), "unknown platform"),
    ],
)
def test_bad_sea_input_is_refused_with_the_valid_choices(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_landing_on_a_heaving_deck_meets_the_deck_where_it_is_now():
    """The floor is read again every few hundredths of a second at sea: a drone held at
    the deck's height never ends up inside it, however the deck heaves in between."""
    from deckland.sim.world import World, WorldConfig

    world = World(4, WorldConfig(platform="usv-sea-state-5", drift=False, command_noise=False))
    world.reset(np.arange(4), np.random.default_rng(1), np.zeros((4, 3)), np.zeros(4),
                ["water-11"] * 4, [None] * 4)  # fmt: skip
    pad, _ = world.pad_pose()
    world.vehicles.state[:, 0:3] = pad + [0.0, 0.0, 1.0]
    world.vehicles.motors[:] = False  # drop onto the deck
    for _ in range(10):
        world.advance(np.zeros((4, 4)), 0.5)
        pad, _ = world.pad_pose()
        over = world.on_deck(world.uav_position)
        depth = (pad[:, 2] + 0.1) - world.uav_position[:, 2]  # legs 0.1 m: resting height
        assert np.all(depth[over] < 0.15), depth
