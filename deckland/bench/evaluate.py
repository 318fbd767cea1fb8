"""Evaluation of an agent on a task: success rate, spread across textures, steps, misses."""

from __future__ import annotations

from collections import defaultdict

import gymnasium as gym
import numpy as np
from tqdm import tqdm


def evaluate(
    agent, env_id: str, episodes: int = 100, seed: int = 0, progress: bool = True, **env_kwargs
) -> dict:
    """Run ``episodes`` episodes with seeds ``seed, seed+1, …``; every agent gets the same cases."""
    env = gym.make(env_id, **env_kwargs)
    by_texture = defaultdict(list)
    steps_to_success = []
    misses = 0
    for k in tqdm(
        range(episodes), desc=f"eval {env_id.split('/')[-1]}", unit="ep", disable=not progress
    ):
        obs, info = env.reset(seed=seed + k)
        agent.reset()
        observe = getattr(agent, "observe", None)  # sensors besides the camera, if it reads any
        if observe:
            observe(info)
        steps = 0
        while True:
            obs, reward, terminated, truncated, info = env.step(agent.act(obs))
            steps += 1
            if observe:
                observe(info)
            if terminated or truncated:
                break
        success = bool(info["success"])
        by_texture[info["texture"]].append(success)
        if success:
            steps_to_success.append(steps)
        elif terminated:
            misses += 1  # a trigger, descent end or landing outside the target
    rates = [float(np.mean(v)) for v in by_texture.values()]
    total = [s for v in by_texture.values() for s in v]
    return {
        "env": env_id,
        "episodes": episodes,
        "success_rate": float(np.mean(total)),
        "std_across_textures": float(np.std(rates)),
        "mean_steps_to_success": float(np.mean(steps_to_success)) if steps_to_success else None,
        "off_target_ends": misses,
        "per_texture": {t: float(np.mean(v)) for t, v in sorted(by_texture.items())},
        "env_kwargs": {
            k: (v if isinstance(v, (int, float, str, bool)) or v is None else str(v))
            for k, v in env_kwargs.items()
        },
    }
