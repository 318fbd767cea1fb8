"""An agent from its name, as the command line and the benchmark name agents.

* ``random``, ``ar-tracker``, ``expert`` (the privileged teacher, an upper reference);
* a shipped model (``detection-multi``, …) or a model file (``runs/NAME/model.pt``);
* ``hierarchy`` / ``hierarchy-marine`` (detection → descent → touchdown with the
  multi / marine models) for the landing task;
* ``sb3:PATH.zip``: a Stable-Baselines3 model; ``module:callable``: a Python factory
  returning an object with ``act(observation)`` (and optionally ``reset()``).

Only the learning agents need PyTorch, and they import it when they are built, so
``random`` and ``ar-tracker`` work without the ``learn`` extra.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from deckland.envs.tasks import DISCRETE_TASKS, TASKS, task_of_env

BUILT_IN = ("random", "ar-tracker", "expert", "hierarchy", "hierarchy-marine")


class CallableAgent:
    """A policy object or function (``act(observation)`` or a callable) as an agent."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def act(self, observation):
        act = getattr(self.policy, "act", self.policy)
        return int(np.asarray(act(observation)))

    def observe(self, readings) -> None:
        """The sensors, for policies that read them (never the ground truth)."""
        if hasattr(self.policy, "observe"):
            self.policy.observe(readings)


class SB3Agent:
    """A saved Stable-Baselines3 model (DQN, PPO or A2C), played deterministically."""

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


def _is_model_file(name: str) -> bool:
    return name.endswith(".pt") or Path(name).is_file()


def agent_tasks(name: str) -> tuple[str, ...]:
    """The tasks agent ``name`` plays (which tests of a suite it is run on)."""
    from deckland.agents.ar_tracker import ARTrackerAgent
    from deckland.agents.zoo import registry

    if name in ("random", "expert"):
        return DISCRETE_TASKS
    if name == "ar-tracker":
        return ARTrackerAgent.PLAYS
    if name.startswith("hierarchy"):
        return ("landing",)
    shipped = registry()
    if name in shipped:
        return (shipped[name]["task"],)
    if _is_model_file(name):
        from deckland.agents.serialization import model_task

        return (model_task(name),)
    # sb3 and callables: whatever env they are pointed at.
    return DISCRETE_TASKS


def make_agent(name: str, env_id: str, seed: int = 0):
    """Build agent ``name`` for ``env_id`` (see the module docstring for the names)."""
    from deckland.agents.zoo import model_names

    task = task_of_env(env_id).name
    if name.startswith("hierarchy"):
        from deckland.agents.hierarchy import shipped_hierarchy

        return shipped_hierarchy("marine" if name == "hierarchy-marine" else "multi", seed)
    if name == "expert":
        from deckland.agents.expert import ExpertAgent

        return ExpertAgent(task)
    if name.startswith("sb3:"):
        return SB3Agent(name[4:])
    if ":" in name and not Path(name).exists():
        module, _, attribute = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"cannot import policy {name!r}: {error}") from error
        return CallableAgent(factory())
    if _is_model_file(name) or name in model_names():
        from deckland.agents.zoo import load_model

        agent = load_model(name, seed=seed)
        if agent.env_id != env_id:
            raise ValueError(
                f"model {name!r} was trained for {agent.task} ({agent.env_id}), not {env_id}:"
                f" pass --env {agent.env_id} or another model"
            )
        return agent
    if name == "random":
        from deckland.agents.base import RandomAgent

        return RandomAgent(task_of_env(env_id).n_actions, seed=seed)
    if name == "ar-tracker":
        from deckland.agents.ar_tracker import ARTrackerAgent

        if task not in ARTrackerAgent.PLAYS:
            valid = ", ".join(TASKS[t].env_id for t in ARTrackerAgent.PLAYS)
            raise ValueError(f"the ar-tracker plays {valid}, not {env_id!r}")
        return ARTrackerAgent(task, seed=seed)
    shipped = ", ".join(model_names())
    raise ValueError(
        f"unknown agent {name!r}; valid agents: {', '.join(BUILT_IN)}, a shipped model"
        f" ({shipped or 'none shipped'}), a model file such as runs/NAME/model.pt,"
        " sb3:PATH.zip or module:callable"
    )
