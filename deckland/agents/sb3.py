"""Stable-Baselines3 models as deckland agents, and what they see of the sensors.

A model trained on the camera frames alone plays on the env's observation. A model trained
by ``deckland train-sb3`` sees a ``Dict`` (:func:`sensor_observation_space`): the frames
and :func:`sensor_features`, the drone's range finder and barometer as numbers. The
agent builds that ``Dict`` from what evaluation hands it (``observe``: the sensors, never
the ground truth), so a model is played as it was trained.

stable-baselines3 is imported only when a model is loaded (the ``sb3`` extra).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from deckland.envs.continuous import DEFAULT_CONTROL
from deckland.sim.sensors import EMPTY_ROW, HISTORY_COLUMNS, RangeFinder

FRAMES = "frames"
SENSORS = "sensors"
SENSOR_HISTORY = 8
"""The sensor history's last readings in the features: 0.8 s at the sea tests' 10 Hz,
enough to see the deck rise or fall under the drone."""
SENSOR_FEATURES = 3 + 3 * SENSOR_HISTORY
"""The range's echo flag and value, the barometer, then echo, range and climb rate of each
of the history's last readings."""
RANGE_SCALE = RangeFinder().max_range
"""m: ranges enter divided by the range finder's reach, so they lie in [0, 1]."""
ALTITUDE_SCALE = 20.0
"""m: the landing's start height; the barometer enters divided by it."""
CLIMB_SCALE = 0.5
"""m/s: the set-points' vertical limit; the climb rates enter divided by it."""
PROFILE_BINS = 16
PROFILE_BIN_SECONDS = 0.5
"""The deck profile's bins: the history's last 8 s, about one heave period at sea states
4 and 5, so that a network can see the deck's phase as well as its speed."""
PROFILE_FEATURES = 2 * PROFILE_BINS
"""The deck profile adds, per bin, whether it holds an echo and the deck's mean height."""
SENSOR_COUNTS = (SENSOR_FEATURES, SENSOR_FEATURES + PROFILE_FEATURES)
"""The sensor features a policy may read: without the deck profile, and with it."""
HEAVE_SCALE = 2.0
"""m: deck heights enter divided by this, about the heave's span at sea state 5."""
MAX_GAP = 0.5
"""s: readings further apart than this (one per macro-step, above the range finder's
reach) end the dead reckoning, whose trapezoid would not follow the drone across them."""
TIME_TOLERANCE = 1e-6
"""The slack of a clock summed from physics steps, in seconds at gaps and in bins at a
bin's edge."""
_TIME = HISTORY_COLUMNS.index("time")
_RANGE = HISTORY_COLUMNS.index("range")
_CLIMB = HISTORY_COLUMNS.index("climb_rate")


def sensor_features(ranges, baro_altitudes, histories, profile: bool = False) -> np.ndarray:
    """(k, SENSOR_COUNTS[profile]) float32 features of k drones' readings: ``ranges`` (k,)
    in m (infinite without an echo), ``baro_altitudes`` (k,) in m and ``histories`` (k,
    rows, 3), the ``range_history`` of their infos; then their :func:`deck_profile` when
    ``profile``. Every entry is finite: a missing echo is a 0 flag and a 0 range, not an
    infinity a network cannot take."""
    if profile:
        features = sensor_features(ranges, baro_altitudes, histories)
        return np.concatenate([features, deck_profile(histories)], axis=1)
    ranges = np.asarray(ranges, np.float64).reshape(-1)
    history = np.asarray(histories, np.float64)[:, -SENSOR_HISTORY:]
    if history.shape[1] < SENSOR_HISTORY:  # a shorter history: the rows before it are empty
        empty = np.broadcast_to(EMPTY_ROW, (len(history), SENSOR_HISTORY - history.shape[1], 3))
        history = np.concatenate([empty, history], axis=1)
    echo = np.isfinite(ranges)
    past_echo = np.isfinite(history[..., _RANGE])
    past = np.stack(
        [
            past_echo.astype(np.float64),
            np.where(past_echo, history[..., _RANGE], 0.0) / RANGE_SCALE,
            history[..., _CLIMB] / CLIMB_SCALE,
        ],
        axis=-1,
    ).reshape(len(ranges), -1)
    now = np.column_stack(
        [
            echo.astype(np.float64),
            np.where(echo, ranges, 0.0) / RANGE_SCALE,
            np.asarray(baro_altitudes, np.float64).reshape(-1) / ALTITUDE_SCALE,
        ]
    )
    return np.concatenate([now, past], axis=1).astype(np.float32)


