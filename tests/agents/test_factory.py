"""Agents by name: the built-in names, policies from a module, Stable-Baselines3 models."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.ar_tracker import ARTrackerAgent
from deckland.agents.base import RandomAgent
from deckland.agents.expert import ExpertAgent
from deckland.agents.factory import CallableAgent, SB3Agent, agent_tasks, make_agent
from deckland.envs.tasks import DISCRETE_TASKS, TASKS, DetectionAction

DETECTION = TASKS["detection"].env_id


class _TriggerPolicy:
    """A policy object as ``module:callable`` returns it: it always triggers."""

    def act(self, observation):
        return np.int64(DetectionAction.TRIGGER)


def test_built_in_names_make_agents_for_the_tasks_they_play():
    landing = TASKS["landing"].env_id
    assert isinstance(make_agent("random", DETECTION), RandomAgent)
    assert make_agent("random", landing).n_actions == TASKS["landing"].n_actions
    assert isinstance(make_agent("expert", DETECTION), ExpertAgent)
    assert isinstance(make_agent("ar-tracker", TASKS["descent"].env_id), ARTrackerAgent)
    with pytest.raises(ValueError, match="the ar-tracker plays"):
        make_agent("ar-tracker", landing)
    with pytest.raises(ValueError, match="unknown agent 'genius'.*ar-tracker"):
        make_agent("genius", DETECTION)
    with pytest.raises(ValueError, match="unknown env"):
        make_agent("random", "deckland/Hover-v0")
    assert agent_tasks("random") == agent_tasks("expert") == DISCRETE_TASKS
    assert agent_tasks("ar-tracker") == ("detection", "descent")
    assert agent_tasks("hierarchy") == agent_tasks("hierarchy-marine") == ("landing",)
    assert agent_tasks("detection-multi") == ("detection",)  # from the registry


def test_module_callable_names_a_policy_factory():
    agent = make_agent(f"{__name__}:_TriggerPolicy", DETECTION)
    assert isinstance(agent, CallableAgent)
    agent.reset()
    assert agent.act(np.zeros((4, 84, 84), np.uint8)) == DetectionAction.TRIGGER
    with pytest.raises(ValueError, match="cannot import policy"):
        make_agent(f"{__name__}:_NoSuchPolicy", DETECTION)


def test_sb3_dqn_cnn_policy_trains_on_landmark_detection(tmp_path):
    """Interoperability: Stable-Baselines3's DQN trains on a deckland task like on any gym
    env, and its saved model plays as ``sb3:PATH.zip``."""
    sb3 = pytest.importorskip(
        "stable_baselines3",
        reason="stable-baselines3 is not installed (pip install 'deckland[sb3]')",
    )
    env = gym.make(DETECTION, textures="single")
    model = sb3.DQN(
        "CnnPolicy",
        env,
        buffer_size=2_000,
        learning_starts=100,
        train_freq=4,
        batch_size=16,
        target_update_interval=100,
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=300)
    assert model.num_timesteps >= 300 and model._n_updates > 0
    model.save(tmp_path / "dqn")
    loaded = sb3.DQN.load(tmp_path / "dqn", device="cpu")
    obs, _ = env.reset(seed=0)
    action, _ = loaded.predict(obs, deterministic=True)
    assert env.action_space.contains(int(np.asarray(action)))
    agent = make_agent(f"sb3:{tmp_path / 'dqn.zip'}", DETECTION)
    assert isinstance(agent, SB3Agent) and agent.act(obs) == int(np.asarray(action))
    with pytest.raises(ValueError, match="not a Stable-Baselines3 zip"):
        make_agent(f"sb3:{tmp_path / 'absent.zip'}", DETECTION)
