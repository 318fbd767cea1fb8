"""Issue 18, row 18: the envs say how large an observation is, and what a replay buffer
of them takes (SB3's DQN default of 1M transitions asked for 26.3 GiB, then more)."""

import gymnasium as gym
import numpy as np
import pytest

import deckland
from deckland.envs import replay_memory_bytes
from deckland.envs.tasks import TASKS

FRAME_BYTES = 4 * 84 * 84


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
def test_every_env_says_how_large_an_observation_is(env_id):
    env = gym.make(env_id, textures="single")
    assert env.unwrapped.observation_bytes == FRAME_BYTES == env.reset(seed=0)[0].nbytes
    envs = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    assert envs.unwrapped.single_observation_bytes == FRAME_BYTES
    assert envs.unwrapped.observation_bytes == 3 * FRAME_BYTES
    # The docs (generated from the docstring) say it, and how to size SB3's buffer.
    doc = type(env.unwrapped).__doc__
    assert "28 224 bytes" in doc and "replay_memory_bytes" in doc and "buffer_size" in doc
    # The action space is known from the task table without building an env.
    assert env.action_space == TASKS[deckland.ENV_IDS[env_id].name].action_space()


def test_replay_memory_of_sb3s_default_buffer():
    env = gym.make(TASKS["detection"].env_id, textures="single")
    per_transition = 2 * FRAME_BYTES + 8 + 12  # two frames, an int64 action, three float32
    assert replay_memory_bytes(env, 1) == per_transition
    assert replay_memory_bytes(env, 10, next_observations=False) == 10 * (FRAME_BYTES + 20)
    assert replay_memory_bytes(env, 1_000_000) / 2**30 == pytest.approx(52.6, abs=0.05)
    continuous = gym.make(TASKS["continuous"].env_id, textures="single")
    assert replay_memory_bytes(continuous, 1) == 2 * FRAME_BYTES + 16 + 12
    envs = gym.make_vec(
        TASKS["descent"].env_id, num_envs=4, vectorization_mode="vector_entry_point"
    )
    assert replay_memory_bytes(envs, 1) == per_transition  # per transition, any batch
    with pytest.raises(ValueError, match="transitions must be an integer"):
        replay_memory_bytes(env, 2.5)


@pytest.mark.parametrize("task", ["detection", "continuous"])
def test_replay_memory_matches_sb3s_replay_buffer(task):
    buffers = pytest.importorskip(
        "stable_baselines3.common.buffers", reason="stable-baselines3 is not installed"
    )
    env = gym.make(TASKS[task].env_id, textures="single")
    buffer = buffers.ReplayBuffer(100, env.observation_space, env.action_space, device="cpu")
    arrays = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
    held = sum(getattr(buffer, name).nbytes for name in arrays)
    assert replay_memory_bytes(env, 100) == held
    assert np.dtype(buffer.observations.dtype) == np.uint8
