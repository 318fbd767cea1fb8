"""Wind (issue 15): Dryden turbulence, steady-wind hover drift, ground effect, seeded
streams, bad input, calm runs unchanged and windy envs restored exactly."""

import json
import math
from functools import cache
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from deckland.envs.tasks import TASKS
from deckland.sim.vehicle import (
    DRIFT_STREAM,
    EPISODE_KEY,
    WIND_STREAM,
    VehicleConfig,
    Vehicles,
    _uniform,
    sample_wind,
)
from deckland.sim.wind import (
    MEAN,
    WindConfig,
    dryden_low_altitude,
    ground_effect,
    steady_drift,
)
from deckland.sim.world import World, WorldConfig
from deckland.studies.wind import hover_drift

from ..envs.test_envs import _same

SPEED = 6.0
FOOT = 0.3048
G = 9.81


def _dryden(height: float) -> dict[str, tuple[float, float]]:
    """σ and L (m/s, m) per axis from MIL-F-8785C's low-altitude formulas, written out
    again here so that the test does not read the code it checks."""
    h = height / FOOT
    f = 0.177 + 0.000823 * h
    sigma_w = 0.1 * SPEED
    sigma_u = sigma_w / f**0.4
    length_u = h / f**1.2 * FOOT
    return {"u": (sigma_u, length_u), "v": (sigma_u, length_u), "w": (sigma_w, h * FOOT)}


def _one_over_e_lag(x: np.ndarray, dt: float) -> float:
    """Seconds at which the autocorrelation of ``x`` first falls to 1/e (interpolated)."""
    x = x - x.mean()
    spectrum = np.fft.rfft(x, 2 * len(x))
    r = np.fft.irfft(spectrum * np.conj(spectrum))[: len(x)]
    r /= r[0]
    k = int(np.argmax(r < math.exp(-1.0)))
    return dt * (k - 1 + (r[k - 1] - math.exp(-1.0)) / (r[k - 1] - r[k]))


@cache
def _turbulence_statistics(height: float, dt: float, every: int, n: int):
    """σ (m/s) and 1/e lag × airspeed (m) per axis of the turbulence a drone hovering at
    ``height`` feels, drawn by the integrator's own wind step (gusts off)."""
    vehicles = Vehicles(1, wind=WindConfig(SPEED, gusts=False))
    vehicles.reset(np.array([0]), np.zeros((1, 3)), np.zeros(1), np.array([3], np.uint64))
    mean = vehicles.wind[0, MEAN].copy()
    air = sample_wind(
        vehicles.wind[0].copy(), vehicles.aero, vehicles.seeds[0], height, np.zeros(3), dt, every, n
    )
    e = mean / SPEED
    gust = air - [mean[0], mean[1], 0.0]
    axes = {
        "u": gust[:, :2] @ e,
        "v": gust[:, :2] @ np.array([-e[1], e[0]]),
        "w": gust[:, 2],
    }
    # A hovering drone's airspeed is the mean wind's speed.
    return {name: (x.std(), _one_over_e_lag(x, dt) * SPEED) for name, x in axes.items()}


# (height m, axis, step s, turbulence steps per sample, samples): a step short against the
# correlation time τ = L / V, and 2e6 samples, 1e4 to 1e5 τ of data. The w axis at 5 m is
# sampled as the integrator runs it at 100 Hz: stepped every 4th physics step, held between.
DRYDEN_CASES = [
    (20.0, "u", 0.1, 1, 2_000_000),
    (20.0, "v", 0.1, 1, 2_000_000),
    (20.0, "w", 0.04, 1, 2_000_000),
    (5.0, "u", 0.1, 1, 2_000_000),
    (5.0, "v", 0.1, 1, 2_000_000),
    (5.0, "w", 0.01, 4, 2_000_000),
]


@pytest.mark.parametrize(("height", "axis", "dt", "every", "n"), DRYDEN_CASES)
def test_dryden_turbulence_has_the_model_intensity_and_length_scale(height, axis, dt, every, n):
    """The tolerance is four standard errors of a first-order Gauss–Markov process of
    correlation time τ sampled for T = n·dt: the sample σ has a relative standard error of
    √(τ / 2T) (its variance's is √(2τ/T)), and the autocorrelation at lag τ one of
    √((1 − 3e⁻²) τ / T) (Bartlett), which the slope e⁻¹/τ there turns into e times that
    on the 1/e lag. At 20 m (u: τ = 19 s, T = 2e5 s) that is 2.8 % on σ and 8 % on L."""
    sigma, length = _dryden(height)[axis]
    tau, duration = length / SPEED, n * dt
    measured_sigma, measured_length = _turbulence_statistics(height, dt, every, n)[axis]
    sigma_tolerance = 4 * math.sqrt(tau / (2 * duration))
    length_tolerance = 4 * math.e * math.sqrt((1 - 3 * math.exp(-2)) * tau / duration)
    assert measured_sigma == pytest.approx(sigma, rel=sigma_tolerance)
    assert measured_length == pytest.approx(length, rel=length_tolerance)


