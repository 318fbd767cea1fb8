"""Machinery shared by the landing tasks: a batched core, the single env and the vector env.

A task is a :class:`TaskCore` subclass: its macro-actions, start distribution and
reward rule. The core steps ``n`` worlds at once with masks (no per-env Python loop in
the physics); :class:`TaskEnv` is the gymnasium env over a core of one, and
:class:`TaskVectorEnv` the native batched env over a core of ``num_envs``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

import deckland.checks as checks
from deckland.envs.tasks import ENV_IDS, TASKS, task_of_env
from deckland.sim.render import ImageEffects
from deckland.sim.sensors import HISTORY_ROWS, Barometer, DroneSensors, RangeFinder
from deckland.sim.texture_sets import get_texture, texture_names
from deckland.sim.vehicle import VehicleConfig
from deckland.sim.wind import MAX_WIND, WindConfig
from deckland.sim.world import World, WorldConfig

FRAMES = 4
REACH_MARGIN = 3.0
"""m: how far a macro-step may close the gap to the surface below (a 1 m descent and a
deck rising in a rough sea), for :meth:`TaskCore._within_reach`."""
WORLD_HALF_SIZE = 50.0  # the QLaB world is 100 m × 100 m
RESET_OPTIONS = ("uav_position", "uav_yaw", "texture")
INFO_KEYS = (
    "uav_position",
    "uav_yaw",
    "pad_position",
    "offset",
    "height_above_deck",
    "pad_pixel",
    "range",
    "baro_altitude",
    "range_history",
    "texture",
    "success",
    "steps",
)
TOUCHDOWN_KEYS = ("impact_speed", "touchdown_tilt", "touchdown_offset", "touchdown_on_pad")
"""In ``info`` once the drone has touched a surface (the vector env masks them before)."""
SENSOR_KEYS = ("range", "baro_altitude", "range_history")
"""What a real drone measures besides its camera; the rest of ``info`` is ground truth."""


class SensorReadings(Mapping):
    """The part of an ``info`` that a drone's own sensors give (:data:`SENSOR_KEYS`).

    Evaluation hands agents this, not the ``info``: reading ground truth (the offset,
    the true height) is a clear error instead of a silent advantage."""

    def __init__(self, info: dict) -> None:
        self._readings = {key: info[key] for key in SENSOR_KEYS}

    def __getitem__(self, key):
        if key not in self._readings:
            raise KeyError(
                f"{key!r} is ground truth, not a sensor reading; agents see only"
                f" {', '.join(SENSOR_KEYS)} (an upper reference sets privileged = True)"
            )
        return self._readings[key]

    def get(self, key, default=None):
        # Mapping.get would turn the ground-truth error into a quiet default; the sensors
        # are always there, so there is no default to give.
        return self[key]

    def __contains__(self, key) -> bool:
        return key in self._readings

    def __iter__(self):
        return iter(self._readings)

    def __len__(self) -> int:
        return len(self._readings)


def agent_view(info: dict, agent) -> Mapping:
    """What ``agent`` may read of ``info``: the sensors, or everything for an agent marked
    ``privileged`` (the expert, an upper reference that no real drone could fly)."""
    return info if getattr(agent, "privileged", False) else SensorReadings(info)


def declared_action_space(agent) -> spaces.Space | None:
    """The action space ``agent`` says it acts in: its ``action_space``, its ``n_actions``
    (a discrete count), or the task of its ``env_id`` or ``task``; None when it says none."""
    space = getattr(agent, "action_space", None)
    if isinstance(space, spaces.Space):
        return space
    n = getattr(agent, "n_actions", None)
    if isinstance(n, (int, np.integer)) and not isinstance(n, bool):
        return spaces.Discrete(int(n))
    env_id = getattr(agent, "env_id", None)
    if isinstance(env_id, str) and env_id in ENV_IDS:
        return ENV_IDS[env_id].action_space()
    task = getattr(agent, "task", None)
    if isinstance(task, str) and task in TASKS:
        return TASKS[task].action_space()
    return None


def same_action_space(a: spaces.Space, b: spaces.Space) -> bool:
    """Whether an agent acting in ``a`` plays an env of ``b`` (same count, or same Box)."""
    if isinstance(a, spaces.Discrete) and isinstance(b, spaces.Discrete):
        return int(a.n) == int(b.n) and int(a.start) == int(b.start)
    if isinstance(a, spaces.Box) and isinstance(b, spaces.Box):
        return (
            a.shape == b.shape and np.array_equal(a.low, b.low) and np.array_equal(a.high, b.high)
        )
    return False


def _describe(space: spaces.Space) -> str:
    if isinstance(space, spaces.Discrete):
        return f"{int(space.n)} actions ({space})"
    if isinstance(space, spaces.Box):
        return f"continuous actions ({space})"
    return str(space)


def check_plays(agent, space: spaces.Space, env_name: str, agent_name: str | None = None):
    """Refuse, before any episode, an agent whose declared action space is not ``space``
    (a 5-action model on the 7-action landing would otherwise fly and score 0)."""
    declared = declared_action_space(agent)
    if declared is None or same_action_space(declared, space):
        return
    who = f"agent {agent_name!r}" if agent_name else f"the agent ({type(agent).__name__})"
    raise ValueError(
        f"{who} has {_describe(declared)}, but {env_name} has {_describe(space)}:"
        " it was made for another task"
    )


def check_control(agent, env, env_name: str) -> None:
    """Refuse, before any episode, an agent that flies another step than ``env``'s: one
    that declares ``control`` (the env arguments of its step, ``hold_seconds`` and
    ``settle_seconds``) on an env made with others would fly its steps at the wrong
    rate."""
    control = getattr(agent, "control", None)
    if not control:
        return
    core = getattr(env.unwrapped, "core", None)
    has = {key: getattr(core, key, None) for key in control}
    if has != control:
        wanted = ", ".join(f"{key}={value:g}" for key, value in control.items())
        found = ", ".join(f"{key}={value!s}" for key, value in has.items())
        raise ValueError(
            f"the agent ({type(agent).__name__}) flies steps of {wanted}, but {env_name} has"
            f" {found}: make the env with {wanted} (the bench and the command line do so"
            " unless told otherwise)"
        )


def agent_control(agent, env_id: str) -> dict:
    """The env arguments of the step ``agent`` flies on ``env_id`` (its ``control``; only
    the continuous landing's step can change), or none."""
    control = getattr(agent, "control", None)
    if not control or task_of_env(env_id).name != "continuous":
        return {}
    return dict(control)


@dataclass(frozen=True)
class MacroAction:
    """A set-point held for ``seconds``, then a zero command for ``settle`` seconds."""

    name: str
    command: tuple[float, float, float, float]
    """Heading-frame (vx, vy, vz, yaw_rate)."""
    seconds: float


SETTLE_SECONDS = 2.0
"""s of a zero command after each move, by default (the thesis's macro-actions)."""
MAX_SETTLE_SECONDS = 60.0
MAX_PHYSICS_HZ = 1000.0
"""Upper limits that keep one macro-step's physics (and a video's frames) to seconds of work."""
MARKER_SIZES = (0.05, 10.0)
"""Marker sides (m) the deck and its texture are drawn for."""
MAX_NUM_ENVS = 4096
"""The largest vector env (its frames alone are 115 MB); a typo such as 10**7 fails here,
not as a MemoryError."""


def number_argument(name: str, value) -> float:
    """A finite number; text is refused here, as the env takes numbers, not command-line text."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    return checks.number(name, value)


def integer_argument(name: str, value, minimum: int) -> int:
    """An integer ``>= minimum`` (``True``, ``3.0`` and text refused)."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    return checks.integer(name, value, minimum)


def _checked_arguments(
    *,
    altitude,
    altitude_low,
    altitude_low_share,
    settle_seconds,
    physics_hz,
    frame_hz,
    range_hz,
    start_box,
    texture_every,
    marker_size,
    names: dict,
    flags: dict,
    range_finder,
    barometer,
    wind,
) -> float | None:
    """Refuse a bad env argument with a ValueError naming it and its valid range, before
    anything is built (a bad ``frame_hz`` or ``settle_seconds`` would loop for ever later).
    Returns ``start_box`` as a float (None: the task's own)."""
    for name, value in names.items():
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a name (text), got {value!r}")
    for name, value in flags.items():
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {value!r}")
    altitude = number_argument("altitude", altitude)
    if not 1.5 < altitude <= 45.0:
        raise ValueError(f"altitude={altitude} m is out of range; use a value in (1.5, 45]")
    if altitude_low is not None:
        low = number_argument("altitude_low", altitude_low)
        if not 1.5 < low <= altitude:
            raise ValueError(
                f"altitude_low={altitude_low!r} must be a height in (1.5, altitude={altitude}]"
            )
    share = number_argument("altitude_low_share", altitude_low_share)
    if not 0 < share <= 1:
        raise ValueError(f"altitude_low_share={altitude_low_share!r} must be a share in (0, 1]")
    settle = number_argument("settle_seconds", settle_seconds)
    if not 0 <= settle <= MAX_SETTLE_SECONDS:
        raise ValueError(
            f"settle_seconds={settle_seconds!r} must be in [0, {MAX_SETTLE_SECONDS:g}] s"
        )
    hz = number_argument("physics_hz", physics_hz)
    if not 100 <= hz <= MAX_PHYSICS_HZ:
        raise ValueError(
            f"physics_hz={physics_hz!r} must be in [100, {MAX_PHYSICS_HZ:g}] Hz (the attitude"
            " loop needs 100 Hz)"
        )
    for name, rate, what in (
        ("frame_hz", frame_hz, "one frame per macro-step"),
        ("range_hz", range_hz, "one range reading per macro-step"),
    ):
        if rate is None:
            continue
        if isinstance(rate, (str, bytes)):
            raise ValueError(f"{name} must be a number, got {rate!r}")
        try:
            checks.positive_number(name, rate)
        except ValueError as error:
            raise ValueError(f"{error} (None: {what})") from None
        if float(rate) > hz:
            raise ValueError(
                f"{name}={rate!r} must be at most physics_hz={hz:g}: one per physics step"
                " is the most there is"
            )
        steps = hz / float(rate)
        if name == "range_hz" and abs(steps - round(steps)) > 1e-9:
            # A reading between physics steps would leave the drone's clock and its
            # physics apart.
            raise ValueError(
                f"range_hz={rate!r} must divide physics_hz={hz:g} (a reading every whole"
                " number of physics steps), e.g. 10, 20 or 25"
            )
    if start_box is not None:
        start_box = number_argument("start_box", start_box)
        if not 0 <= start_box <= 60:
            raise ValueError(f"start_box={start_box!r} must be a side in [0, 60] m")
    integer_argument("texture_every", texture_every, 1)
    if marker_size is not None:
        size = number_argument("marker_size", marker_size)
        low, high = MARKER_SIZES
        if not low <= size <= high:
            raise ValueError(f"marker_size={marker_size!r} must be in [{low:g}, {high:g}] m")
    if range_finder is not None and not isinstance(range_finder, RangeFinder):
        raise ValueError(f"range_finder must be a RangeFinder or None, got {range_finder!r}")
    if barometer is not None and not isinstance(barometer, Barometer):
        raise ValueError(f"barometer must be a Barometer or None, got {barometer!r}")
    if not 0 <= number_argument("wind", wind) <= MAX_WIND:
        raise ValueError(f"wind={wind!r} must be a mean wind speed in [0, {MAX_WIND:g}] m/s")
    return start_box


def _elements(actions, kinds: str, types: tuple) -> np.ndarray | None:
    """``actions`` as an array whose dtype kind is in ``kinds``, or None. A list is read
    element by element, as numpy would turn ``[1, True]`` into ``[1, 1]`` and
    ``[True, 0.5]`` into floats without a word."""
    if isinstance(actions, np.ndarray):
        return actions if actions.dtype.kind in kinds else None
    try:
        array = np.asarray(actions, dtype=object)
    except ValueError:  # a ragged list
        return None
    if not all(isinstance(a, types) and not isinstance(a, (bool, np.bool_)) for a in array.flat):
        return None
    return np.asarray(array.tolist()) if array.size else array


def integer_array(actions) -> np.ndarray | None:
    """``actions`` as an integer array, or None: ``True``, ``1.0`` and ``3.9`` are refused,
    never converted, so that no action is silently truncated."""
    return _elements(actions, "iu", (int, np.integer))


def number_array(actions) -> np.ndarray | None:
    """``actions`` as a float64 array, or None for booleans, text and ragged lists."""
    array = _elements(actions, "iuf", (int, float, np.integer, np.floating))
    return None if array is None else array.astype(np.float64)


def type_name(value) -> str:
    """What ``value`` is, for a message: ``float``, ``an array of float32``."""
    if isinstance(value, np.ndarray):
        return f"an array of {value.dtype}"
    return type(value).__name__


class TaskCore:
    """``n`` episodes of one task, stepped together. Subclasses set the task's rules."""

    actions: tuple[MacroAction, ...] = ()
    max_steps: int = 20
    start_box: float = 15.0
    """Side of the square, centred on the pad, in which episodes start (m)."""

    def __init__(
        self,
        n: int = 1,
        *,
        textures="train",
        texture_every: int = 1,
        platform: str = "static",
        marker: str = "mbzirc",
        marker_size: float | None = None,
        altitude: float = 20.0,
        drift: bool = True,
        command_noise: bool = True,
        camera: str = "qlab",
        randomize_images: bool = False,
        range_finder: RangeFinder | None = None,
        barometer: Barometer | None = None,
        pad_shading: bool = False,
        altitude_low: float | None = None,
        altitude_low_share: float = 1.0,
        settle_seconds: float = SETTLE_SECONDS,
        physics_hz: float = 100.0,
        frame_hz: float | None = None,
        range_hz: float | None = None,
        start_box: float | None = None,
        wind: float = 0.0,
        wind_gusts: bool = True,
        turbulence: bool = True,
        aerodynamics: bool = False,
        gimbal: bool = False,
        camera_tier: str | None = None,
    ) -> None:
        start_box = _checked_arguments(
            altitude=altitude,
            altitude_low=altitude_low,
            altitude_low_share=altitude_low_share,
            settle_seconds=settle_seconds,
            physics_hz=physics_hz,
            frame_hz=frame_hz,
            range_hz=range_hz,
            start_box=start_box,
            texture_every=texture_every,
            marker_size=marker_size,
            names={"platform": platform, "marker": marker, "camera": camera},
            flags={
                "drift": drift,
                "command_noise": command_noise,
                "randomize_images": randomize_images,
                "pad_shading": pad_shading,
                "wind_gusts": wind_gusts,
                "turbulence": turbulence,
                "aerodynamics": aerodynamics,
                "gimbal": gimbal,
            },
            range_finder=range_finder,
            barometer=barometer,
            wind=wind,
        )
        if start_box is not None:
            self.start_box = start_box  # instance value shadows the task's default
        if isinstance(textures, str) and not textures.strip():
            # An empty path is the working folder: every image under it, .venv's too.
            raise ValueError("textures='' names no texture set or folder; use e.g. 'train'")
        self.n = n
        self.texture_list = texture_names(textures)
        get_texture(self.texture_list[0])  # fail now, not mid-episode, on a bad folder or name
        self.texture_every = int(texture_every)
        self.altitude = float(altitude)
        self.settle_seconds = float(settle_seconds)
        self.randomize_images = bool(randomize_images)
        self.pad_shading = bool(pad_shading)
        self.altitude_low = None if altitude_low is None else float(altitude_low)
        self.altitude_low_share = float(altitude_low_share)
        self.frame_hz = None if frame_hz is None else float(frame_hz)
        self.range_hz = None if range_hz is None else float(range_hz)
        self.world = World(
            n,
            WorldConfig(
                platform=platform,
                marker=marker,
                marker_size=None if marker_size is None else float(marker_size),
                camera=camera,
                vehicle=VehicleConfig(physics_hz=float(physics_hz)),
                command_noise=bool(command_noise),
                drift=bool(drift),
                # Mean wind (m/s, direction drawn from each drone's seed); any wind turns
                # on the drag and ground effect that `aerodynamics` adds in calm air.
                wind=WindConfig(float(wind), turbulence=bool(turbulence), gusts=bool(wind_gusts)),
                aerodynamics=bool(aerodynamics),
                gimbal=bool(gimbal),
                # A real camera's blur, noise, exposure and glint (None: clean frames).
                camera_tier=camera_tier,
            ),
        )
        camera_cfg = self.world.cameras["bottom"]
        self.frame_shape = (camera_cfg.height, camera_cfg.width)
        if not camera_cfg.grey:
            raise ValueError(
                f"the tasks observe grey images; camera profile {camera!r} has a"
                " colour bottom camera"
            )
        self.obs = np.zeros((n, FRAMES, *self.frame_shape), np.uint8)
        self.steps = np.zeros(n, np.int64)
        self.episodes = np.zeros(n, np.int64)
        self.texture = [self.texture_list[0]] * n
        self.success = np.zeros(n, bool)
        self.trajectory: list[list[np.ndarray]] = [[] for _ in range(n)]
        self.frames: list[list[np.ndarray]] = [[] for _ in range(n)]
        self.last_reward = np.zeros(n)
        # The history holds a whole macro-step's readings, its settle included.
        longest = max(a.seconds for a in self.actions) + self.settle_seconds
        rows = max(HISTORY_ROWS, math.ceil((self.range_hz or 0.0) * longest) + 1)
        self.sensors = DroneSensors(
            n, range_finder or RangeFinder(), barometer or Barometer(), history_rows=rows
        )
        self.range = np.full(n, np.inf)
        """The range finder's last reading of each drone (infinite: no echo)."""
        self.baro_altitude = np.zeros(n)
        """The barometer's last reading of each drone."""

    # ------------------------------------------------------------------ saved state

    STATE = ("obs", "steps", "episodes", "success", "last_reward", "range", "baro_altitude")

    def get_state(self) -> dict:
        """The episodes' state as plain data (arrays, names), to continue exactly with
        :meth:`set_state` on a core built with the same arguments. A training checkpoint
        keeps this, not the pickled env, so a new env option needs nothing for old ones."""
        return {
            "made_as": self._made_as(),
            **{name: getattr(self, name).copy() for name in self.STATE},
            "texture": list(self.texture),
            "trajectory": [[p.copy() for p in t] for t in self.trajectory],
            "frames": [[f.copy() for f in frames] for frames in self.frames],
            "world": self.world.get_state(),
            "sensors": self.sensors.get_state(),
        }

    def _made_as(self) -> dict:
        """What a saved state must match to be restored here: the task, the batch size, the
        platform and the camera's frame."""
        return {
            "task": type(self).__name__,
            "n": self.n,
            "platform": self.world.config.platform,
            "frame_shape": list(self.frame_shape),
        }

    def check_state(self, state: dict) -> None:
        """Refuse, before anything changes, a state saved from a differently made env."""
        saved = state.get("made_as") if isinstance(state, dict) else None
        if saved != self._made_as():
            raise ValueError(
                f"the saved env state was made as {saved}, this env as {self._made_as()}:"
                " restore it into an env made with the same arguments"
            )

    def set_state(self, state: dict) -> None:
        """Continue exactly from :meth:`get_state` of a core made with the same arguments."""
        self.check_state(state)
        for name in self.STATE:
            getattr(self, name)[...] = state[name]
        self.texture = list(state["texture"])
        self.trajectory = [[p.copy() for p in t] for t in state["trajectory"]]
        self.frames = [[f.copy() for f in frames] for frames in state["frames"]]
        self.world.set_state(state["world"])
        self.sensors.set_state(state["sensors"])

    # ------------------------------------------------------------------ task rules

    def start_positions(self, rng: np.random.Generator, k: int, pad: np.ndarray) -> np.ndarray:
        """Drone start positions (k, 3) for pads at ``pad`` (k, 3)."""
        half = self.start_box / 2
        xy = pad[:, :2] + rng.uniform(-half, half, (k, 2))
        height = self.altitude
        if self.altitude_low is not None:  # drawn only then: default envs draw nothing new
            height = rng.uniform(self.altitude_low, self.altitude, k)
            if self.altitude_low_share < 1:
                height = np.where(rng.random(k) < self.altitude_low_share, height, self.altitude)
        return np.column_stack([xy, pad[:, 2] + height])

    def outcome(self, index: np.ndarray, actions: np.ndarray, contact: np.ndarray):
        """Reward (k,), terminated (k,), success (k,) after ``actions`` ran for ``index``."""
        raise NotImplementedError

    # ------------------------------------------------------------------ reset

    def validate_options(self, options: dict | None) -> dict:
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(
                f"reset options must be a dict such as {{'texture': 'grass-3'}} or None,"
                f" got {options!r}"
            )
        options = dict(options or {})
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown, key=repr)}; valid options:"
                f" {', '.join(RESET_OPTIONS)}"
            )
        if "uav_position" in options:
            given = options["uav_position"]
            try:
                p = np.asarray(given)
                numeric = p.dtype.kind in "iuf"
                p = p.astype(np.float64) if numeric else p
            except ValueError:  # a ragged list
                numeric = False
            if not numeric or p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ValueError(
                    f"uav_position={given!r} must be 3 finite numbers (x, y, z) in metres"
                )
            if np.any(np.abs(p[:2]) > WORLD_HALF_SIZE) or not 0.2 <= p[2] <= 50.0:
                raise ValueError(
                    f"uav_position={p.tolist()} is outside the world; valid: |x|,"
                    f" |y| <= {WORLD_HALF_SIZE} m and 0.2 <= z <= 50 m"
                )
            options["uav_position"] = p
        if "uav_yaw" in options:
            yaw = options["uav_yaw"]
            try:
                options["uav_yaw"] = number_argument("uav_yaw", yaw)
            except ValueError:
                raise ValueError(f"uav_yaw={yaw!r} must be a finite angle in radians") from None
        if "texture" in options:
            name = options["texture"]
            if not isinstance(name, str):
                raise ValueError(f"texture={name!r} must be a texture name like 'grass-3'")
            get_texture(name)  # raises ValueError naming valid textures
        return options

    def _draw_effects(self, rng: np.random.Generator) -> ImageEffects | None:
        """One episode's image effects; None (and no random draw) when both are off, so
        the default envs' episodes do not depend on these options."""
        effects = ImageEffects.random(rng) if self.randomize_images else ImageEffects()
        if self.pad_shading:
            effects = replace(effects, **ImageEffects.random_pad_shading(rng))
        return None if effects.identity else effects

    def reset(
        self, index: np.ndarray, rng: np.random.Generator, options: dict | None = None
    ) -> None:
        index = np.asarray(index, dtype=np.int64)
        options = self.validate_options(options)
        k = len(index)
        for i in index:
            if self.episodes[i] % self.texture_every == 0:
                self.texture[i] = self.texture_list[int(rng.integers(len(self.texture_list)))]
        if "texture" in options:
            for i in index:
                self.texture[i] = options["texture"]
        self.episodes[index] += 1
        effects = [self._draw_effects(rng) for _ in index]
        yaw = rng.uniform(-math.pi, math.pi, k)
        if "uav_yaw" in options:
            yaw[:] = float(options["uav_yaw"])
        # Platforms are reset first so that the start is drawn around the pad's true place.
        world = self.world
        world.reset(index, rng, np.zeros((k, 3)), yaw, [self.texture[i] for i in index], effects)
        pad, _ = world.pad_pose(index)
        start = self.start_positions(rng, k, pad)
        if "uav_position" in options:
            start[:] = options["uav_position"]
        world.vehicles.state[index, 0:3] = start
        self.sensors.reset(index, world.vehicles.seeds)
        self._read_sensors(index)
        self.steps[index] = 0
        self.success[index] = False
        self.last_reward[index] = 0.0
        for i, frame in zip(index, world.images(index), strict=True):
            self.trajectory[i] = [world.uav_position[i].copy()]
            self.obs[i] = frame
            self.frames[i] = [frame]

    # ------------------------------------------------------------------ step

    def action_space(self) -> spaces.Space:
        """One env's action space (the macro-action table's indices by default)."""
        return spaces.Discrete(len(self.actions))

    def action_help(self) -> str:
        return ", ".join(f"{i} {a.name}" for i, a in enumerate(self.actions))

    def check_actions(self, actions, batch: tuple[int, ...] = ()) -> np.ndarray:
        """``actions`` (shape ``batch``: ``()`` for one env, ``(n,)`` for a batch) as int64,
        or a ValueError naming the valid ones. The single and the vector env share this
        rule: integers of the action space only (``True``, ``1.0`` and ``3.9`` refused)."""
        what = "action" if batch == () else "actions"
        array = integer_array(actions)
        if array is None:
            kind = "an integer" if batch == () else f"integers, one per env (shape {batch})"
            raise ValueError(
                f"{what} {actions!r} must be {kind}, not {type_name(actions)}; valid"
                f" actions: {self.action_help()}"
            )
        if array.shape != batch:
            raise ValueError(
                f"{what} {actions!r} must have shape {batch} (one integer per env), got"
                f" {array.shape}; valid actions: {self.action_help()}"
            )
        n = len(self.actions)
        outside = (array < 0) | (array >= n)
        if np.any(outside):
            raise ValueError(
                f"{what} {actions!r} out of range: each must be an integer in 0-{n - 1}"
                f" (Discrete({n})); valid actions: {self.action_help()}"
            )
        return array.astype(np.int64)

    def command_of(self, actions: np.ndarray):
        """Set-points (k, 4) and their durations (k,) for ``actions``."""
        table = np.array([a.command for a in self.actions], np.float64)
        seconds = np.array([a.seconds for a in self.actions], np.float64)
        return table[actions], seconds[actions]

    def run(self, index: np.ndarray, command: np.ndarray, seconds: np.ndarray) -> np.ndarray:
        """Hold commands for ``index`` (others still), record frames; returns contact."""
        world = self.world
        full_command = np.zeros((self.n, 4))
        full_command[index] = command
        full_seconds = np.zeros(self.n)
        full_seconds[index] = seconds
        contact = np.zeros(self.n, bool)
        near = self._within_reach()
        rate = self.range_hz if np.any(near[index]) else None
        periods = [1.0 / hz for hz in (self.frame_hz, rate) if hz]
        if periods:
            # Same physics in shorter calls, with a frame (for videos) or a range reading
            # (for the sensor history) whenever the drone's clock passes its period.
            chunk = min(periods)
            remaining = full_seconds.copy()
            while np.any(remaining > 1e-9):
                part = np.minimum(remaining, chunk)
                before = world.time.copy()
                contact |= world.advance(full_command, part)
                remaining -= part
                moved = index[part[index] > 0]
                if self.frame_hz:
                    # A frame each period, and one where this piece of the step ends.
                    passed = _passes(before[moved], world.time[moved], 1.0 / self.frame_hz)
                    due = moved[passed | (remaining[moved] <= 1e-9)]
                    for i, frame in zip(due, world.images(due), strict=True):
                        self.frames[i].append(frame)
                        self.trajectory[i].append(world.uav_position[i].copy())
                if rate:
                    reading = moved[near[moved]]
                    passed = _passes(before[reading], world.time[reading], 1.0 / rate)
                    self.sensors.record(world, reading[passed])
        else:
            # Drones not in this step hold still: zero seconds is zero physics steps.
            contact |= world.advance(full_command, full_seconds)
        return contact[index]

    def _within_reach(self) -> np.ndarray:
        """Which drones could get an echo within a macro-step (n,): only they take the
        history's readings in between, as far above the range finder's reach they would
        all read no echo."""
        if not self.range_hz:
            return np.zeros(self.n, bool)
        gap = self.world.uav_position[:, 2] - self.world.floor_height()
        return gap <= self.sensors.range_finder.max_range + REACH_MARGIN

    def step(self, index: np.ndarray, actions: np.ndarray):
        """Run ``actions`` for envs ``index``; returns reward, terminated, truncated (k,)."""
        index = np.asarray(index, dtype=np.int64)
        command, seconds = self.command_of(np.asarray(actions))
        contact = self.run(index, command, seconds)
        moving = seconds > 0
        if self.settle_seconds > 0 and np.any(moving):
            contact[moving] |= self.run(
                index[moving],
                np.zeros((int(moving.sum()), 4)),
                np.full(int(moving.sum()), self.settle_seconds),
            )
        reward, terminated, success = self.outcome(index, actions, contact)
        self.steps[index] += 1
        truncated = (self.steps[index] >= self.max_steps) & ~terminated
        self.success[index] = success
        self.last_reward[index] = reward
        self._read_sensors(index)
        self.obs[index, :-1] = self.obs[index, 1:]
        for i, frame in zip(index, self.world.images(index), strict=True):
            self.obs[i, -1] = frame
            if not self.frame_hz:
                self.frames[i].append(frame)
                self.trajectory[i].append(self.world.uav_position[i].copy())
        return reward, terminated, truncated

    def _read_sensors(self, index: np.ndarray) -> None:
        self.range[index], self.baro_altitude[index] = self.sensors.read(self.world, index)

    # ------------------------------------------------------------------ info

    def infos(self, index: np.ndarray) -> dict[str, np.ndarray]:
        """The ``info`` entries of envs ``index`` as arrays, one row per env."""
        world = self.world
        pad, _ = world.pad_pose(index)
        position = world.uav_position[index].copy()
        return {
            "uav_position": position,
            "uav_yaw": world.uav_attitude[index, 2].copy(),
            "pad_position": pad,
            "offset": pad - position,
            "height_above_deck": position[:, 2] - pad[:, 2],
            "pad_pixel": self.pad_pixels(index, pad),
            "range": self.range[index].copy(),
            "baro_altitude": self.baro_altitude[index].copy(),
            # (rows, 3): time, range and climb rate (``deckland.sim.sensors.HISTORY_COLUMNS``).
            "range_history": self.sensors.history[index].copy(),
            "texture": np.array([self.texture[i] for i in index], dtype=object),
            "success": self.success[index].copy(),
            "steps": self.steps[index].copy(),
            # Ground truth of the first touch this episode (NaN before), for metrics.
            "touched": world.touched[index].copy(),
            "impact_speed": world.impact_speed[index].copy(),
            "touchdown_tilt": world.touchdown_tilt[index].copy(),
            "touchdown_offset": world.touchdown_offset[index].copy(),
            "touchdown_on_pad": world.touchdown_on_pad[index].copy(),
        }

    def pad_pixels(self, index: np.ndarray, pad: np.ndarray) -> np.ndarray:
        """(k, 2) pixel (column, row) where the pad centre projects in the bottom camera's
        image; it may lie outside the image, and is NaN when the pad is behind the camera."""
        world = self.world
        config = world.cameras["bottom"]
        centres, rotations = config.pose(world.uav_position[index], world.uav_attitude[index])
        in_camera = np.einsum("kji,kj->ki", rotations, pad - centres)
        depth = in_camera[:, 2]
        depth = np.where(depth > 1e-6, depth, np.nan)
        k = config.intrinsics()
        return np.stack(
            [
                k[0, 0] * in_camera[:, 0] / depth + k[0, 2],
                k[1, 1] * in_camera[:, 1] / depth + k[1, 2],
            ],
            axis=1,
        )

    def info(self, i: int) -> dict:
        """The ``info`` dict of env ``i`` (plain Python scalars where a scalar is meant)."""
        row = self.infos(np.array([i]))
        touched = bool(row.pop("touched")[0])
        if not touched:
            for key in TOUCHDOWN_KEYS:
                del row[key]
        scalar = {
            "uav_yaw": float,
            "height_above_deck": float,
            "range": float,
            "baro_altitude": float,
            "texture": str,
            "success": bool,
            "steps": int,
            "impact_speed": float,
            "touchdown_tilt": float,
            "touchdown_on_pad": bool,
        }
        return {key: scalar[key](v[0]) if key in scalar else v[0] for key, v in row.items()}


