"""An agent from its name, as the command line and the benchmark name agents.

* ``random``, ``ar-tracker``, ``expert`` (the privileged teacher, an upper reference);
* a shipped model (``detection-multi``, …) or a model file (``runs/NAME/model.pt``);
* ``hierarchy`` (detection → descent → touchdown with the multi models) for the landing task,
  ``hierarchy-X`` with any other shipped pair ``detection-X`` and ``descent-X``
  (``hierarchy-marine``, …); with ``-timed`` (``hierarchy-timed``, ``hierarchy-marine-timed``):
  its touchdown timed to the deck's heave (``HeaveTimer``); with ``-continuous`` after that
  (``hierarchy-marine-continuous``): on the continuous landing, its last descent closed loop
  (``SetPointHierarchy``); with ``-following`` instead (``hierarchy-marine-following``): on the
  continuous landing's short steps (``hold_seconds=0.5, settle_seconds=0``), its touchdown centred
  closed loop over a deck that heaves little, its last descent following the deck's heave down
  (``DeckFollower``) and steered, where the pad's ring is lost, on the optical flow
  (``PadFlowTracker``), and an abort climbing to 12 m and, over a deck heaving no more than at sea
  state 5, starting again from detection (at most twice); over a calm deck its last descent closes
  fast, over a rougher one slowly, and over a rough one at the crests, climbing back where it has
  no fix; its too-low check is measured over the deck's middle; for the marine set, above 5 m the
  ``centring-marine`` net centres the descent, the ring search reaches larger pads, and under 5 m
  the descent descends only with the range finder echoing beneath it, and aborts to climb clear
  after 5 blind steps in a row (``HierarchySettings``);
* any agent of the continuous landing with ``-guarded`` after its name
  (``ppo-marine-guarded``): low down, it descends only while the camera sees the pad
  beneath it (``PadGuard``); with ``-guarded-timed`` (``ppo-marine-guarded-timed``): the
  guard also holds that descent for a quiet deck (``PadGuard(heave=HeaveTimer())``);
* ``sb3:PATH.zip``: a Stable-Baselines3 model; ``module:callable``: a Python factory
  returning an object with ``act(observation)`` (and optionally ``reset()``).

On ``deckland/LandingContinuous-v0`` (a ``Box``) ``random`` samples the box and the
expert sets velocities; DQN models and the hierarchy (but its ``-continuous`` form) are
refused there. Every agent is checked against the env's action space before it plays
(:func:`make_agent`).

Only the learning agents need PyTorch, and they import it when they are built, so
``random`` and ``ar-tracker`` work without the ``learn`` extra.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
from gymnasium import spaces

from deckland.agents.sb3 import SB3Agent
from deckland.envs.base import check_plays, declared_action_space, same_action_space
from deckland.envs.tasks import DISCRETE_TASKS, TASKS, Task, task_of_env

BUILT_IN = (
    "random",
    "ar-tracker",
    "expert",
    "hierarchy",
    "hierarchy-marine",
    "hierarchy-timed",
    "hierarchy-marine-timed",
    "hierarchy-marine-continuous",
    "hierarchy-marine-following",
)
HIERARCHY_TASK = "landing"
"""The task the hierarchy plays (detection → descent → touchdown)."""
CONTINUOUS_SUFFIX = "-continuous"
"""``hierarchy…-continuous``: the hierarchy on the continuous landing, its steps as
set-points and its touchdown a closed-loop descent (``SetPointHierarchy``)."""
FOLLOWING_SUFFIX = "-following"
"""``hierarchy…-following``: as ``-continuous``, on short steps, following the deck down."""
GUARD_SUFFIX = "-guarded"
"""``NAME-guarded``: continuous agent ``NAME`` with the touchdown guard (``PadGuard``)."""
TIMED_GUARD_SUFFIX = "-guarded-timed"
"""``NAME-guarded-timed``: the guard with the heave timer (``PadGuard(heave=...)``)."""


def _as_action(action):
    """A policy's action for the env: numpy integers as int; anything else as it is, for
    the env to accept or refuse (a float is never truncated to an action here)."""
    array = np.asarray(action)
    if array.shape == () and array.dtype.kind in "iu":
        return int(array)
    return action


class CallableAgent:
    """A policy object or function (``act(observation)`` or a callable) as an agent.

    A policy may declare what it plays with ``action_space`` (a gymnasium space) or
    ``n_actions``; ``make_agent`` then refuses it on an env with other actions."""

    def __init__(self, policy) -> None:
        self.policy = policy

    @property
    def action_space(self) -> spaces.Space | None:
        return declared_action_space(self.policy)

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def act(self, observation):
        act = getattr(self.policy, "act", self.policy)
        return _as_action(act(observation))

    def observe(self, readings) -> None:
        """The sensors, for policies that read them (never the ground truth)."""
        if hasattr(self.policy, "observe"):
            self.policy.observe(readings)


class RandomBoxAgent:
    """Uniformly random set-points in a ``Box`` (the continuous task's lower baseline)."""

    def __init__(self, space: spaces.Box, seed: int | None = None) -> None:
        self.action_space = spaces.Box(space.low, space.high, space.shape, space.dtype, seed=seed)

    def reset(self) -> None:
        pass

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self.action_space.sample()


def _is_model_file(name: str) -> bool:
    return name.endswith((".pt", ".safetensors")) or Path(name).is_file()


def _is_guarded(name: str) -> bool:
    return name.endswith((GUARD_SUFFIX, TIMED_GUARD_SUFFIX)) and not Path(name).exists()


def _is_callable_name(name: str) -> bool:
    return ":" in name and not name.startswith("sb3:") and not Path(name).exists()


def _tasks_in(space: spaces.Space | None, default: tuple[str, ...]) -> tuple[str, ...]:
    """The tasks whose actions are ``space`` (``default`` when no space is known)."""
    if space is None:
        return default
    return tuple(t for t, task in TASKS.items() if same_action_space(space, task.action_space()))


def agent_tasks(name: str) -> tuple[str, ...]:
    """The tasks agent ``name`` plays (which tests of a suite it is run on)."""
    from deckland.agents.ar_tracker import ARTrackerAgent
    from deckland.agents.expert import EXPERT_TASKS
    from deckland.agents.zoo import registry

    if _is_guarded(name):
        return ("continuous",)
    if name == "random":
        return tuple(TASKS)
    if name == "expert":
        return tuple(EXPERT_TASKS)
    if name == "ar-tracker":
        return ARTrackerAgent.PLAYS
    if name.startswith("hierarchy"):
        continuous = name.endswith((CONTINUOUS_SUFFIX, FOLLOWING_SUFFIX))
        return ("continuous",) if continuous else (HIERARCHY_TASK,)
    shipped = registry()
    if name in shipped:
        return (shipped[name]["task"],)
    if name.startswith("sb3:"):
        return _tasks_in(SB3Agent(name[4:]).action_space, DISCRETE_TASKS)
    if _is_callable_name(name):
        # The factory itself is not called here; a declared space on it narrows the tasks.
        module, _, attribute = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attribute, None)
        except ImportError:  # make_agent names the problem when the agent is built
            return DISCRETE_TASKS
        return _tasks_in(declared_action_space(factory), DISCRETE_TASKS)
    if _is_model_file(name):
        from deckland.agents.serialization import model_task

        return (model_task(name),)
    return DISCRETE_TASKS


