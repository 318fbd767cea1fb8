"""The evaluation protocol of SPEC §7 as one command: ``deckland bench``.

Every agent plays every test of the chosen suites that is of its task, with the same
seeds (episode k of a test is ``reset(seed=base + k)`` for every agent, so all agents
meet the same start poses and textures). Jobs (agent × test) run in parallel over the
cores; each job builds its agent in its own process from the agent's name, so any
agent can be named on the command line:

* ``random``, ``ar-tracker``, ``expert`` (the privileged teacher, an upper reference);
* a shipped model (``detection-multi``, …) or a model file (``runs/NAME/model.pt``);
* ``hierarchy`` / ``hierarchy-marine`` (detection → descent → touchdown with the
  multi / marine models) for the landing suite;
* ``sb3:PATH.zip`` — a Stable-Baselines3 model; ``module:callable`` — a Python factory
  returning an object with ``act(observation)`` (and optionally ``reset()``);
* ``human`` — the saved sessions of ``deckland play`` (``--human DIR``).
"""

from __future__ import annotations

import importlib
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

DETECTION = "deckland/LandmarkDetection-v0"
DESCENT = "deckland/VerticalDescent-v0"
LANDING = "deckland/Landing-v0"
TASK_OF_ENV = {DETECTION: "detection", DESCENT: "descent", LANDING: "landing"}
FLOATING = ("usv-static", "usv-roll", "usv-pitch", "usv-roll-pitch")
SEED = 20_000
"""Base seed of the protocol (episode k: seed SEED + k); training never uses it."""


@dataclass(frozen=True)
class Test:
    name: str
    env_id: str
    kwargs: dict = field(default_factory=dict)

    @property
    def task(self) -> str:
        return TASK_OF_ENV[self.env_id]


def _floating(env_id: str) -> list[Test]:
    return [Test(p, env_id, {"textures": "water-test", "platform": p}) for p in FLOATING]


SUITES: dict[str, list[Test]] = {
    "detection": [
        Test("uniform textures", DETECTION, {"textures": "test"}),
        Test("altitude 15 m", DETECTION, {"textures": "test", "altitude": 15.0}),
        Test("altitude 10 m", DETECTION, {"textures": "test", "altitude": 10.0}),
        Test("corrupted marker", DETECTION, {"textures": "test", "marker": "mbzirc-corrupted"}),
        Test("mosaic", DETECTION, {"textures": "mosaic"}),
        Test("cluttered scenes", DETECTION, {"textures": "cluttered"}),
    ],
    "descent": [
        Test("uniform textures", DESCENT, {"textures": "test"}),
        Test("corrupted marker", DESCENT, {"textures": "test", "marker": "mbzirc-corrupted"}),
        Test("mosaic", DESCENT, {"textures": "mosaic"}),
        Test("cluttered scenes", DESCENT, {"textures": "cluttered"}),
    ],
    "floating-detection": _floating(DETECTION),
    "floating-descent": _floating(DESCENT),
    "landing": [
        Test("static pad", LANDING, {"textures": "test"}),
        Test("usv-roll-pitch", LANDING, {"textures": "water-test", "platform": "usv-roll-pitch"}),
    ],
}
SUITE_NAMES = (*SUITES, "all")