def test_dryden_model_values_at_20_and_5_m():
    """The figures the docs quote: σ_u 1.08 and 1.16 m/s, L_u 116 and 36.6 m at 6 m/s."""
    at_20, at_5 = _dryden(20.0), _dryden(5.0)
    assert at_20["u"] == pytest.approx((1.078, 116.1), rel=1e-3)
    assert at_5["u"] == pytest.approx((1.165, 36.57), rel=1e-3)
    assert at_20["w"] == pytest.approx((0.6, 20.0)) and at_5["w"] == pytest.approx((0.6, 5.0))
    for height in (5.0, 20.0):
        sigma_u, sigma_w, length_u, length_w = dryden_low_altitude(height, SPEED)
        model = _dryden(height)
        assert (sigma_u, length_u) == pytest.approx(model["u"], rel=1e-12)
        assert (sigma_w, length_w) == pytest.approx(model["w"], rel=1e-12)
    # Below 10 ft the low-altitude model is held at its 10-ft values.
    assert dryden_low_altitude(1.0, SPEED) == dryden_low_altitude(10 * FOOT, SPEED)


def test_gusts_are_one_minus_cosine_bumps_of_the_drawn_size_at_random_times():
    """MIL-F-8785C's v_m/2 (1 − cos(π x / d_m)) up to v_m over d_m, then back down over
    d_m; peaks 0.2–0.4 W, d_m 5–30 m (at 6 m/s: 1.7–10 s in all), 20 s apart on average."""
    config = WindConfig(SPEED, turbulence=False)
    vehicles = Vehicles(1, wind=config)
    vehicles.reset(np.array([0]), np.zeros((1, 3)), np.zeros(1), np.array([8], np.uint64))
    mean = vehicles.wind[0, MEAN].copy()
    dt, n = 0.01, 2_000_000
    air = sample_wind(vehicles.wind[0].copy(), vehicles.aero, vehicles.seeds[0], 10.0,
                      np.zeros(3), dt, 1, n)  # fmt: skip
    along = air[:, :2] @ (mean / SPEED) - SPEED
    assert np.allclose(air[:, :2] - np.outer(along + SPEED, mean / SPEED), 0.0, atol=1e-9)
    assert along.min() >= -1e-12 and np.all(air[:, 2] == 0.0)
    edges = np.flatnonzero(np.diff((along > 1e-9).astype(int)))
    starts, ends = edges[::2] + 1, edges[1::2] + 1
    gaps = []
    for k, (start, end) in enumerate(zip(starts, ends, strict=False)):
        bump = along[start:end]
        duration = (end - start + 1) * dt
        length = duration * SPEED / 2
        assert 0.2 * SPEED <= bump.max() <= 0.4 * SPEED
        assert 5.0 - 0.1 <= length <= 30.0 + 0.1
        x = (np.arange(1, end - start + 1)) * SPEED * dt  # air travelled into the gust
        shape = 0.5 * bump.max() * (1 - np.cos(np.pi * x / length))
        assert np.allclose(bump, shape, atol=0.02 * bump.max())
        if k + 1 < len(starts):
            gaps.append((starts[k + 1] - end) * dt)
    # About n dt / (20 s + 5.8 s) ≈ 775 gusts: their mean wait is 20 s within 4 standard
    # errors of an exponential's mean (20 s / √775 each).
    assert len(gaps) > 600
    assert np.mean(gaps) == pytest.approx(config.gust_interval, rel=4 / math.sqrt(len(gaps)))


def _bisect(f, low: float, high: float) -> float:
    for _ in range(80):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if f(middle) < 0 else (low, middle)
    return 0.5 * (low + high)