def _model_for(name: str, task: Task, seed: int):
    """A shipped model or model file, refused before its weights load when its task (from
    the registry or the file's metadata) is not ``task``."""
    from deckland.agents.serialization import model_task
    from deckland.agents.zoo import load_model, registry

    entry = registry().get(name)
    trained = entry["task"] if entry is not None else model_task(name)
    if trained != task.name:
        trained_env = TASKS[trained].env_id if trained in TASKS else "an unknown env"
        hint = " (DQN models play the discrete tasks only)" if task.actions is None else ""
        raise ValueError(
            f"model {name!r} was trained for {trained} ({trained_env}), not {task.env_id}"
            f"{hint}: pass --env {trained_env} or another model"
        )
    return load_model(name, seed=seed)


def make_agent(name: str, env_id: str, seed: int = 0):
    """Build agent ``name`` for ``env_id`` (see the module docstring for the names).

    Every kind is checked against the env's action space before it plays: the hierarchy
    and models for their task, ``sb3:`` models and ``module:callable`` policies for the
    action space they declare."""
    task = task_of_env(env_id)
    agent = _build(name, task, seed)
    check_plays(agent, task.action_space(), env_id, name)
    return agent


def hierarchy_sets() -> tuple[str, ...]:
    """The model sets ``X`` with both a ``detection-X`` and a ``descent-X`` shipped: each
    flies as agent ``hierarchy-X``."""
    from deckland.agents.zoo import model_names

    names = set(model_names())
    return tuple(
        n.removeprefix("detection-")
        for n in sorted(names)
        if n.startswith("detection-") and "descent-" + n.removeprefix("detection-") in names
    )


