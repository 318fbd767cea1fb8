"""What a real drone and vessel can measure: noisy readings, never the ground truth itself.

The classic pipeline sees only these (and its camera images): the drone's velocity,
attitude and height over what is below it, and the vessel's own odometry message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deckland.sim.geometry import euler_to_matrix, matrix_to_euler


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the simulated sensors."""

    velocity: float = 0.03
    """Drone velocity (optical-flow odometry), m/s."""
    attitude: float = 0.005
    """Drone roll/pitch/yaw (IMU + magnetometer), rad."""
    altitude: float = 0.02
    """Height over the surface below (ultrasound), m."""
    vessel_position: float = 0.02
    """Vessel odometry position, m."""
    vessel_attitude: float = 0.005
    """Vessel odometry attitude, rad."""
    vessel_velocity: float = 0.02
    """Vessel odometry velocity, m/s."""


@dataclass
class DroneReadings:
    """The drone's own sensors at one instant."""

    time: float
    velocity_heading: np.ndarray
    """(vx, vy, vz) in the heading frame (yaw-rotated world), m/s."""
    attitude: np.ndarray
    """(roll, pitch, yaw), rad."""
    altitude: float
    """Height of the body over the surface below it (deck, ground or water), m."""


@dataclass
class VesselOdometry:
    """The one message the vessel may send: its own pose and velocity, with noise."""

    time: float
    position: np.ndarray
    """Pad centre in the shared local frame, m."""
    attitude: np.ndarray
    """Deck roll, pitch, yaw, rad."""
    velocity: np.ndarray
    """Pad centre velocity, m/s."""


class Sensors:
    """Noisy readings of world ``i``, drawn from their own generator."""

    def __init__(self, world, i: int = 0, noise: SensorNoise | None = None, seed: int = 0):
        self.world = world
        self.i = i
        self.noise = noise or SensorNoise()
        self.rng = np.random.default_rng(seed)

    def drone(self) -> DroneReadings:
        w, i, n = self.world, self.i, self.noise
        attitude = w.uav_attitude[i]
        yaw = attitude[2]
        c, s = np.cos(yaw), np.sin(yaw)
        v = w.vehicles.velocity[i]
        heading = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
        surface = w.floor_height()[i]
        return DroneReadings(
            time=float(w.time[i]),
            velocity_heading=heading + self.rng.normal(0, n.velocity, 3),
            attitude=attitude + self.rng.normal(0, n.attitude, 3),
            altitude=float(w.uav_position[i, 2] - surface + self.rng.normal(0, n.altitude)),
        )

    def vessel(self) -> VesselOdometry:
        w, i, n = self.world, self.i, self.noise
        position, rotation = w.pad_pose(np.array([i]))
        rpy = matrix_to_euler(rotation[0])
        velocity = w.platform.velocity(w.time[i : i + 1], np.array([i]))[0]
        return VesselOdometry(
            time=float(w.time[i]),
            position=position[0] + self.rng.normal(0, n.vessel_position, 3),
            attitude=rpy + self.rng.normal(0, n.vessel_attitude, 3),
            velocity=velocity + self.rng.normal(0, n.vessel_velocity, 3),
        )


@dataclass(frozen=True)
class RangeFinder:
    """A downward range sensor (default: the AR.Drone 2.0's ultrasound)."""

    max_range: float = 6.0
    """m: no echo from farther (the AR.Drone 2.0's ultrasound reads to about 6 m)."""
    noise: float = 0.01
    """m: standard deviation of each reading, plus ``noise_per_metre`` of the range."""
    noise_per_metre: float = 0.01
    bias: float = 0.02
    """m: each episode's offset is drawn in [−bias, bias]."""
    beam_half_angle: float = 25.0
    """°: no echo when the surface is tilted more than this from square to the beam."""
    dropout: float = 0.02
    """The share of readings that miss their echo anyway."""

    def __post_init__(self) -> None:
        _check(self, ("max_range", "beam_half_angle"), positive=True)
        _check(self, ("noise", "noise_per_metre", "bias"), positive=False)
        if not 0 <= self.dropout < 1:
            raise ValueError(f"RangeFinder.dropout={self.dropout!r} must be a share in [0, 1)")


