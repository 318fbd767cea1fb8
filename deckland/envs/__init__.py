"""The landing tasks as gymnasium environments (registered on ``import deckland``)."""

from __future__ import annotations

import gymnasium as gym

from deckland.envs.base import replay_memory_bytes
from deckland.envs.continuous import LandingContinuousEnv, LandingContinuousVectorEnv
from deckland.envs.descent import VerticalDescentEnv, VerticalDescentVectorEnv
from deckland.envs.detection import LandmarkDetectionEnv, LandmarkDetectionVectorEnv
from deckland.envs.landing import LandingEnv, LandingVectorEnv
from deckland.envs.tasks import (
    ENV_IDS,
    TASKS,
    DescentAction,
    DetectionAction,
    LandingAction,
    Task,
    get_task,
    task_of_env,
)


def register_envs() -> None:
    """Register every task of :data:`TASKS` with gymnasium (once)."""
    for task in TASKS.values():
        if task.env_id in gym.registry:
            continue
        vector = task.env_class.replace("Env", "VectorEnv")
        gym.register(
            id=task.env_id,
            entry_point=f"deckland.envs.{task.module}:{task.env_class}",
            vector_entry_point=f"deckland.envs.{task.module}:{vector}",
            # The continuous landing's step count follows its hold (its limit is in flight
            # time), so its core, not a fixed TimeLimit, ends its episodes.
            max_episode_steps=None if task.name == "continuous" else task.max_steps,
        )


__all__ = [
    "ENV_IDS",
    "TASKS",
    "DescentAction",
    "DetectionAction",
    "LandingAction",
    "LandingContinuousEnv",
    "LandingContinuousVectorEnv",
    "LandingEnv",
    "LandingVectorEnv",
    "LandmarkDetectionEnv",
    "LandmarkDetectionVectorEnv",
    "Task",
    "VerticalDescentEnv",
    "VerticalDescentVectorEnv",
    "get_task",
    "register_envs",
    "replay_memory_bytes",
    "task_of_env",
]
