"""The replay buffers: partitioned 8/8/16 batches, fallbacks, ring overwrite, no stack that
mixes two episodes."""

import numpy as np

from deckland.agents.replay import PartitionedReplay, ReplayBuffer


def _episodes(buffer, n_episodes, length=5, final_reward=lambda e: 1.0):
    """Episodes whose frame (e, t) is filled with 10e + t."""
    for e in range(n_episodes):
        obs = np.stack([np.full((2, 2), 10 * e, np.uint8)] * 4)
        for t in range(1, length + 1):
            frame = np.full((2, 2), 10 * e + t, np.uint8)
            nxt = np.concatenate([obs[1:], frame[None]])
            done = t == length
            buffer.add(obs, 0, final_reward(e) if done else -0.01, nxt, done, t == 1)
            obs = nxt


def _assert_one_episode_per_stack(batch):
    for stack in (batch.obs, batch.next_obs):
        episodes = stack[:, :, 0, 0] // 10
        assert np.all(episodes == episodes[:, :1]), "a stack mixes two episodes"
        steps = stack[:, :, 0, 0] % 10
        assert np.all(np.diff(steps.astype(int), axis=1) >= 0)


def test_partitioned_batches_are_8_8_16():
    replay = PartitionedReplay((50, 50, 200), frame_shape=(2, 2))
    _episodes(replay, 20, final_reward=lambda e: 1.0 if e % 2 else -1.0)
    batch = replay.sample(np.random.default_rng(0), 32)
    assert list(replay.counts(32)) == [8, 8, 16]
    assert np.sum(batch.rewards > 0) == 8 and np.sum(batch.rewards < -0.5) == 8
    assert np.sum(np.isclose(batch.rewards, -0.01)) == 16
    _assert_one_episode_per_stack(batch)
    assert np.all(batch.next_obs[:, :3] == batch.obs[:, 1:])


def test_partitioned_fallback_when_a_partition_is_empty():
    replay = PartitionedReplay((50, 50, 200), frame_shape=(2, 2))
    _episodes(replay, 6, final_reward=lambda e: -1.0)  # no positive reward yet
    counts = replay.counts(32)
    assert counts[0] == 0 and counts.sum() == 32
    # The positive share goes to the others in proportion to their fractions (1 : 2).
    assert list(counts) == [0, 11, 21] or list(counts) == [0, 10, 22]
    batch = replay.sample(np.random.default_rng(1), 32)
    assert len(batch.rewards) == 32 and not np.any(batch.rewards > 0)


def test_ring_overwrite_per_partition_keeps_the_newest():
    replay = PartitionedReplay((3, 3, 200), frame_shape=(2, 2))
    _episodes(replay, 10, final_reward=lambda e: 1.0)
    positive = replay.parts[0]
    assert len(positive) == 3
    batch = positive.sample(np.random.default_rng(0), 64)
    episodes = set((batch.obs[:, -1, 0, 0] // 10).tolist())
    assert episodes == {7, 8, 9}
    _assert_one_episode_per_stack(batch)


def test_uniform_buffer_never_samples_overwritten_frames():
    buffer = ReplayBuffer(12, (2, 2))
    _episodes(buffer, 9)
    batch = buffer.sample(np.random.default_rng(0), 200)
    _assert_one_episode_per_stack(batch)
    assert np.all(batch.next_obs[:, :3] == batch.obs[:, 1:])