@dataclass(frozen=True)
class Barometer:
    """A barometric altimeter: height above the still water or ground (z = 0), noisy and
    drifting."""

    noise: float = 0.1
    """m: standard deviation of each reading."""
    drift: float = 0.02
    """m/√s: the random walk of its offset."""
    bias: float = 0.5
    """m: each episode's starting offset is drawn in [−bias, bias]."""
    climb_rate_noise: float = 0.05
    """m/s: standard deviation of the vertical speed that the autopilot estimates from
    the barometer and the accelerometer (in the sensor history beside each range)."""

    def __post_init__(self) -> None:
        _check(self, ("noise", "drift", "bias", "climb_rate_noise"), positive=False)


def _check(config, names, positive: bool) -> None:
    for name in names:
        value = getattr(config, name)
        ok = isinstance(value, (int, float)) and np.isfinite(value)
        if not ok or value < 0 or (positive and value == 0):
            bound = "> 0" if positive else ">= 0"
            raise ValueError(
                f"{type(config).__name__}.{name}={value!r} must be a finite number {bound}"
            )


HISTORY_ROWS = 80
"""Rows of ``range_history`` at least: 8 s at 10 Hz, longer than any macro-step; an env
with a higher rate or a longer settle keeps more (``TaskCore``)."""
HISTORY_COLUMNS = ("time", "range", "climb_rate")
"""``range_history``'s columns: the drone's clock (s since the episode began), the range
finder's reading (m; infinite without an echo) and the autopilot's vertical speed (m/s,
up)."""
EMPTY_ROW = (-np.inf, np.inf, 0.0)
"""A history row before there is a reading: no time, no echo (comparable, unlike NaN)."""

SENSOR_STREAM = np.uint64(0x94D049BB133111EB)
"""XOR-ed into a drone's seed for its sensors' generator (no draw from the env's own)."""
HISTORY_STREAM = np.uint64(0xBF58476D1CE4E5B9)
"""XOR-ed into a drone's seed for the sensor history's own noise, so that keeping a
history changes none of the readings at a macro-step's end."""


