"""Evaluation of an agent on a task: one ``evaluate``, one ``summarise``, the Wilson interval
and the paired difference's interval.

Every figure deckland reports (training's periodic evaluation, the benchmark, the demo,
human sessions) goes through :func:`summarise`, so they all mean the same thing.
"""

from __future__ import annotations

import math
from collections import defaultdict

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import deckland.checks as checks
from deckland.envs.base import agent_view, check_control, check_plays


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % for z = 1.96).

    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0 or 1, and
    it shows when two agents a few points apart on one run are not told apart.
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials and trials >= 1, got {successes}/{trials}")
    p = successes / trials
    scale = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / scale
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / scale
    return max(0.0, centre - half), min(1.0, centre + half)


def paired_difference_interval(
    before: list[int], after: list[int], z: float = 1.96
) -> tuple[float, float, float]:
    """Mean difference in success (after − before) over the same episodes, and its
    interval (95 % for z = 1.96; the normal approximation of the paired differences).

    Only the episodes where the two differ add to the spread, so the interval is narrower
    than one for two independent rates. It needs more than a few such episodes: with none,
    or all of one sign, its width is zero.
    """
    if len(before) != len(after) or len(before) < 2:
        raise ValueError(
            f"need the same episodes, at least two, for both; got {len(before)} and {len(after)}"
        )
    differences = np.asarray(after, float) - np.asarray(before, float)
    mean = float(differences.mean())
    half = z * float(differences.std(ddof=1)) / math.sqrt(len(differences))
    return mean, mean - half, mean + half


def summarise(episodes: list[dict], env_id: str, env_kwargs: dict | None = None) -> dict:
    """The result of a set of episodes, each ``{"texture", "success", "steps",
    "off_target"}`` (and, after a touchdown, ``impact_speed``, ``touchdown_tilt``,
    ``touchdown_error``): success rate and its 95 % interval, spread across textures, mean
    steps to success, ends off the target (a trigger, descent end or landing outside it),
    and how the touchdowns went."""
    if not episodes:
        raise ValueError(f"no episodes to summarise for {env_id}")
    by_texture = defaultdict(list)
    for episode in episodes:
        by_texture[episode["texture"]].append(bool(episode["success"]))
    rates = [float(np.mean(v)) for v in by_texture.values()]
    total = [s for v in by_texture.values() for s in v]
    steps = [e["steps"] for e in episodes if e["success"]]
    touchdowns = [e for e in episodes if "impact_speed" in e]
    return {
        "env": env_id,
        "episodes": len(episodes),
        "success_rate": float(np.mean(total)),
        "success_ci95": list(wilson_interval(sum(total), len(total))),
        "std_across_textures": float(np.std(rates)),
        "mean_steps_to_success": float(np.mean(steps)) if steps else None,
        "off_target_ends": sum(bool(e["off_target"]) for e in episodes),
        "per_texture": {t: float(np.mean(v)) for t, v in sorted(by_texture.items())},
        # Over the episodes that touched down (None without any): the means, and the worst
        # impact, for the landing tasks.
        "touchdowns": len(touchdowns),
        **{
            f"mean_{key}": float(np.mean([e[key] for e in touchdowns])) if touchdowns else None
            for key in ("touchdown_error", "impact_speed", "touchdown_tilt")
        },
        "max_impact_speed": max((e["impact_speed"] for e in touchdowns), default=None),
        # Why touchdowns failed: off the marker, or on it but too hard or on too steep a deck.
        "off_pad": sum(not e.get("touchdown_on_pad", True) for e in touchdowns),
        "too_hard_or_steep": sum(
            e.get("touchdown_on_pad", False) and not e["success"] for e in touchdowns
        ),
        "env_kwargs": {
            k: (v if isinstance(v, (int, float, str, bool)) or v is None else str(v))
            for k, v in (env_kwargs or {}).items()
        },
    }


def run_episode(agent, env, seed: int) -> dict:
    """One episode of ``agent`` on ``env`` from ``reset(seed=seed)``; its record for
    :func:`summarise`. Agents with ``observe(readings)`` get the drone's sensor readings
    after every reset and step (``agent_view``: never the ground truth of ``info``).

    An agent that declares an action space other than the env's (``action_space``,
    ``n_actions``, a model's task), or a step other than the env's (``control``), is
    refused before the episode starts."""
    seed = checks.seed("seed", seed)
    name = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
    check_plays(agent, env.action_space, name)
    check_control(agent, env, name)
    obs, info = env.reset(seed=seed)
    agent.reset()
    observe = getattr(agent, "observe", None)
    if observe:
        observe(agent_view(info, agent))
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        steps += 1
        if observe:
            observe(agent_view(info, agent))
        if terminated or truncated:
            break
    success = bool(info["success"])
    record = {
        "seed": seed,
        "texture": info["texture"],
        "success": success,
        "steps": steps,
        "off_target": bool(terminated and not success),
    }
    if "impact_speed" in info:  # a touchdown: how hard, how steep, how far off
        record["impact_speed"] = float(info["impact_speed"])
        record["touchdown_tilt"] = float(info["touchdown_tilt"])
        record["touchdown_error"] = float(np.hypot(*info["touchdown_offset"]))
        record["touchdown_on_pad"] = bool(info["touchdown_on_pad"])
    return record


def evaluate(
    agent, env_id: str, episodes: int = 100, seed: int = 0, progress: bool = True, **env_kwargs
) -> dict:
    """Run ``episodes`` episodes with seeds ``seed, seed+1, …``; every agent gets the same cases."""
    episodes = checks.positive_int("episodes", episodes)
    seed = checks.seed("seed", seed)
    env = gym.make(env_id, **env_kwargs)
    check_plays(agent, env.action_space, env_id)
    records = [
        run_episode(agent, env, seed + k)
        for k in tqdm(
            range(episodes), desc=f"eval {env_id.split('/')[-1]}", unit="ep", disable=not progress
        )
    ]
    return summarise(records, env_id, env_kwargs)
