"""The landing tasks as gymnasium environments (registered on ``import deckland``)."""

from __future__ import annotations

import gymnasium as gym

from deckland.envs.continuous import LandingContinuousEnv, LandingContinuousVectorEnv
from deckland.envs.descent import VerticalDescentEnv, VerticalDescentVectorEnv
from deckland.envs.detection import LandmarkDetectionEnv, LandmarkDetectionVectorEnv
from deckland.envs.landing import LandingEnv, LandingVectorEnv

ENV_IDS = {
    "deckland/LandmarkDetection-v0": ("detection", LandmarkDetectionEnv, 20),
    "deckland/VerticalDescent-v0": ("descent", VerticalDescentEnv, 40),
    "deckland/Landing-v0": ("landing", LandingEnv, 80),
    "deckland/LandingContinuous-v0": ("continuous", LandingContinuousEnv, 80),
}


def register_envs() -> None:
    for env_id, (module, cls, steps) in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        vector = cls.__name__.replace("Env", "VectorEnv")
        gym.register(
            id=env_id,
            entry_point=f"deckland.envs.{module}:{cls.__name__}",
            vector_entry_point=f"deckland.envs.{module}:{vector}",
            max_episode_steps=steps,
        )


__all__ = [
    "ENV_IDS",
    "LandingContinuousEnv",
    "LandingContinuousVectorEnv",
    "LandingEnv",
    "LandingVectorEnv",
    "LandmarkDetectionEnv",
    "LandmarkDetectionVectorEnv",
    "VerticalDescentEnv",
    "VerticalDescentVectorEnv",
    "register_envs",
]
