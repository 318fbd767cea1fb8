"""Evaluation of an agent on a task: success rate, spread across textures, steps, misses."""

from __future__ import annotations

import math
from collections import defaultdict

import gymnasium as gym
import numpy as np
from tqdm import tqdm


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % for z = 1.96).

    With 100 episodes a rate near 0.85 is known only to about ±0.07, so two agents (or two
    trainings) 0.04 apart on one benchmark run are not told apart; the interval says so.
    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0 or 1.
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials and trials >= 1, got {successes}/{trials}")
    p = successes / trials
    scale = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / scale
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / scale
    return max(0.0, centre - half), min(1.0, centre + half)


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
        "success_ci95": list(wilson_interval(sum(total), len(total))),
        "std_across_textures": float(np.std(rates)),
        "mean_steps_to_success": float(np.mean(steps_to_success)) if steps_to_success else None,
        "off_target_ends": misses,
        "per_texture": {t: float(np.mean(v)) for t, v in sorted(by_texture.items())},
        "env_kwargs": {
            k: (v if isinstance(v, (int, float, str, bool)) or v is None else str(v))
            for k, v in env_kwargs.items()
        },
    }