def test_without_the_integral_term_a_hovering_drone_drifts_as_drag_and_controller_predict():
    """No integral term: in a steady wind W the velocity loop settles where its tilt's
    thrust balances the drag d (W − v). In the heading frame the tilt gives g tan(pitch)
    forwards and −g tan(roll) / cos(pitch) sideways, with pitch = −kp v_x / g and
    roll = kp v_y / g, so each component of v solves one equation."""
    config = VehicleConfig(velocity_ki=0.0)
    kp, d = config.velocity_kp, config.drag
    steady = WindConfig(SPEED, turbulence=False, gusts=False)
    v = Vehicles(1, config, noise=False, drift=False, wind=steady)
    v.reset(np.array([0]), np.array([[0.0, 0.0, 20.0]]), np.array([0.7]), np.array([11], np.uint64))
    floor = np.full(1, -1e3)  # nothing below: no ground effect
    v.advance(np.zeros((1, 4)), 30.0, floor)
    start = v.position[0].copy()
    v.advance(np.zeros((1, 4)), 20.0, floor)
    drift = (v.position[0] - start) / 20.0

    wind = v.wind[0, MEAN]
    yaw = v.attitude[0, 2]
    heading = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    wx, wy = heading @ wind
    vx = _bisect(lambda x: G * math.tan(kp * x / G) - d * (wx - x), min(0, wx), max(0, wx))
    pitch = -kp * vx / G
    vy = _bisect(
        lambda y: G * math.tan(kp * y / G) / math.cos(pitch) - d * (wy - y), min(0, wy), max(0, wy)
    )
    predicted = heading.T @ [vx, vy]

    assert abs(drift[2]) < 1e-3  # it holds its height
    assert np.linalg.norm(drift[:2] - predicted) < 0.002 * np.linalg.norm(predicted)
    # Downwind, at about a tenth of the wind: d W / (kp + d) for small tilts.
    cosine = drift[:2] @ wind / (np.linalg.norm(drift[:2]) * SPEED)
    assert math.degrees(math.acos(min(1.0, cosine))) < 2.0
    assert np.linalg.norm(drift[:2]) == pytest.approx(d * SPEED / (kp + d), rel=0.05)
    assert np.linalg.norm(drift[:2]) == pytest.approx(steady_drift(SPEED), rel=0.01)


def _steady_hover(speed: float, along_heading: bool) -> tuple[np.ndarray, np.ndarray]:
    """The default drone's hover drift (m/s) and the mean wind, in a steady wind of
    ``speed``; with ``along_heading`` it faces straight into the wind."""
    v = Vehicles(1, noise=False, drift=False, wind=WindConfig(speed, turbulence=False, gusts=False))
    v.reset(np.array([0]), np.array([[0.0, 0.0, 20.0]]), np.array([0.7]), np.array([11], np.uint64))
    wind = v.wind[0, MEAN].copy()
    if along_heading:
        v.state[0, 8] = math.atan2(-wind[1], -wind[0])
    floor = np.full(1, -1e3)  # nothing below: no ground effect
    v.advance(np.zeros((1, 4)), 40.0, floor)
    start = v.position[0].copy()
    v.advance(np.zeros((1, 4)), 20.0, floor)
    return (v.position[0] - start) / 20.0, wind


def test_the_integral_term_holds_a_hover_in_a_steady_wind_until_the_tilt_cap():
    """With the integral term the loop trims out the drag: in 6 m/s the drone holds its
    place. Facing a 10 m/s wind, holding it needs atan(d W / g) = 0.53 rad of pitch, over
    the 0.5 rad cap, so it drifts downwind where g tan(0.5) = d (W − v)."""
    config = VehicleConfig()
    held, _ = _steady_hover(SPEED, along_heading=False)
    assert np.linalg.norm(held) < 1e-3
    drift, wind = _steady_hover(10.0, along_heading=True)
    predicted = steady_drift(
        10.0, drag=config.drag, ki=config.velocity_ki, max_tilt=config.max_tilt
    )
    assert predicted == pytest.approx(10.0 - G * math.tan(0.5) / config.drag)
    assert drift[:2] @ wind / 10.0 == pytest.approx(predicted, rel=0.01)
    assert abs(drift[2]) < 1e-3


@pytest.mark.parametrize(("speed", "drift"), [(3.0, 0.000), (6.0, 0.000), (10.0, 0.189)])
def test_steady_hover_drift_per_wind_level_as_the_docs_quote(speed, drift):
    measured = hover_drift(speed, turbulence=False, gusts=False, drones=4, seconds=60.0)
    assert measured["along"] == pytest.approx(drift, abs=0.002)
    assert abs(measured["across"]) < 0.05 * drift + 1e-3


