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
_RANGE = HISTORY_COLUMNS.index("range")
_CLIMB = HISTORY_COLUMNS.index("climb_rate")


def sensor_features(ranges, baro_altitudes, histories) -> np.ndarray:
    """(k, SENSOR_FEATURES) float32 features of k drones' readings: ``ranges`` (k,) in m
    (infinite without an echo), ``baro_altitudes`` (k,) in m and ``histories`` (k, rows,
    3), the ``range_history`` of their infos. Every entry is finite: a missing echo is a
    0 flag and a 0 range, not an infinity a network cannot take."""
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


def readings_features(readings) -> np.ndarray:
    """:func:`sensor_features` of one drone's readings (an ``info`` or its sensor view)."""
    return sensor_features(
        [readings["range"]], [readings["baro_altitude"]], [readings["range_history"]]
    )[0]


def sensor_observation_space(frames: spaces.Box) -> spaces.Dict:
    """What a ``train-sb3`` model sees: the env's ``frames`` and the sensor features."""
    features = spaces.Box(-np.inf, np.inf, (SENSOR_FEATURES,), np.float32)
    return spaces.Dict({FRAMES: frames, SENSORS: features})


def reads_sensors(space: spaces.Space) -> bool:
    """Whether a model's observation space is :func:`sensor_observation_space`'s."""
    return isinstance(space, spaces.Dict) and set(space.spaces) == {FRAMES, SENSORS}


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
    deterministically. ``task``, when known (a shipped policy's), names what it plays."""

    def __init__(self, model, task: str | None = None) -> None:
        self.model = load_sb3_model(model) if isinstance(model, str) else model
        self.sensors: np.ndarray | None = None
        self.task = task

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
        if reads_sensors(self.model.observation_space):
            self.sensors = readings_features(readings)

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