class DroneSensors:
    """The range finder and barometer of ``n`` drones, read after every step."""

    STATE = ("range_bias", "baro_offset", "last_time", "history")

    def __init__(
        self,
        n: int,
        range_finder: RangeFinder,
        barometer: Barometer,
        history_rows: int = HISTORY_ROWS,
    ) -> None:
        self.range_finder = range_finder
        self.barometer = barometer
        self.range_bias = np.zeros(n)
        self.baro_offset = np.zeros(n)
        self.last_time = np.zeros(n)
        self.history = np.empty((n, history_rows, len(HISTORY_COLUMNS)))
        self.history[...] = EMPTY_ROW
        """Each drone's last readings, oldest first (:data:`EMPTY_ROW` before there are
        enough)."""
        self.rngs = [np.random.default_rng(i) for i in range(n)]
        self.history_rngs = [np.random.default_rng(i) for i in range(n)]

    def get_state(self) -> dict:
        return {
            **{name: getattr(self, name).copy() for name in self.STATE},
            "rngs": [rng.bit_generator.state for rng in self.rngs],
            "history_rngs": [rng.bit_generator.state for rng in self.history_rngs],
        }

    def set_state(self, state: dict) -> None:
        for name in self.STATE:
            if name == "history" and name not in state:
                # A state saved before the history existed restores with an empty one,
                # and its generators as a new env's, so that restoring it repeats.
                self.history[...] = EMPTY_ROW
                self.history_rngs = [np.random.default_rng(i) for i in range(len(self.rngs))]
                continue
            getattr(self, name)[...] = state[name]
        for rng, saved in zip(self.rngs, state["rngs"], strict=True):
            rng.bit_generator.state = saved
        for rng, saved in zip(self.history_rngs, state.get("history_rngs", []), strict=False):
            rng.bit_generator.state = saved  # none in a state saved before the history

    def reset(self, index: np.ndarray, seeds: np.ndarray) -> None:
        """New episodes: each drone's generator from its own seed, new offsets."""
        for i in index:
            rng = np.random.default_rng(int(np.uint64(seeds[i]) ^ SENSOR_STREAM))
            self.rngs[i] = rng
            self.range_bias[i] = rng.uniform(-1, 1) * self.range_finder.bias
            self.baro_offset[i] = rng.uniform(-1, 1) * self.barometer.bias
            self.last_time[i] = 0.0
            self.history_rngs[i] = np.random.default_rng(int(np.uint64(seeds[i]) ^ HISTORY_STREAM))
        self.history[index] = EMPTY_ROW

    def _ranges(self, world, index: np.ndarray, rngs) -> np.ndarray:
        """One range reading of each drone of ``index`` (infinite without an echo), its
        noise and dropout drawn from ``rngs`` (one generator per drone)."""
        true_range, incidence = downward_range(world, index)
        finder = self.range_finder
        ranges = np.full(len(index), np.inf)
        for k, i in enumerate(index):
            rng = rngs[i]
            r = true_range[k]
            sigma = finder.noise + finder.noise_per_metre * (0.0 if np.isnan(r) else r)
            reading = r + self.range_bias[i] + rng.normal(0.0, sigma)
            echo = (
                np.isfinite(r)
                and r <= finder.max_range
                and incidence[k] <= np.radians(finder.beam_half_angle)
                and rng.random() >= finder.dropout
            )
            ranges[k] = max(reading, 0.0) if echo else np.inf
        return ranges

    def record(self, world, index: np.ndarray, ranges: np.ndarray | None = None) -> None:
        """Append a row to the history of each drone of ``index``: its clock, a range
        reading (``ranges``, the macro-step's own, else one drawn now from the history's
        own generators) and its vertical speed (noisy from those generators too)."""
        index = np.asarray(index)
        if len(index) == 0:
            return
        if ranges is None:
            ranges = self._ranges(world, index, self.history_rngs)
        noise = self.barometer.climb_rate_noise
        climb = np.array(
            [world.vehicles.velocity[i][2] + self.history_rngs[i].normal(0.0, noise) for i in index]
        )
        rows = np.column_stack([world.time[index], ranges, climb])
        # The macro-step's own reading replaces a sample taken at the same instant.
        again = self.history[index, -1, 0] == world.time[index]
        shift = index[~again]
        self.history[shift, :-1] = self.history[shift, 1:]
        self.history[index, -1] = rows

    def read(self, world, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Range (m; infinite without an echo) and barometric altitude (m) of ``index``;
        the range also ends the history."""
        ranges = self._ranges(world, index, self.rngs)
        baro = self.barometer
        altitudes = np.zeros(len(index))
        for k, i in enumerate(index):
            rng = self.rngs[i]
            elapsed = max(0.0, float(world.time[i] - self.last_time[i]))
            self.baro_offset[i] += rng.normal(0.0, baro.drift * np.sqrt(elapsed))
            self.last_time[i] = world.time[i]
            altitudes[k] = (
                world.uav_position[i, 2] + self.baro_offset[i] + rng.normal(0, baro.noise)
            )
        self.record(world, index, ranges)
        return ranges, altitudes


def downward_range(world, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Along each drone's body −z axis: the distance to the first surface it meets (the
    deck plate, else the ground or the water under the drone; NaN if it meets none) and
    the angle between the beam and that surface's normal."""
    index = np.asarray(index)
    origin = world.uav_position[index]
    beam = -euler_to_matrix(world.uav_attitude[index])[:, :, 2]
    pad, rotation = world.pad_pose(index)
    normal = rotation[:, :, 2]
    facing = np.einsum("ki,ki->k", normal, beam)
    with np.errstate(divide="ignore", invalid="ignore"):
        to_deck = np.einsum("ki,ki->k", normal, pad - origin) / facing
    hit = origin + to_deck[:, None] * beam
    local = np.einsum("kji,kj->ki", rotation, hit - pad)
    half = np.asarray(world.deck_texture.size) / 2
    on_deck = (facing < 0) & (to_deck > 0) & np.all(np.abs(local[:, :2]) <= half, axis=1)
    surface = world.surface_height(world.uav_position)[index]
    with np.errstate(divide="ignore", invalid="ignore"):
        to_surface = np.where(beam[:, 2] < 0, (surface - origin[:, 2]) / beam[:, 2], np.nan)
    # A wave crest above the sensor (a drone caught by the sea) reads as zero, not below it.
    distance = np.maximum(np.where(on_deck, to_deck, to_surface), 0.0)
    incidence = np.where(on_deck, np.arccos(np.clip(-facing, -1, 1)), np.arccos(-beam[:, 2]))
    return distance, incidence