def _observation_space(core: TaskCore) -> spaces.Box:
    return spaces.Box(0, 255, (FRAMES, *core.frame_shape), np.uint8)


def _space_bytes(space: spaces.Space) -> int:
    return int(np.prod(space.shape)) * np.dtype(space.dtype).itemsize


def replay_memory_bytes(env, transitions: int, next_observations: bool = True) -> int:
    """Bytes that a replay buffer of ``transitions`` transitions of ``env`` (a single or a
    vector env) takes, laid out as Stable-Baselines3's ``ReplayBuffer``: an observation and
    a next observation per transition (one with ``next_observations=False``, SB3's
    ``optimize_memory_usage``), the action (int64 for a discrete one), the reward, done and
    timeout flags (float32). SB3's default of 1 000 000 transitions is 52.6 GiB here:
    size ``buffer_size`` with this."""
    transitions = checks.integer("transitions", transitions, minimum=0)
    observation = getattr(env, "single_observation_space", env.observation_space)
    action = getattr(env, "single_action_space", env.action_space)
    if isinstance(action, spaces.Discrete):
        action_bytes = np.dtype(np.int64).itemsize
    else:
        dtype = np.float32 if action.dtype == np.float64 else action.dtype
        action_bytes = int(np.prod(action.shape)) * np.dtype(dtype).itemsize
    frames = _space_bytes(observation) * (2 if next_observations else 1)
    return transitions * (frames + action_bytes + 3 * np.dtype(np.float32).itemsize)