def test_ground_effect_follows_cheeseman_bennett():
    radius = 0.1
    assert ground_effect(radius, radius) == pytest.approx(1 / (1 - (1 / 4) ** 2))  # 16/15
    assert ground_effect(2 * radius, radius) == pytest.approx(64 / 63)
    for z in (0.5 * radius, 0.3 * radius, 0.0, -1.0):  # held at its value at R/2
        assert ground_effect(z, radius) == pytest.approx(4 / 3)
    assert ground_effect(20.0, radius) == pytest.approx(1.0, abs=1e-5)


def _thrust_ratio(platform: str, over_deck: bool, height: float, aerodynamics=True) -> float:
    """Thrust over weight in the first physics step of a level drone, at rest, whose
    rotor plane is ``height`` m above the deck or the water under it."""
    world = World(
        1,
        WorldConfig(platform=platform, command_noise=False, drift=False, aerodynamics=aerodynamics),
    )
    world.reset(np.array([0]), np.random.default_rng(2), np.zeros((1, 3)), np.zeros(1),
                ["water-11"], [None])  # fmt: skip
    pad, _ = world.pad_pose()
    xy = pad[0, :2] + (0.0 if over_deck else 8.0)
    surface = pad[0, 2] if over_deck else world.surface_height(np.array([[*xy, 0.0]]))[0]
    world.vehicles.state[0, 0:3] = [*xy, surface + height]  # rotor plane at body height
    world.advance(np.zeros((1, 4)), world.vehicles.dt)
    return (world.vehicles.state[0, 14] + G) / G


@pytest.mark.parametrize(
    ("platform", "over_deck"),
    [("static", True), ("usv-sea-state-3", True), ("usv-sea-state-3", False)],
)
def test_ground_effect_thrust_at_one_rotor_radius(platform, over_deck):
    radius = VehicleConfig().rotor_radius
    assert _thrust_ratio(platform, over_deck, radius) == pytest.approx(16 / 15, rel=1e-9)
    assert _thrust_ratio(platform, over_deck, 2 * radius) == pytest.approx(64 / 63, rel=1e-9)
    assert _thrust_ratio(platform, over_deck, radius, aerodynamics=False) == 1.0


def test_same_seed_same_wind_and_different_seeds_different_directions():
    seeds = np.array([5, 5, 9, 11, 2**40 + 3], np.uint64)
    batch = Vehicles(len(seeds), wind=WindConfig(SPEED))
    batch.reset(np.arange(5), np.tile([0.0, 0.0, 15.0], (5, 1)), np.zeros(5), seeds)
    directions = np.arctan2(batch.wind[:, 1], batch.wind[:, 0])
    assert np.allclose(np.hypot(batch.wind[:, 0], batch.wind[:, 1]), SPEED)
    assert directions[0] == directions[1]
    assert len(np.unique(np.round(directions[1:], 6))) == 4
    single = Vehicles(1, wind=WindConfig(SPEED))
    single.reset(np.array([0]), np.array([[0.0, 0.0, 15.0]]), np.zeros(1), seeds[:1])
    command = np.array([[0.3, -0.2, 0.0, 0.1]])
    for _ in range(3):
        batch.advance(np.repeat(command, 5, 0), 4.0, np.zeros(5))
        single.advance(command, 4.0, np.zeros(1))
    # Turbulence and gusts repeat too, in any batch.
    assert np.array_equal(batch.wind[0], batch.wind[1])
    assert np.array_equal(batch.wind[0], single.wind[0])
    assert np.array_equal(batch.state[0], single.state[0])
    assert not np.array_equal(batch.state[0], batch.state[2])
    # Over many seeds the directions cover the circle.
    many = Vehicles(256, wind=WindConfig(SPEED))
    many.reset(np.arange(256), np.zeros((256, 3)), np.zeros(256), np.arange(256, dtype=np.uint64))
    unit = many.wind[:, MEAN] / SPEED
    assert np.linalg.norm(unit.mean(axis=0)) < 0.15


def test_an_env_seed_repeats_its_wind_and_another_seed_changes_its_direction():
    def mean_wind(seed):
        env = gym.make("deckland/VerticalDescent-v0", textures="single", wind=SPEED)
        env.reset(seed=seed)
        wind = env.unwrapped.core.world.vehicles.wind[0, MEAN].copy()
        _, _, _, _, info = env.step(0)
        return wind, info["uav_position"]

    (wind_a, position_a), (wind_b, position_b) = mean_wind(3), mean_wind(3)
    assert np.array_equal(wind_a, wind_b) and np.array_equal(position_a, position_b)
    assert not np.allclose(mean_wind(4)[0], wind_a)


