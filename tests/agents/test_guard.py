"""The touchdown guard (``-guarded``): low down, a continuous agent descends only over
the pad its camera sees."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.factory import agent_tasks, make_agent
from deckland.agents.guard import PadGuard
from deckland.agents.heave import HeaveTimer
from deckland.envs.base import agent_view
from deckland.envs.tasks import TASKS

CONTINUOUS = TASKS["continuous"].env_id


class StraightDown:
    """Descends at full rate whatever it sees, as a policy that has lost the pad does."""

    action_space = TASKS["continuous"].action_space()

    def reset(self):
        pass

    def observe(self, readings):
        pass

    def act(self, observation):
        return np.array([0.0, 0.0, -1.0, 0.0], np.float32)


def _fly(agent, dx: float, steps: int = 120, seed: int = 0, **world):
    env = gym.make(CONTINUOUS, **{"textures": "test", **world})
    _, info = env.reset(seed=seed)
    pad = info["pad_position"]
    options = {"uav_position": (pad[0] + dx, pad[1], pad[2] + 4.0), "uav_yaw": 0.0}
    obs, info = env.reset(seed=seed, options=options)
    agent.reset()
    agent.observe(agent_view(info, agent))
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        agent.observe(agent_view(info, agent))
        if terminated or truncated:
            break
    return info, terminated


def test_a_descent_beside_the_pad_is_held_and_one_over_it_lands():
    """Unguarded, a blind descent 4 m beside the pad touches down off it; guarded, it
    hovers above the guard's floor instead. Over the pad the guarded descent lands."""
    info, terminated = _fly(StraightDown(), dx=4.0)
    assert terminated and not info["success"] and info["height_above_deck"] < 0.3
    guarded = PadGuard(StraightDown())
    info, terminated = _fly(guarded, dx=4.0)
    assert not terminated and info["height_above_deck"] > guarded.floor and guarded.held > 10
    guarded = PadGuard(StraightDown())
    info, terminated = _fly(guarded, dx=0.0)
    assert terminated and info["success"] and guarded.held == 0


def test_guarded_names_play_the_continuous_landing_only():
    assert agent_tasks("expert-guarded") == ("continuous",)
    assert isinstance(make_agent("expert-guarded", CONTINUOUS), PadGuard)
    with pytest.raises(ValueError, match="plays deckland/LandingContinuous-v0"):
        make_agent("expert-guarded", TASKS["landing"].env_id)
    with pytest.raises(ValueError, match="floor"):
        PadGuard(StraightDown(), below=1.0, floor=1.5)


def test_the_timed_guard_waits_over_a_heaving_deck_only():
    """With the heave timer the guard holds a descent over the pad for a quiet deck at sea
    state 5, and then lands; over a calm deck it never waits, and with a crest clearance
    no drone can keep it never waits either."""
    expert = make_agent("expert", CONTINUOUS)
    heaving = {"platform": "usv-sea-state-5", "range_hz": 10.0}
    timed = make_agent("expert-guarded-timed", CONTINUOUS)
    assert isinstance(timed, PadGuard) and timed.heave is not None
    info, terminated = _fly(timed, dx=0.0, **heaving)
    assert timed.waits > 0 and terminated and info["success"]
    calm = PadGuard(expert, heave=HeaveTimer())
    _fly(calm, dx=0.0, **{**heaving, "platform": "usv-sea-state-0"})
    assert calm.waits == 0
    never = PadGuard(expert, heave=HeaveTimer(), crest_clearance=100.0)
    _fly(never, dx=0.0, **heaving)
    assert never.waits == 0