def _build(name: str, task: Task, seed: int):
    from deckland.agents.zoo import model_names

    env_id = task.env_id
    if _is_guarded(name):
        if task.name != "continuous":
            raise ValueError(f"{name} plays {TASKS['continuous'].env_id}, not {env_id}")
        from deckland.agents.guard import PadGuard
        from deckland.agents.heave import HeaveTimer

        timed = name.endswith(TIMED_GUARD_SUFFIX)
        inner = name.removesuffix(TIMED_GUARD_SUFFIX if timed else GUARD_SUFFIX)
        return PadGuard(make_agent(inner, env_id, seed), heave=HeaveTimer() if timed else None)
    if name.startswith("hierarchy"):
        following = name.endswith(FOLLOWING_SUFFIX)
        continuous = following or name.endswith(CONTINUOUS_SUFFIX)
        plays = "continuous" if continuous else HIERARCHY_TASK
        if task.name != plays:
            raise ValueError(f"{name} plays {TASKS[plays].env_id}, not {env_id}")
        from deckland.agents.hierarchy import (
            SetPointHierarchy,
            following_hierarchy,
            shipped_hierarchy,
        )

        flown = name.removesuffix(FOLLOWING_SUFFIX if following else CONTINUOUS_SUFFIX)
        timed = flown.endswith("-timed")
        if timed and following:
            # The timer's waits are the hierarchy's 4-s hovers; the follower times itself.
            raise ValueError(
                f"{name}: -timed and {FOLLOWING_SUFFIX} do not go together (the follower"
                f" times the touchdown itself); use {name.replace('-timed', '')}"
            )
        flown = flown.removesuffix("-timed")
        models = "multi" if flown == "hierarchy" else flown.removeprefix("hierarchy-")
        if models not in hierarchy_sets():
            valid = ", ".join(f"hierarchy-{m}" for m in hierarchy_sets())
            raise ValueError(
                f"unknown agent {name!r}: no shipped detection-{models} and descent-{models}"
                f" to fly it; valid: hierarchy, {valid}, each also with -timed (and then"
                f" {CONTINUOUS_SUFFIX}) or {FOLLOWING_SUFFIX}"
            )
        hierarchy = shipped_hierarchy(models, seed, heave_timed=timed, following=following)
        if following:
            return following_hierarchy(hierarchy)
        return SetPointHierarchy(hierarchy) if continuous else hierarchy
    if name == "expert":
        from deckland.agents.expert import EXPERT_TASKS, ExpertAgent

        if task.name not in EXPERT_TASKS:
            valid = ", ".join(TASKS[t].env_id for t in EXPERT_TASKS)
            raise ValueError(f"the expert plays {valid}, not {env_id!r}")
        return ExpertAgent(task.name)
    if name.startswith("sb3:"):
        return SB3Agent(name[4:])
    if _is_callable_name(name):
        module, _, attribute = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"cannot import policy {name!r}: {error}") from error
        return CallableAgent(factory())
    if _is_model_file(name) or name in model_names():
        return _model_for(name, task, seed)
    if name == "random":
        from deckland.agents.base import RandomAgent

        space = task.action_space()
        if isinstance(space, spaces.Box):
            return RandomBoxAgent(space, seed=seed)
        return RandomAgent(int(space.n), seed=seed)
    if name == "ar-tracker":
        from deckland.agents.ar_tracker import ARTrackerAgent

        if task.name not in ARTrackerAgent.PLAYS:
            valid = ", ".join(TASKS[t].env_id for t in ARTrackerAgent.PLAYS)
            raise ValueError(f"the ar-tracker plays {valid}, not {env_id!r}")
        return ARTrackerAgent(task.name, seed=seed)
    shipped = ", ".join(model_names())
    raise ValueError(
        f"unknown agent {name!r}; valid agents: {', '.join(BUILT_IN)}, a shipped model"
        f" ({shipped or 'none shipped'}), a model file such as runs/NAME/model.pt,"
        " sb3:PATH.zip or module:callable; a continuous agent also as NAME-guarded"
    )
