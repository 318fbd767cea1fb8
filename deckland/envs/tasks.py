"""The one table of the landing tasks: task name → env id → named actions → step limit.

Every other module takes env ids, action counts and action numbers from here, so that a
task's interface is written once.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from gymnasium import spaces

SETPOINTS = 4
"""The continuous task's action: (forward, left, up, yaw-left) set-points in [-1, 1]."""


class DetectionAction(IntEnum):
    """``deckland/LandmarkDetection-v0``: four moves along the body axes, then trigger."""

    FORWARD = 0
    BACKWARD = 1
    LEFT = 2
    RIGHT = 3
    TRIGGER = 4


class DescentAction(IntEnum):
    """``deckland/VerticalDescent-v0``: the same four moves, then descend by about 1 m."""

    FORWARD = 0
    BACKWARD = 1
    LEFT = 2
    RIGHT = 3
    DESCEND = 4


class LandingAction(IntEnum):
    """``deckland/Landing-v0``: the four moves, hover, descend, and land until touchdown."""

    FORWARD = 0
    BACKWARD = 1
    LEFT = 2
    RIGHT = 3
    STOP = 4
    DESCEND = 5
    LAND = 6


MOVES = tuple(DetectionAction)[:4]
"""The four lateral moves; every discrete task numbers them 0-3 in this order."""


@dataclass(frozen=True)
class Task:
    """One landing task as the rest of deckland sees it."""

    name: str
    env_id: str
    module: str
    """Module of ``deckland.envs`` that defines the env classes."""
    env_class: str
    max_steps: int
    actions: type[IntEnum] | None
    """The named discrete actions; None for the continuous task (a ``Box``)."""
    final_action: int | None = None
    """The action that ends the task (trigger, the last descend, land): the one a trigger
    margin holds back."""
    explore_action: int | None = None
    """The action that ε-exploration's bias ρ favours (descend; detection: trigger)."""

    def action_space(self) -> spaces.Space:
        """The env's action space, known without building the env."""
        if self.actions is None:
            return spaces.Box(-1.0, 1.0, (SETPOINTS,), np.float32)
        return spaces.Discrete(len(self.actions))

    @property
    def n_actions(self) -> int:
        if self.actions is None:
            raise ValueError(f"task {self.name!r} has continuous actions, not a count")
        return len(self.actions)


TASKS: dict[str, Task] = {
    task.name: task
    for task in (
        Task(
            "detection",
            "deckland/LandmarkDetection-v0",
            "detection",
            "LandmarkDetectionEnv",
            20,
            DetectionAction,
            DetectionAction.TRIGGER,
            DetectionAction.TRIGGER,
        ),
        Task(
            "descent",
            "deckland/VerticalDescent-v0",
            "descent",
            "VerticalDescentEnv",
            40,
            DescentAction,
            DescentAction.DESCEND,
            DescentAction.DESCEND,
        ),
        Task(
            "landing",
            "deckland/Landing-v0",
            "landing",
            "LandingEnv",
            80,
            LandingAction,
            LandingAction.LAND,
            LandingAction.DESCEND,
        ),
        Task(
            "continuous",
            "deckland/LandingContinuous-v0",
            "continuous",
            "LandingContinuousEnv",
            80,
            None,
        ),
    )
}
DISCRETE_TASKS = tuple(name for name, task in TASKS.items() if task.actions is not None)
"""The tasks a DQN can learn (its actions are a numbered table)."""
ENV_IDS = {task.env_id: task for task in TASKS.values()}
"""Env id → its task."""


def task_of_env(env_id: str) -> Task:
    """The task of ``env_id``, or a ValueError naming the valid ids."""
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env {env_id!r}; valid: {', '.join(ENV_IDS)}")
    return ENV_IDS[env_id]


def get_task(name: str, discrete: bool = False) -> Task:
    """Task ``name``, or a ValueError naming the valid ones (only DQN's with ``discrete``)."""
    valid = DISCRETE_TASKS if discrete else tuple(TASKS)
    if name not in valid:
        raise ValueError(f"unknown task {name!r}; valid: {', '.join(valid)}")
    return TASKS[name]