def _splitmix_inputs(seed: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """The words ``_uniform`` hashes: seed + key · golden ratio, modulo 2**64."""
    golden = np.uint64(0x9E3779B97F4A7C15)
    with np.errstate(over="ignore"):
        return (seed[:, None] + keys[None, :] * golden).ravel()


def test_the_wind_stream_never_reuses_a_noise_or_drift_draw():
    """The drift once took its key from (counter | 2**62) * 4, which wrapped to the noise's
    key: its draws were the noise's. The wind's words (its seed word and keys) must meet
    neither the noise's nor the drift's, in flight or at the episode's start."""
    seeds = np.array([*range(64), 2**62, 2**63 - 1, 2**64 - 1], dtype=np.uint64)
    steps = np.arange(2000, dtype=np.uint64)
    four = (steps[:, None] * np.uint64(4) + np.arange(4, dtype=np.uint64)).ravel()
    eight = (steps[:, None] * np.uint64(8) + np.arange(6, dtype=np.uint64)).ravel()
    episode = EPISODE_KEY + np.arange(8, dtype=np.uint64)
    words = {
        "noise": _splitmix_inputs(seeds, four),
        "drift": _splitmix_inputs(seeds ^ DRIFT_STREAM, four),
        "wind": _splitmix_inputs(seeds ^ WIND_STREAM, np.concatenate([eight, episode])),
    }
    for other in ("noise", "drift"):
        assert not np.intersect1d(words["wind"], words[other]).size, other
    # And the draws themselves are uncorrelated over many drones.
    n = 512
    keys = np.arange(1, n + 1, dtype=np.uint64)
    wind = np.array([_uniform(s ^ WIND_STREAM, np.uint64(0)) for s in keys])
    noise = np.array([_uniform(s, np.uint64(0)) for s in keys])
    drift = np.array([_uniform(s ^ DRIFT_STREAM, np.uint64(0)) for s in keys])
    assert abs(np.corrcoef(wind, noise)[0, 1]) < 0.15
    assert abs(np.corrcoef(wind, drift)[0, 1]) < 0.15


def test_the_wind_leaves_the_command_noise_and_drift_draws_as_they_were():
    def drone(wind):
        v = Vehicles(1, wind=WindConfig(wind))
        v.reset(np.array([0]), np.array([[0.0, 0.0, 10.0]]), np.zeros(1), np.array([7], np.uint64))
        drifts = []
        for _ in range(4):
            v.advance(np.zeros((1, 4)), 3.0, np.zeros(1))
            drifts.append(v.drift[0].copy())
        return np.array(drifts), v.counters.copy()

    (calm_drift, calm_counter), (windy_drift, windy_counter) = drone(0.0), drone(SPEED)
    assert np.array_equal(calm_drift, windy_drift) and np.array_equal(calm_counter, windy_counter)


@pytest.mark.parametrize("bad", [-1.0, -1e-9, float("nan"), float("inf"), 25.0])
def test_bad_wind_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="wind"):
        WindConfig(bad)
    with pytest.raises(ValueError, match="wind"):
        gym.make("deckland/VerticalDescent-v0", textures="single", wind=bad)


@pytest.mark.parametrize("bad", ["3", None, True, [3.0], b"3"])
def test_a_wind_that_is_not_a_number_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="wind must be a number"):
        gym.make("deckland/Landing-v0", textures="single", wind=bad)


@pytest.mark.parametrize("flag", ["turbulence", "wind_gusts", "aerodynamics"])
def test_wind_flags_must_be_booleans(flag):
    with pytest.raises(ValueError, match=flag):
        gym.make("deckland/Landing-v0", textures="single", wind=3.0, **{flag: "yes"})


REFERENCE = json.loads((Path(__file__).parent / "calm_reference.json").read_text())


def _hex(rows) -> np.ndarray:
    return np.array([[float.fromhex(x) for x in row] for row in rows])


