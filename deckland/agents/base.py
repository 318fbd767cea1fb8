"""The interface every agent of the benchmark shares: ``reset()`` and ``act(observation)``."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Agent(Protocol):
    """Anything that picks a discrete action from a (4, 84, 84) observation."""

    def reset(self) -> None:
        """Forget the last episode."""

    def act(self, observation: np.ndarray) -> int:
        """The action to take now."""

    # Optional: ``observe(info)``, called after every reset and step with the env's
    # ``info``, for agents that read the drone's other sensors (the hierarchy reads the
    # altimeter, ``height_above_deck``). Evaluation calls it when an agent has it.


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