def _passes(before: np.ndarray, after: np.ndarray, period: float) -> np.ndarray:
    """Which clocks passed a multiple of ``period`` going from ``before`` to ``after``."""
    # The tolerance keeps float sums of whole physics steps on the multiple they reach.
    return np.floor(after / period + 1e-6) > np.floor(before / period + 1e-6)


def _reset_needed(what: str) -> ResetNeeded:
    return ResetNeeded(f"call reset() before {what}(): the env has no episode yet")


class TaskEnv(gym.Env):
    """A gymnasium env over a :class:`TaskCore` of one episode.

    ``observation_bytes``: the size of one observation (28 224 bytes for the default
    camera); :func:`replay_memory_bytes` gives a replay buffer's memory from it."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}
    core_class: type[TaskCore] = TaskCore

    def __init__(self, render_mode: str | None = None, **kwargs) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode={render_mode!r} is not supported; use None or 'rgb_array'"
            )
        self.render_mode = render_mode
        self.kwargs = kwargs
        self.core = self.core_class(1, **kwargs)
        self.action_space = self.core.action_space()
        self.observation_space = _observation_space(self.core)
        self._index = np.array([0])
        self._started = False

    @property
    def observation_bytes(self) -> int:
        """Bytes of one observation (``uint8 (4, 84, 84)``: 28 224)."""
        return _space_bytes(self.observation_space)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            seed = integer_argument("seed", seed, 0)
        self.core.validate_options(options)  # before the generator is reseeded
        super().reset(seed=seed)
        self.core.reset(self._index, self.np_random, options)
        self._started = True
        return self.core.obs[0].copy(), self.core.info(0)

    def step(self, action):
        if not self._started:
            raise _reset_needed("step")
        actions = self.core.check_actions(action)
        reward, terminated, truncated = self.core.step(self._index, actions[None])
        return (
            self.core.obs[0].copy(),
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            self.core.info(0),
        )

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if not self._started:
            raise _reset_needed("render")
        from deckland.envs.view import task_view

        return task_view(self.core, 0)


class TaskVectorEnv(VectorEnv):
    """Native batched version: ``num_envs`` episodes in one core, next-step autoreset.

    ``reset(seed=...)`` takes, as gymnasium's vector API allows, one seed for the batch
    or a list of one seed (or None) per env. ``single_observation_bytes`` is one env's
    observation, ``observation_bytes`` the batch's."""

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 2,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    core_class: type[TaskCore] = TaskCore

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **kwargs,
    ) -> None:
        num_envs = integer_argument("num_envs", num_envs, 1)
        if num_envs > MAX_NUM_ENVS:
            raise ValueError(f"num_envs={num_envs} must be at most {MAX_NUM_ENVS}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode={render_mode!r} is not supported; use None or 'rgb_array'"
            )
        if max_episode_steps is not None:
            max_episode_steps = integer_argument("max_episode_steps", max_episode_steps, 1)
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.core = self.core_class(num_envs, **kwargs)
        if max_episode_steps is not None:
            self.core.max_steps = max_episode_steps
        self.single_action_space = self.core.action_space()
        self.single_observation_space = _observation_space(self.core)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = spaces.Box(
            0, 255, (num_envs, *self.single_observation_space.shape), np.uint8
        )
        self._autoreset = np.zeros(num_envs, bool)
        self._all = np.arange(num_envs)
        self._started = False

    @property
    def single_observation_bytes(self) -> int:
        """Bytes of one env's observation (``uint8 (4, 84, 84)``: 28 224)."""
        return _space_bytes(self.single_observation_space)

    @property
    def observation_bytes(self) -> int:
        """Bytes of the batch's observation (``num_envs`` times one env's)."""
        return _space_bytes(self.observation_space)

    def _seed_list(self, seed) -> list | None:
        """``seed`` as a list of one seed (or None) per env, or None for a single seed."""
        if seed is None or isinstance(seed, (int, np.integer)):
            return None
        if isinstance(seed, (str, bytes)) or not hasattr(seed, "__len__"):
            raise ValueError(
                f"seed must be an integer >= 0, None, or a list of one per env, got {seed!r}"
            )
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(
                f"a seed list must hold one seed (or None) per env: num_envs={self.num_envs},"
                f" got {len(seeds)}"
            )
        return [
            None if s is None else integer_argument(f"seed[{k}]", s, 0) for k, s in enumerate(seeds)
        ]

    def reset(self, *, seed=None, options: dict | None = None):
        seeds = self._seed_list(seed)
        self.core.validate_options(options)  # before any env or the generator changes
        if seeds is None:
            if seed is not None:
                seed = integer_argument("seed", seed, 0)
            super().reset(seed=seed)
            self.core.reset(self._all, self.np_random, options)
        else:
            given = [s for s in seeds if s is not None]
            if given:
                # Later autoresets draw from the whole list, so one list gives one run.
                self._np_random = np.random.Generator(
                    np.random.PCG64(np.random.SeedSequence(given))
                )
                self._np_random_seed = -1
            unseeded = self._all[[s is None for s in seeds]]
            if len(unseeded):
                self.core.reset(unseeded, self.np_random, options)
            for i, s in enumerate(seeds):
                if s is not None:
                    # Its own generator: env i starts as a single env reset with seed s.
                    self.core.reset(self._all[i : i + 1], seeding.np_random(s)[0], options)
        self._autoreset[:] = False
        self._started = True
        return self.core.obs.copy(), self._infos(self._all)

    def step(self, actions):
        if not self._started:
            raise _reset_needed("step")
        actions = self.core.check_actions(actions, (self.num_envs,))
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, bool)
        truncated = np.zeros(self.num_envs, bool)
        restart = self._all[self._autoreset]
        stepping = self._all[~self._autoreset]
        if len(restart):
            self.core.reset(restart, self.np_random)
        if len(stepping):
            r, te, tr = self.core.step(stepping, actions[stepping])
            rewards[stepping], terminated[stepping], truncated[stepping] = r, te, tr
        self._autoreset = terminated | truncated
        return self.core.obs.copy(), rewards, terminated, truncated, self._infos(self._all)

    def _infos(self, index):
        infos = self.core.infos(index)
        touched = infos.pop("touched")
        for key in list(infos):
            infos[f"_{key}"] = np.ones(len(index), bool)
        # Gymnasium's convention for an entry some envs lack: a mask, and 0 in its place.
        for key in TOUCHDOWN_KEYS:
            infos[f"_{key}"] = touched.copy()
            infos[key] = np.where(
                touched.reshape(-1, *[1] * (infos[key].ndim - 1)), infos[key], 0.0
            )
        return infos

    def get_state(self) -> dict:
        """The whole batch's state as plain data: the random generator, the pending
        autoresets and the core's episodes (see :meth:`TaskCore.get_state`)."""
        return {
            "np_random": self.np_random.bit_generator.state,
            "autoreset": self._autoreset.copy(),
            "core": self.core.get_state(),
        }

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of an env made with the same arguments."""
        self.core.check_state(state["core"])
        saved = state["np_random"]
        generator = getattr(np.random, saved["bit_generator"])()
        generator.state = saved
        self._np_random = np.random.Generator(generator)
        self._autoreset[...] = state["autoreset"]
        self.core.set_state(state["core"])
        self._started = True

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if not self._started:
            raise _reset_needed("render")
        from deckland.envs.view import task_view

        return [task_view(self.core, i) for i in range(self.num_envs)]