def test_calm_drones_fly_bit_for_bit_as_before_the_wind():
    """States saved from the code before the wind: noise, drift and floor contact on."""
    for wind in (None, WindConfig(0.0), WindConfig(0.0, turbulence=False, gusts=False)):
        v = Vehicles(3, noise=True, drift=True, wind=wind)
        v.reset(np.arange(3), np.array([[0.0, 0.0, 10.0], [1.0, -2.0, 3.0], [0.0, 0.0, 0.6]]),
                np.array([0.3, -1.0, 2.0]), np.array([1, 7, 2**40 + 5], np.uint64))  # fmt: skip
        commands = [
            np.array([[0.5, 0, 0, 0], [0, -0.5, -0.5, 0.2], [0.3, 0.3, -0.5, -0.1]]),
            np.zeros((3, 4)),
            np.array([[0, 0, -0.5, 0], [0.5, 0.5, 0, 1.0], [0, 0, 0, 0]]),
        ]
        for command in commands:
            v.advance(command, 4.0, np.full(3, 0.6))
        assert np.array_equal(v.state, _hex(REFERENCE["vehicles"]))


def test_a_calm_world_at_sea_lands_bit_for_bit_as_saved():
    world = World(2, WorldConfig(platform="usv-sea-state-3", wind=WindConfig(0.0)))
    world.reset(np.arange(2), np.random.default_rng(5), np.zeros((2, 3)), np.array([0.1, -2.0]),
                ["water-11"] * 2, [None] * 2)  # fmt: skip
    pad, _ = world.pad_pose()
    world.vehicles.state[:, 0:3] = pad + [[1.0, 0.5, 3.0], [-0.5, 0.2, 1.0]]
    for command in ([0.3, 0, -0.5, 0], [0, 0, -0.5, 0.3], [0, 0, -0.5, 0]):
        world.advance(np.tile(command, (2, 1)), 4.0)
    assert np.array_equal(world.vehicles.state, _hex(REFERENCE["world"]))
    assert world.touched.all()


@pytest.mark.parametrize("env_id", ["deckland/Landing-v0", "deckland/LandingContinuous-v0"])
def test_wind_zero_is_the_default_env_step_for_step(env_id):
    def rollout(**kwargs):
        env = gym.make(env_id, textures="single", platform="usv-sea-state-3", **kwargs)
        obs, info = env.reset(seed=1)
        env.action_space.seed(1)
        trace = [obs, info]
        for _ in range(4):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            trace += [obs, reward, info]
            if terminated or truncated:
                break
        return trace

    default = rollout()
    for kwargs in ({"wind": 0.0}, {"wind": 0, "turbulence": False, "wind_gusts": False}):
        assert all(_same(a, b) for a, b in zip(default, rollout(**kwargs), strict=True))
    assert not all(_same(a, b) for a, b in zip(default, rollout(wind=3.0), strict=True))


def test_a_windy_drone_is_blown_downwind_in_a_landing_env():
    def descend(**kwargs):
        env = gym.make("deckland/VerticalDescent-v0", textures="single", **kwargs)
        _, info = env.reset(seed=2)
        start = info["uav_position"]
        for _ in range(3):  # straight down: any way it goes, the air took it
            _, _, _, _, info = env.step(TASKS["descent"].final_action)
        return info["uav_position"][:2] - start[:2], env.unwrapped.core.world.vehicles.wind[0]

    calm, _ = descend()
    held, _ = descend(wind=6.0)
    windy, wind = descend(wind=10.0)
    assert np.linalg.norm(calm) < 0.5
    # In 6 m/s the trimmed loop holds against the turbulence within a metre or so; 10 m/s
    # is beyond the tilt cap, and its gusts carry the drone away along the mean wind.
    assert np.linalg.norm(held) < 1.5
    assert windy @ wind[MEAN] / 10.0 > 18.0 * steady_drift(10.0, ki=1.0)


def test_at_sea_the_worlds_clock_and_the_drones_physics_steps_stay_together():
    """The floor is re-read in pieces of whole physics steps: after a move the world's
    time is the steps each drone integrated, whatever its height above the waves."""
    world = World(3, WorldConfig(platform="usv-sea-state-4", wind=WindConfig(6.0)))
    world.reset(np.arange(3), np.random.default_rng(1), np.zeros((3, 3)), np.zeros(3),
                ["water-11"] * 3, [None] * 3)  # fmt: skip
    pad, _ = world.pad_pose()
    world.vehicles.state[:, 0:3] = pad + [[0.0, 0.0, 1.2], [3.0, 0.0, 2.7], [0.0, 1.0, 18.0]]
    start = world.vehicles.counters.copy()
    for _ in range(3):
        world.advance(np.tile([0.2, 0.0, 0.0, 0.0], (3, 1)), 2.0)
    steps = world.vehicles.counters - start
    assert np.array_equal(steps, [600, 600, 600])
    assert np.allclose(world.time, steps * world.vehicles.dt, atol=1e-9)