def deck_profile(histories) -> np.ndarray:
    """(k, PROFILE_FEATURES) float32: the deck under k drones over their histories' last
    8 s, newest bin first. Per bin: whether it holds an echo, and the deck's mean height
    in it relative to the drone's height now (its own height dead-reckoned from the
    autopilot's vertical speed, minus the range), divided by ``HEAVE_SCALE``. The deck's
    height over one heave period shows its phase, which its speed over 0.8 s does not."""
    history = np.asarray(histories, np.float64)
    times, ranges, climbs = history[..., _TIME], history[..., _RANGE], history[..., _CLIMB]
    known = np.isfinite(times)
    clock = np.where(known, times, 0.0)
    seconds = np.diff(clock, axis=1)
    # A step that the trapezoid cannot cross: a gap, an empty row, or a vertical speed
    # that is not a number.
    broken = (seconds > MAX_GAP + TIME_TOLERANCE) | ~(known[:, 1:] & known[:, :-1])
    broken |= ~(np.isfinite(climbs[:, 1:]) & np.isfinite(climbs[:, :-1]))
    rise = np.where(broken, 0.0, 0.5 * (climbs[:, 1:] + climbs[:, :-1]) * seconds)
    # The drone's height at each row relative to the last row, by the trapezoid rule.
    since = np.cumsum(rise[:, ::-1], axis=1)[:, ::-1]
    drone = -np.concatenate([since, np.zeros((len(history), 1))], axis=1)
    # A row is reckoned only if no broken step lies between it and the last row.
    cut = np.maximum.accumulate(broken[:, ::-1], axis=1)[:, ::-1]
    reckoned = np.concatenate([~cut, known[:, -1:]], axis=1)
    age = np.where(reckoned, clock[:, -1:] - clock, np.inf)
    # The clock is a sum of physics steps: a reading on a bin's edge goes to the older bin.
    bins = np.floor(age / PROFILE_BIN_SECONDS + TIME_TOLERANCE)
    use = reckoned & np.isfinite(ranges) & (bins < PROFILE_BINS)
    member = use[..., None] & (bins[..., None] == np.arange(PROFILE_BINS))
    deck = np.where(use, drone - ranges, 0.0)
    counts = member.sum(axis=1)
    heights = np.einsum("krb,kr->kb", member, deck) / np.maximum(counts, 1)
    return np.concatenate([counts > 0, heights / HEAVE_SCALE], axis=1).astype(np.float32)


def readings_features(readings, profile: bool = False) -> np.ndarray:
    """:func:`sensor_features` of one drone's readings (an ``info`` or its sensor view)."""
    history = [readings["range_history"]]
    return sensor_features([readings["range"]], [readings["baro_altitude"]], history, profile)[0]


def sensor_observation_space(frames: spaces.Box, profile: bool = False) -> spaces.Dict:
    """What a ``train-sb3`` model sees: the env's ``frames`` and the sensor features
    (followed by the deck profile when ``profile``)."""
    features = spaces.Box(-np.inf, np.inf, (SENSOR_COUNTS[profile],), np.float32)
    return spaces.Dict({FRAMES: frames, SENSORS: features})


def reads_sensors(space: spaces.Space) -> bool:
    """Whether a model's observation space is :func:`sensor_observation_space`'s."""
    return isinstance(space, spaces.Dict) and set(space.spaces) == {FRAMES, SENSORS}


def reads_profile(space: spaces.Space) -> bool:
    """Whether a model that reads the sensors reads the deck profile after them."""
    return space[SENSORS].shape == (SENSOR_COUNTS[1],)


def load_sb3_model(path: str):
    """A saved Stable-Baselines3 model of any of the usual algorithms, on the CPU; a
    one-line error when it is missing, not a zip, or none of them."""
    try:
        import stable_baselines3 as sb3
    except ImportError as error:
        raise ValueError(
            "sb3: agents need stable-baselines3: pip install 'deckland[sb3]'"
        ) from error
    import zipfile

    if not zipfile.is_zipfile(path):
        raise ValueError(f"sb3 model {path!r} is missing or not a Stable-Baselines3 zip")
    # The zip does not name its algorithm outside pickled data: try the usual ones.
    for cls in (sb3.PPO, sb3.SAC, sb3.DQN, sb3.A2C, sb3.TD3):
        try:
            return cls.load(path, device="cpu")
        except Exception:  # noqa: BLE001 - not this algorithm; the next one
            continue
    raise ValueError(f"sb3 model {path!r} is not a PPO, SAC, DQN, A2C or TD3 model")


class SB3Agent:
    """A Stable-Baselines3 model (a saved zip, or a model or policy in memory), played
    deterministically. ``task``, when known (a shipped policy's), names what it plays;
    ``control``, for a set-point model, the continuous landing's step it flies (the env's
    own by default)."""

    def __init__(self, model, task: str | None = None, control: dict | None = None) -> None:
        self.model = load_sb3_model(model) if isinstance(model, str) else model
        self.sensors: np.ndarray | None = None
        self.task = task
        if isinstance(self.model.action_space, spaces.Box):
            # train-sb3 learns on the continuous landing's own step, and neither a zip nor
            # a policy file records the step: a set-point model flies that one unless told.
            self.control = dict(DEFAULT_CONTROL if control is None else control)
            """The env's step this agent flies (``LandingContinuous-v0``'s arguments)."""
        elif control is not None:
            raise ValueError(
                f"control= is the continuous landing's step, for a set-point model; this"
                f" model's actions are {self.model.action_space}"
            )

    @property
    def env_id(self) -> str | None:
        """The env of its ``task`` (None when the task is not known)."""
        from deckland.envs.tasks import TASKS

        return None if self.task is None else TASKS[self.task].env_id

    @property
    def action_space(self) -> spaces.Space:
        """The action space the model was trained in (``make_agent`` checks it)."""
        return self.model.action_space

    def reset(self) -> None:
        self.sensors = None

    def observe(self, readings) -> None:
        """The drone's sensors after each reset and step, for a model that reads them."""
        space = self.model.observation_space
        if reads_sensors(space):
            self.sensors = readings_features(readings, reads_profile(space))

    def act(self, observation):
        if reads_sensors(self.model.observation_space):
            if self.sensors is None:
                raise ValueError(
                    "this sb3 model reads the drone's sensors: call observe(readings) before act()"
                )
            observation = {FRAMES: observation, SENSORS: self.sensors}
        action, _ = self.model.predict(observation, deterministic=True)
        if isinstance(self.action_space, spaces.Box):
            return np.asarray(action, self.action_space.dtype)
        array = np.asarray(action)
        return int(array) if array.shape == () else action
