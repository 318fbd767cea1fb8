"""Landing platforms: a pad on the ground, a ground robot, a surface vessel in waves.

Every platform is a batch of ``n`` independent copies (one per environment) whose pose
is a closed-form function of time, so that any instant can be evaluated without
integrating: ``pose(t)`` returns the pad centre and the deck's roll/pitch/yaw.
Per-episode randomness (start heading, wave phases) is drawn in ``reset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deckland.sim.geometry import euler_to_matrix
from deckland.sim.waves import SEA_STATES, HullModel, Sea, hull_response


@dataclass(frozen=True)
class Box:
    """A solid box of the platform, in the deck frame (origin at the pad centre)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    shade: float
    """Grey level 0–1 of its side faces."""


@dataclass(frozen=True)
class PlatformShape:
    """What the renderer needs to draw the platform."""

    deck_size: tuple[float, float]
    """Length (x) and width (y) of the flat deck plate carrying the marker, in m."""
    deck_height: float
    """Height of the deck above the ground or the still water when level, in m."""
    hull: tuple[Box, ...]
    """Solid parts below the deck plate (robot body, catamaran pontoons)."""


class Platform:
    """Base class: a batch of ``n`` platforms whose pose is a function of time."""

    shape: PlatformShape
    floating: bool = False
    STATE: tuple[str, ...] = ("origin", "heading")
    floor_refresh: float | None = None
    """Seconds between readings of the floor under the drone within a move; None: once
    per move (a pad or a deck that hardly moves up and down)."""
    """The per-episode arrays drawn in ``reset`` (the rest follows from the constructor)."""

    def __init__(self, n: int, deck_size: tuple[float, float]) -> None:
        self.n = n
        self.origin = np.zeros((n, 3))
        self.heading = np.zeros(n)
        self.shape = self.make_shape(deck_size)

    def make_shape(self, deck_size: tuple[float, float]) -> PlatformShape:
        return PlatformShape(deck_size, 0.0, ())

    def get_state(self) -> dict:
        """Copies of the arrays of :attr:`STATE`, to continue exactly with :meth:`set_state`."""
        state = {}
        for name in self.STATE:
            value = getattr(self, name)
            state[name] = (
                {k: v.copy() for k, v in value.items()} if isinstance(value, dict) else value.copy()
            )
        return state

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a platform of the same kind and size."""
        for name in self.STATE:
            value = getattr(self, name)
            if isinstance(value, dict):
                for key in value:
                    value[key][...] = state[name][key]
            else:
                value[...] = state[name]

    def reset(self, index: np.ndarray, rng: np.random.Generator) -> None:
        self.origin[index] = 0.0
        self.heading[index] = 0.0

    def pose(self, t: np.ndarray, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pad centre (m, ..., 3) and deck roll/pitch/yaw (..., 3) at times ``t``."""
        index = np.arange(self.n) if index is None else index
        t = np.broadcast_to(t, index.shape)
        position = self.origin[index].copy()
        position[:, 2] += self.shape.deck_height
        rpy = np.zeros((len(index), 3))
        rpy[:, 2] = self.heading[index]
        return position, rpy

    def velocity(self, t: np.ndarray, index: np.ndarray | None = None) -> np.ndarray:
        """Velocity of the pad centre, by a central difference of the closed-form pose."""
        h = 1e-3
        p1, _ = self.pose(np.asarray(t) + h, index)
        p0, _ = self.pose(np.asarray(t) - h, index)
        return (p1 - p0) / (2 * h)

    def water_height(self, points: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The height (m) of the ground or water surface at world points (n, ≥2) of each
        copy at times ``t``: flat at 0 but where a sea moves it."""
        return np.zeros(len(points))

    def deck_matrix(self, t: np.ndarray, index: np.ndarray | None = None):
        position, rpy = self.pose(t, index)
        return position, euler_to_matrix(rpy)


class StaticPad(Platform):
    """``static``: the pad lies on the ground (1 cm proud, so it never flickers)."""

    def make_shape(self, deck_size):
        return PlatformShape(deck_size, 0.01, ())


class GroundRobot(Platform):
    """Husky-like robot (1.0 m × 0.7 m × 0.4 m body) carrying the deck.

    ``ugv-straight`` drives at ``speed`` along a random heading; ``ugv-rotate`` alternates
    straight segments with turns on the spot.
    """

    STATE = (*Platform.STATE, "turn_sign")

    def __init__(
        self,
        n,
        deck_size,
        *,
        speed: float = 0.1,
        turning: bool = False,
        segment_seconds: float = 10.0,
        turn_angle: float = math.pi / 2,
        turn_rate: float = 0.3,
    ) -> None:
        super().__init__(n, deck_size)
        self.speed = speed
        self.turning = turning
        self.segment_seconds = segment_seconds
        self.turn_angle = turn_angle
        self.turn_rate = turn_rate
        self.turn_sign = np.ones(n)

    def make_shape(self, deck_size):
        body = Box((0.0, 0.0, -0.2), (1.0, 0.7, 0.38), 0.25)
        wheels = tuple(
            Box((sx * 0.32, sy * 0.4, -0.26), (0.33, 0.12, 0.28), 0.08)
            for sx in (-1, 1)
            for sy in (-1, 1)
        )
        return PlatformShape(deck_size, 0.4, (body, *wheels))

    def reset(self, index, rng):
        self.origin[index] = 0.0
        self.heading[index] = rng.uniform(-math.pi, math.pi, len(index))
        self.turn_sign[index] = rng.choice([-1.0, 1.0], len(index))

    def pose(self, t, index=None):
        index = np.arange(self.n) if index is None else index
        t = np.broadcast_to(np.asarray(t, dtype=np.float64), index.shape)
        heading0 = self.heading[index]
        position = self.origin[index].copy()
        if not self.turning:
            heading = heading0
            position[:, 0] += self.speed * t * np.cos(heading)
            position[:, 1] += self.speed * t * np.sin(heading)
        else:
            turn_seconds = self.turn_angle / self.turn_rate
            cycle = self.segment_seconds + turn_seconds
            k = np.floor(t / cycle)
            phase = t - k * cycle
            step = self.turn_sign[index] * self.turn_angle
            # Completed segments: the sum of k unit vectors turning by `step` each,
            # a geometric series in the complex plane.
            z_step = np.exp(1j * step)
            with np.errstate(divide="ignore", invalid="ignore"):
                series = np.where(np.abs(z_step - 1) > 1e-9, (z_step**k - 1) / (z_step - 1), k)
            done = self.speed * self.segment_seconds * np.exp(1j * heading0) * series
            heading_k = heading0 + k * step
            driving = np.minimum(phase, self.segment_seconds)
            current = self.speed * driving * np.exp(1j * heading_k)
            position[:, 0] += (done + current).real
            position[:, 1] += (done + current).imag
            turning_for = np.clip(phase - self.segment_seconds, 0.0, turn_seconds)
            heading = heading_k + self.turn_sign[index] * self.turn_rate * turning_for
        position[:, 2] += self.shape.deck_height
        rpy = np.zeros((len(index), 3))
        rpy[:, 2] = heading
        return position, rpy


class SurfaceVessel(Platform):
    """Kingfisher-like catamaran (1.35 m × 0.98 m) floating on still water at z = 0.

    The deck sits ``deck_height`` above the water; the hull rotates about its centre of
    gravity ``cg_depth`` below the waterline, so rolling and pitching also sway and
    surge the deck. Motions are sums of sinusoids with random phases per episode.
    """

    floating = True

    STATE = (*Platform.STATE, "phases")

    def __init__(
        self,
        n,
        deck_size,
        *,
        roll: list[tuple[float, float]] = (),
        pitch: list[tuple[float, float]] = (),
        heave: list[tuple[float, float]] = (),
        cg_depth: float = 0.2,
        speed: float = 0.0,
    ) -> None:
        super().__init__(n, deck_size)
        # Each component: list of (amplitude, frequency Hz); phases are per env.
        self.components = {"roll": list(roll), "pitch": list(pitch), "heave": list(heave)}
        self.cg_depth = cg_depth
        self.speed = speed
        self.phases = {k: np.zeros((n, len(v))) for k, v in self.components.items()}

    def make_shape(self, deck_size):
        pontoons = tuple(Box((0.0, sy * 0.39, -0.22), (1.35, 0.2, 0.2), 0.15) for sy in (-1, 1))
        frame = Box((0.0, 0.0, -0.08), (0.6, 0.8, 0.12), 0.35)
        return PlatformShape(deck_size, 0.3, (*pontoons, frame))

    def reset(self, index, rng):
        self.origin[index] = 0.0
        self.heading[index] = rng.uniform(-math.pi, math.pi, len(index))
        for key, comps in self.components.items():
            self.phases[key][index] = rng.uniform(0, 2 * math.pi, (len(index), len(comps)))

    def _motion(self, key, t, index):
        total = np.zeros(len(index))
        for j, (amplitude, freq) in enumerate(self.components[key]):
            total += amplitude * np.sin(2 * math.pi * freq * t + self.phases[key][index, j])
        return total

    def pose(self, t, index=None):
        index = np.arange(self.n) if index is None else index
        t = np.broadcast_to(np.asarray(t, dtype=np.float64), index.shape)
        rpy = np.stack(
            [self._motion("roll", t, index), self._motion("pitch", t, index), self.heading[index]],
            axis=-1,
        )
        rotation = euler_to_matrix(rpy)
        cg = self.origin[index].copy()
        cg[:, 0] += self.speed * t * np.cos(self.heading[index])
        cg[:, 1] += self.speed * t * np.sin(self.heading[index])
        cg[:, 2] += self._motion("heave", t, index) - self.cg_depth
        lever = np.array([0.0, 0.0, self.shape.deck_height + self.cg_depth])
        return cg + rotation @ lever, rpy


ROCK_AMPLITUDE = math.radians(5.0)
ROCK_FREQUENCY = 0.2


def _usv(roll: bool, pitch: bool):
    def build(n, deck_size):
        return SurfaceVessel(
            n,
            deck_size,
            roll=[(ROCK_AMPLITUDE, ROCK_FREQUENCY)] if roll else [],
            pitch=[(ROCK_AMPLITUDE, ROCK_FREQUENCY)] if pitch else [],
        )

    return build


class SeaStateVessel(SurfaceVessel):
    """The catamaran in an irregular sea (``deckland.sim.waves``): every episode its own
    sea (mean wave direction, and per component a frequency, direction and phase), the
    hull's heave, roll and pitch through its response model, a slow drift of the hull and
    an optional forward speed (which sets the frequency at which it meets the waves)."""

    def __init__(
        self,
        n,
        deck_size,
        *,
        state: int,
        speed: float = 0.0,
        drift_speed: float = 0.05,
        hull: HullModel | None = None,
        spectrum: str = "jonswap",
        cg_depth: float = 0.2,
    ) -> None:
        super().__init__(n, deck_size, cg_depth=cg_depth, speed=speed)
        for name, value in (("speed", speed), ("drift_speed", drift_speed)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"vessel {name}={value!r} must be a finite speed >= 0 m/s")
        self.sea = Sea(n, state, spectrum=spectrum)
        self.hull = hull or HullModel()
        self.drift_speed = drift_speed
        self.drift = np.zeros((n, 2))
        """Each hull's slow drift (m/s, world x and y), drawn per episode."""
        self._encounter = None
        """Per episode, what the motions need besides the time: each component's encounter
        frequency, its phase offset at the start and the hull's response to it. The hull's
        heading and velocity are fixed for the episode, so this is computed once per reset
        (lazily, for every copy) rather than at every physics step."""

    STATE = (*Platform.STATE, "drift")
    floor_refresh = 0.05

    def get_state(self) -> dict:
        return {**super().get_state(), "sea": {k: getattr(self.sea, k).copy() for k in Sea.STATE}}

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        for name in Sea.STATE:
            getattr(self.sea, name)[...] = state["sea"][name]
        self._encounter = None

    def reset(self, index, rng):
        self._encounter = None
        self.origin[index] = 0.0
        self.heading[index] = rng.uniform(-math.pi, math.pi, len(index))
        angle = rng.uniform(-math.pi, math.pi, len(index))
        magnitude = rng.uniform(0.0, self.drift_speed, len(index))
        self.drift[index] = magnitude[:, None] * np.stack([np.cos(angle), np.sin(angle)], 1)
        self.sea.reset(index, rng)

    def _velocity(self, index):
        """The hull's steady horizontal velocity (m/s): forward speed plus drift."""
        heading = self.heading[index]
        forward = self.speed * np.stack([np.cos(heading), np.sin(heading)], 1)
        return forward + self.drift[index]

    def motions(self, t, index=None):
        """Heave (m), roll and pitch (rad) of the hull at times ``t``."""
        index = np.arange(self.n) if index is None else index
        t = np.broadcast_to(np.asarray(t, dtype=np.float64), index.shape)
        sea = self.sea
        if len(sea.amplitude) == 0:
            zero = np.zeros(len(index))
            return zero, zero, zero
        omega_e, start_phase, response = self._encounter_terms()
        phase = omega_e[index] * t[:, None] - start_phase[index] + sea.phase[index]
        wave = sea.amplitude * np.exp(1j * phase)
        return tuple(np.sum((r[index] * wave).real, axis=1) for r in response)

    def _encounter_terms(self):
        if self._encounter is None:
            sea = self.sea
            unit = np.stack([np.cos(sea.direction), np.sin(sea.direction)], -1)  # (n, m, 2)
            start = self.origin[:, None, :2]
            # The hull moves through the waves, so it meets each at the encounter frequency.
            velocity = self._velocity(np.arange(self.n))[:, None]
            omega_e = sea.omega - sea.k * np.sum(unit * velocity, -1)
            start_phase = sea.k * np.sum(unit * start, -1)
            relative = sea.direction - self.heading[:, None]
            response = hull_response(sea.k, relative, omega_e, self.hull)
            self._encounter = (
                omega_e,
                start_phase,
                tuple(response[name] for name in ("heave", "roll", "pitch")),
            )
        return self._encounter

    def pose(self, t, index=None):
        index = np.arange(self.n) if index is None else index
        t = np.broadcast_to(np.asarray(t, dtype=np.float64), index.shape)
        heave, roll, pitch = self.motions(t, index)
        rpy = np.stack([roll, pitch, self.heading[index]], axis=-1)
        cg = self.origin[index].copy()
        cg[:, :2] += self._velocity(index) * t[:, None]
        cg[:, 2] += heave - self.cg_depth
        lever = np.array([0.0, 0.0, self.shape.deck_height + self.cg_depth])
        return cg + euler_to_matrix(rpy) @ lever, rpy

    def water_height(self, points, t):
        return self.sea.elevation(points, t)


def _sea_state(state: int):
    def build(n, deck_size):
        return SeaStateVessel(n, deck_size, state=state)

    return build


PLATFORMS = {
    "static": StaticPad,
    "ugv-straight": lambda n, d: GroundRobot(n, d),
    "ugv-rotate": lambda n, d: GroundRobot(n, d, turning=True),
    "usv-static": _usv(False, False),
    "usv-roll": _usv(True, False),
    "usv-pitch": _usv(False, True),
    "usv-roll-pitch": _usv(True, True),
    **{f"usv-sea-state-{s}": _sea_state(s) for s in SEA_STATES},
}


def make_platform(name: str, n: int, deck_size: tuple[float, float]) -> Platform:
    """Build ``n`` copies of the platform called ``name`` (see ``PLATFORMS``)."""
    if name not in PLATFORMS:
        raise ValueError(f"unknown platform {name!r}; valid platforms: {', '.join(PLATFORMS)}")
    return PLATFORMS[name](n, deck_size)