# The thesis's tables: which tests each overall figure averages, and its figures.
TABLES = {
    "detection": (
        "Table 5.2 — landmark detection, static pad (uniform, mixed, realistic)",
        ("uniform textures", "mosaic", "cluttered scenes"),
        {"DQN-multi": 0.85, "DQN-single": 0.32, "AR-tracker": 0.92, "random": 0.04, "human": 0.88},
    ),
    "floating-detection": (
        "Table 5.3 — landmark detection, floating deck",
        FLOATING,
        {"DQN-marine": 0.88, "DQN-multi": 0.44, "AR-tracker": 0.95, "random": 0.06},
    ),
    "descent": (
        "Table 5.5 — vertical descent, static pad (uniform, mixed, realistic)",
        ("uniform textures", "mosaic", "cluttered scenes"),
        {"DQN-multi": 0.87, "DQN-single": 0.41, "AR-tracker": 0.96, "random": 0.01, "human": 0.91},
    ),
    "floating-descent": (
        "Table 5.6 — vertical descent, floating deck",
        FLOATING,
        {"DQN-marine": 0.81, "DQN-multi": 0.48, "AR-tracker": 0.64, "random": 0.02},
    ),
}
# The thesis's per-test figures (chapter 5's text and bar charts), by suite, test, agent.
THESIS_TESTS = {
    "detection": {
        "uniform textures": {
            "DQN-multi": 0.91,
            "DQN-single": 0.39,
            "human": 0.90,
            "AR-tracker": 0.95,
            "random": 0.04,
        },
        "altitude 15 m": {"DQN-multi": 0.95},
        "altitude 10 m": {"DQN-multi": 0.93},
        "corrupted marker": {"DQN-multi": 0.81, "AR-tracker": 0.0},
        "mosaic": {"DQN-multi": 0.84, "DQN-single": 0.09, "human": 0.88, "AR-tracker": 0.82},
        "cluttered scenes": {
            "DQN-multi": 0.57,
            "DQN-single": 0.05,
            "human": 0.81,
            "random": 0.03,
            "AR-tracker": 0.84,
        },
    },
    "floating-detection": {
        "usv-static": {"DQN-marine": 0.94, "DQN-multi": 0.41, "AR-tracker": 1.0, "random": 0.06},
        "usv-roll": {"DQN-marine": 0.62, "DQN-multi": 0.42, "AR-tracker": 0.96, "random": 0.06},
        "usv-pitch": {"DQN-marine": 0.98, "DQN-multi": 0.49, "AR-tracker": 0.89, "random": 0.06},
        "usv-roll-pitch": {
            "DQN-marine": 0.98,
            "DQN-multi": 0.43,
            "AR-tracker": 0.94,
            "random": 0.06,
        },
    },
    "descent": {
        "uniform textures": {
            "DQN-multi": 0.89,
            "DQN-single": 0.44,
            "human": 0.91,
            "AR-tracker": 0.98,
        },
        "corrupted marker": {"DQN-multi": 0.51, "AR-tracker": 0.0},
        "mosaic": {
            "DQN-multi": 0.82,
            "DQN-single": 0.40,
            "human": 0.92,
            "random": 0.01,
            "AR-tracker": 0.82,
        },
        "cluttered scenes": {
            "DQN-multi": 0.81,
            "DQN-single": 0.17,
            "human": 0.88,
            "random": 0.01,
            "AR-tracker": 0.91,
        },
    },
    "floating-descent": {
        "usv-static": {"DQN-marine": 0.81, "DQN-multi": 0.51, "AR-tracker": 0.53, "random": 0.0},
        "usv-roll": {"DQN-marine": 0.75, "DQN-multi": 0.45, "AR-tracker": 0.60, "random": 0.0},
        "usv-pitch": {"DQN-marine": 0.80, "DQN-multi": 0.47, "AR-tracker": 0.71, "random": 0.0},
        "usv-roll-pitch": {
            "DQN-marine": 0.79,
            "DQN-multi": 0.49,
            "AR-tracker": 0.75,
            "random": 0.0,
        },
    },
}
# Our agents' counterparts in the thesis's tables.
THESIS_NAME = {
    "random": "random",
    "ar-tracker": "AR-tracker",
    "human": "human",
    "detection-multi": "DQN-multi",
    "descent-multi": "DQN-multi",
    "detection-marine": "DQN-marine",
    "descent-marine": "DQN-marine",
}


# ----------------------------------------------------------------------------- agents


class _CallableAgent:
    def __init__(self, policy) -> None:
        self.policy = policy

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def act(self, observation):
        act = getattr(self.policy, "act", self.policy)
        return int(np.asarray(act(observation)))


class _SB3Agent:
    def __init__(self, path: str) -> None:
        try:
            from stable_baselines3.common.base_class import BaseAlgorithm
        except ImportError as error:
            raise ValueError(
                "sb3: agents need stable-baselines3: pip install 'deckland[sb3]'"
            ) from error
        import zipfile

        import stable_baselines3 as sb3

        if not zipfile.is_zipfile(path):
            raise ValueError(f"sb3 model {path!r} is missing or not a Stable-Baselines3 zip")
        # The zip does not name its algorithm outside pickled data: try the usual ones.
        for cls in (sb3.DQN, sb3.PPO, sb3.A2C):
            try:
                self.model: BaseAlgorithm = cls.load(path, device="cpu")
                break
            except Exception:  # noqa: BLE001 - not this algorithm; the next one
                continue
        else:
            raise ValueError(f"sb3 model {path!r} is not a DQN, PPO or A2C model")

    def reset(self) -> None:
        pass

    def act(self, observation):
        action, _ = self.model.predict(observation, deterministic=True)
        return int(np.asarray(action))


def agent_tasks(name: str) -> tuple[str, ...]:
    """The tasks agent ``name`` plays (which tests of a suite it is run on)."""
    from deckland.agents.models import registry

    if name == "random":
        return ("detection", "descent", "landing")
    if name == "expert":
        return ("detection", "descent", "landing")
    if name in ("ar-tracker", "human"):
        return ("detection", "descent")
    if name.startswith("hierarchy"):
        return ("landing",)
    if name in registry():
        return (registry()[name]["task"],)
    if name.endswith(".pt"):
        from deckland.agents.train import model_task

        return (model_task(name),)
    # sb3 and callables: whatever env they are pointed at; by default the detection task.
    return ("detection", "descent", "landing")


def make_agent(name: str, env_id: str, seed: int = 0):
    """Build agent ``name`` for ``env_id`` (see the module docstring for the names)."""
    if name.startswith("hierarchy"):
        from deckland.agents.hierarchy import shipped_hierarchy

        return shipped_hierarchy("marine" if name == "hierarchy-marine" else "multi", seed)
    if name == "expert":
        return ExpertAgent(TASK_OF_ENV[env_id])
    if name.startswith("sb3:"):
        return _SB3Agent(name[4:])
    if ":" in name and not Path(name).exists():
        module, _, attribute = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"cannot import policy {name!r}: {error}") from error
        return _CallableAgent(factory())
    return _named_agent(name, env_id, seed=seed)


