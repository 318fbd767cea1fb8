"""The interface every agent of the benchmark shares: ``reset()`` and ``act(observation)``."""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

INPUT_NORMS = ("unit", "frame")
"""How the uint8 frames enter the network. ``unit``: scaled to [0, 1] (SPEC, QLaB).
``frame``: each frame standardised to mean 0.5 and standard deviation 0.25 (see
``deckland.agents.dqn.standardise_frames``)."""
HIDDEN = 512
"""Width of the Q-network's dense layer between its trunk and its Q-values (QLaB's and
Nature's)."""


@runtime_checkable
class Agent(Protocol):
    """Anything that picks a discrete action from a (4, 84, 84) observation."""

    def reset(self) -> None:
        """Forget the last episode."""

    def act(self, observation: np.ndarray) -> int:
        """The action to take now."""

    # Optional: ``observe(readings)``, called after every reset and step with the drone's
    # sensor readings (``deckland.envs.base.SENSOR_KEYS``: the range finder's ``range``,
    # the barometer's ``baro_altitude``), for agents that read more than the camera.
    # Evaluation calls it when an agent has it, and never shows an agent ground truth
    # unless it sets ``privileged = True``.


class RandomAgent:
    """Uniformly random actions (the thesis's lower baseline)."""

    def __init__(self, n_actions: int, seed: int | None = None) -> None:
        if n_actions < 1:
            raise ValueError(f"n_actions must be >= 1, got {n_actions}")
        self.n_actions = n_actions
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def act(self, observation: np.ndarray) -> int:
        return int(self.rng.integers(self.n_actions))


class HeightEstimate:
    """The drone's height above what is below it, from its sensors: the range finder's
    when it has an echo; when an echo drops out, the last echo moved by the barometer's
    change since (the barometer's own offset and the deck's height cancel out); before
    any echo (beyond the range finder's reach), the barometer alone."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.last_range: float | None = None
        self.last_baro = 0.0

    def update(self, readings) -> float:
        measured, baro = float(readings["range"]), float(readings["baro_altitude"])
        if math.isfinite(measured):
            self.last_range, self.last_baro = measured, baro
            return measured
        if self.last_range is not None:
            return self.last_range + baro - self.last_baro
        return baro
