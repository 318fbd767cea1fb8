"""Interoperability: Stable-Baselines3's DQN trains on a deckland task like on any gym env."""

import numpy as np
import pytest

sb3 = pytest.importorskip(
    "stable_baselines3", reason="stable-baselines3 is not installed (pip install 'deckland[sb3]')"
)


def test_sb3_dqn_cnn_policy_trains_on_landmark_detection(tmp_path):
    import gymnasium as gym

    import deckland  # noqa: F401  (registers the envs)

    env = gym.make("deckland/LandmarkDetection-v0", textures="single")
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