def _named_agent(name: str, env_id: str, seed: int = 0):
    """A named agent for a task: ``random``, ``ar-tracker``, a shipped model name
    (``detection-multi``, …) or a model file (``runs/NAME/model.pt``)."""
    import gymnasium as gym

    from deckland.agents import RandomAgent
    from deckland.classic.ar_agent import ARTrackerAgent

    if name.endswith(".pt") or Path(name).is_file() or name in _shipped_models():
        from deckland.agents.models import load_model

        agent = load_model(name, seed=seed)
        if agent.env_id != env_id:
            raise ValueError(
                f"model {name!r} was trained for {agent.task} ({agent.env_id}), not {env_id}:"
                f" pass --env {agent.env_id} or another model"
            )
        return agent
    if name == "random":
        return RandomAgent(gym.spec(env_id).make().action_space.n, seed=seed)
    if name == "ar-tracker":
        tasks = {
            "deckland/LandmarkDetection-v0": "detection",
            "deckland/VerticalDescent-v0": "descent",
        }
        if env_id not in tasks:
            raise ValueError(f"the ar-tracker plays {', '.join(tasks)}, not {env_id!r}")
        return ARTrackerAgent(tasks[env_id], seed=seed)
    shipped = ", ".join(_shipped_models())
    raise ValueError(
        f"unknown agent {name!r}; valid agents: random, ar-tracker, a shipped model"
        f" ({shipped or 'none shipped'}), or a model file such as runs/NAME/model.pt"
    )


def _shipped_models() -> list[str]:
    from deckland.agents.models import model_names

    return model_names()


class ExpertAgent:
    """The privileged expert (true offsets from ``info``): an upper reference, not a pilot."""

    def __init__(self, task: str) -> None:
        self.task = task
        self.info = None

    def reset(self) -> None:
        self.info = None

    def observe(self, info: dict) -> None:
        self.info = info

    def act(self, observation) -> int:
        from deckland.agents.expert import expert_actions

        return int(expert_actions(self.task, self.info["offset"][None], [self.info["uav_yaw"]])[0])


# ----------------------------------------------------------------------------- running


def _job(agent_name: str, suite: str, test: Test, episodes: int) -> dict:
    import torch

    from deckland.bench.evaluate import evaluate

    torch.set_num_threads(1)  # one job per core
    agent = make_agent(agent_name, test.env_id)
    result = evaluate(agent, test.env_id, episodes, seed=SEED, progress=False, **test.kwargs)
    return {"agent": agent_name, "suite": suite, "test": test.name, **result}


def run_bench(
    agents: list[str],
    suites: list[str],
    episodes: int = 100,
    workers: int | None = None,
    human: str | Path | None = None,
    progress: bool = True,
) -> list[dict]:
    """Every agent × every test of its task in ``suites``; one result dict per pair."""
    unknown = [s for s in suites if s not in SUITE_NAMES]
    if unknown:
        raise ValueError(f"unknown suite {unknown[0]!r}; valid: {', '.join(SUITE_NAMES)}")
    if "all" in suites:
        suites = list(SUITES)
    jobs = []
    for agent in agents:
        if agent == "human":
            continue
        tasks = agent_tasks(agent)
        for suite in suites:
            for test in SUITES[suite]:
                if test.task in tasks:
                    jobs.append((agent, suite, test))
    if not jobs and not human:
        raise ValueError(
            f"none of the agents {agents} plays a test of the suites {suites}: a detection"
            " model plays the detection suites, the hierarchy the landing suite"
        )
    # Build each agent once here so that a bad name fails before the pool starts.
    for agent in {a for a, _, _ in jobs}:
        make_agent(agent, next(t.env_id for a, _, t in jobs if a == agent))
    results = []
    workers = workers or min(len(jobs) or 1, os.cpu_count() or 1)
    bar = tqdm(total=len(jobs), desc="bench", unit="test", disable=not progress)
    if workers <= 1:
        for job in jobs:
            results.append(_job(*job, episodes))
            bar.update()
    else:
        with ProcessPoolExecutor(workers) as pool:
            futures = [pool.submit(_job, *job, episodes) for job in jobs]
            for future in as_completed(futures):
                results.append(future.result())
                bar.update()
    bar.close()
    if human:
        from deckland.bench.play import load_sessions

        wanted = {(s, t.name) for s in suites for t in SUITES[s]}
        results += [r for r in load_sessions(human) if (r["suite"], r["test"]) in wanted]
    order = {(a, s, t.name): k for k, (a, s, t) in enumerate(jobs)}
    results.sort(key=lambda r: order.get((r["agent"], r["suite"], r["test"]), 1 << 30))
    return results
