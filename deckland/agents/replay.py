"""Experience replay that stores each camera frame once and rebuilds 4-frame stacks on sampling.

A transition is (stack_t, action, reward, stack_t+1, done). Consecutive stacks of an
episode share three of their four frames, so a buffer keeps frames in a ring, in the
order they were seen, and each transition only the index of its newest frame; the
stack is the last four frames of the same episode (the episode's first frame repeated
before it, as the envs do at reset). ``ReplayBuffer`` is the uniform buffer;
``PartitionedReplay`` (thesis §5.2) keeps one such ring per reward class (positive,
negative, neutral) and draws fixed fractions of each batch from each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deckland.envs.base import FRAMES


@dataclass
class Batch:
    """A sampled batch, numpy arrays (tensors are made by the learner)."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    dones: np.ndarray
    expert_actions: np.ndarray
    """The expert's action in ``obs`` (−1 where none was recorded)."""
    pad_cells: np.ndarray
    """The feature-map cell of the pad centre in ``obs``'s newest frame (−1: none)."""
    pad_offsets: np.ndarray
    """(n, 2) the pad's offset in the body frame (forward, left) in ``obs``, m (NaN: none)."""


class ReplayBuffer:
    """A ring of ``capacity`` transitions whose frames are stored once each.

    Frames live in their own ring of about ``frames_per_transition × capacity`` slots: a
    transition adds one frame (its next frame), plus its stack's frames when it does not
    continue the previous transition (an episode's first frame, or the four frames of a
    stack whose predecessors went elsewhere). A transition whose oldest frame the ring
    has already overwritten is never sampled.
    """

    def __init__(
        self, capacity: int, frame_shape=(84, 84), frames_per_transition: float = 1.1
    ) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        frame_capacity = int(frames_per_transition * int(capacity)) + 2 * FRAMES + 2
        self._allocate(int(capacity), frame_capacity, tuple(frame_shape))

    ARRAYS = (
        "frame_episode_start",
        "frame_written",
        "obs_frame",
        "next_frame",
        "actions",
        "rewards",
        "dones",
        "expert_actions",
        "pad_cells",
        "pad_offsets",
    )
    """The per-frame and per-transition arrays a saved state holds whole."""
    COUNTERS = ("size", "position", "frames_added", "_last_frame")

    def _allocate(self, capacity: int, frame_capacity: int, frame_shape: tuple) -> None:
        self.capacity = capacity
        self.frame_capacity = frame_capacity
        self.frames = np.zeros((self.frame_capacity, *frame_shape), np.uint8)
        # Per frame: the absolute index of its episode's first frame (for stack rebuilds).
        self.frame_episode_start = np.full(self.frame_capacity, -1, np.int64)
        self.frame_written = np.full(self.frame_capacity, -1, np.int64)
        self.obs_frame = np.zeros(self.capacity, np.int64)  # absolute index of s_t's newest frame
        self.next_frame = np.zeros(self.capacity, np.int64)
        self.actions = np.zeros(self.capacity, np.int64)
        self.rewards = np.zeros(self.capacity, np.float32)
        self.dones = np.zeros(self.capacity, bool)
        self.expert_actions = np.full(self.capacity, -1, np.int64)
        self.pad_cells = np.full(self.capacity, -1, np.int64)
        self.pad_offsets = np.full((self.capacity, 2), np.nan, np.float32)
        self.size = 0
        self.position = 0
        self.frames_added = 0
        self._last_frame = -1  # absolute index of the newest frame of the open episode

    def __len__(self) -> int:
        return self.size

    def _put_frame(self, frame: np.ndarray, episode_start: int | None) -> int:
        index = self.frames_added
        slot = index % self.frame_capacity
        self.frames[slot] = frame
        self.frame_episode_start[slot] = index if episode_start is None else episode_start
        self.frame_written[slot] = index
        self.frames_added += 1
        return index

    def add(
        self,
        obs: np.ndarray,
        action: int,
        reward: float,
        next_obs: np.ndarray,
        done: bool,
        episode_start: bool,
        continues: bool | None = None,
        expert_action: int = -1,
        pad_cell: int = -1,
        pad_offset=(np.nan, np.nan),
    ) -> None:
        """Store one transition; ``obs``/``next_obs`` are (4, H, W) stacks.

        ``episode_start``: ``obs`` is the first observation of its episode (its four
        frames are one frame repeated). ``continues``: ``obs`` is the previous
        transition's ``next_obs`` (default: unless an episode starts).
        ``expert_action``: what the expert would do in ``obs`` (−1: unknown);
        ``pad_cell``: where the pad is in ``obs`` (:func:`deckland.agents.dqn.pad_cells`);
        ``pad_offset``: the pad's body-frame offset in ``obs`` (m).
        """
        if continues is None:
            continues = not episode_start
        if episode_start:
            self._last_frame = self._put_frame(obs[-1], None)
        elif not continues or self._last_frame < 0:
            # The stack's history is not in this ring: store its four frames as a chain.
            first = self._put_frame(obs[0], None)
            for frame in obs[1:]:
                self._last_frame = self._put_frame(frame, first)
        obs_index = self._last_frame
        start = self.frame_episode_start[obs_index % self.frame_capacity]
        next_index = self._put_frame(next_obs[-1], int(start))
        self._last_frame = next_index
        k = self.position
        self.obs_frame[k] = obs_index
        self.next_frame[k] = next_index
        self.actions[k] = action
        self.rewards[k] = reward
        self.dones[k] = done
        self.expert_actions[k] = expert_action
        self.pad_cells[k] = pad_cell
        self.pad_offsets[k] = pad_offset
        self.position = (k + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        if done:
            self._last_frame = -1

    def stacks(self, newest: np.ndarray) -> np.ndarray:
        """(n, 4, H, W) stacks ending at absolute frame indices ``newest``."""
        offsets = np.arange(-(FRAMES - 1), 1)
        wanted = newest[:, None] + offsets[None, :]
        start = self.frame_episode_start[newest % self.frame_capacity]
        # Before the episode's first frame, repeat that frame (as the env's reset does).
        wanted = np.maximum(wanted, start[:, None])
        return self.frames[wanted % self.frame_capacity]

    def _valid(self, k: np.ndarray) -> np.ndarray:
        """Transitions whose oldest needed frame is still in the frame ring."""
        oldest = np.maximum(
            self.obs_frame[k] - (FRAMES - 1),
            self.frame_episode_start[self.obs_frame[k] % self.frame_capacity],
        )
        return self.frame_written[oldest % self.frame_capacity] == oldest

    def sample_indices(self, rng: np.random.Generator, n: int) -> np.ndarray:
        k = rng.integers(0, self.size, n)
        for _ in range(100):
            bad = ~self._valid(k)
            if not bad.any():
                return k
            k[bad] = rng.integers(0, self.size, int(bad.sum()))
        raise RuntimeError(
            "replay frames overwritten faster than transitions: raise frames_per_transition"
        )

    def gather(self, k: np.ndarray) -> Batch:
        return Batch(
            self.stacks(self.obs_frame[k]),
            self.actions[k].copy(),
            self.rewards[k].copy(),
            self.stacks(self.next_frame[k]),
            self.dones[k].copy(),
            self.expert_actions[k].copy(),
            self.pad_cells[k].copy(),
            self.pad_offsets[k].copy(),
        )

    def sample(self, rng: np.random.Generator, n: int) -> Batch:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self.gather(self.sample_indices(rng, n))

    def get_state(self) -> dict:
        """The buffer as plain data (ints and numpy arrays), for :meth:`set_state`; the
        arrays are the live ones, not copies, so save them before the buffer changes."""
        # Only the frames written so far: the preallocated rest would bloat checkpoints.
        used = min(self.frames_added, self.frame_capacity)
        return {
            "capacity": self.capacity,
            "frame_capacity": self.frame_capacity,
            "frame_shape": list(self.frames.shape[1:]),
            "frames": self.frames[:used],
            **{name: getattr(self, name) for name in self.ARRAYS},
            **{name: int(getattr(self, name)) for name in self.COUNTERS},
        }

    def set_state(self, state: dict) -> None:
        """Continue exactly from :meth:`get_state` of a buffer of the same capacities."""
        saved = (state["capacity"], state["frame_capacity"], tuple(state["frame_shape"]))
        here = (self.capacity, self.frame_capacity, self.frames.shape[1:])
        if saved != here:
            raise ValueError(
                f"the saved replay has (capacity, frame slots, frame shape) {saved}, this"
                f" buffer {here}: restore it into a buffer made with the same settings"
            )
        frames = state["frames"]
        # Slots past the saved frames are never read (frame_written marks them unwritten).
        self.frames[: len(frames)] = frames
        for name in self.ARRAYS:
            target = getattr(self, name)
            if np.shape(state[name]) != target.shape:
                raise ValueError(f"the saved replay's {name} has the wrong shape")
            target[...] = state[name]
        for name in self.COUNTERS:
            setattr(self, name, int(state[name]))

    def __getstate__(self) -> dict:
        return self.get_state()

    def __setstate__(self, state: dict) -> None:
        # A pickle skips __init__: allocate first, then fill as set_state does.
        self._allocate(state["capacity"], state["frame_capacity"], tuple(state["frame_shape"]))
        self.set_state(state)


class PartitionedReplay:
    """K reward partitions, each its own ``ReplayBuffer``, batches drawn in fixed fractions.

    A transition goes to the partition of its reward: > 0 positive, < ``neutral_below``
    negative, else neutral (with the defaults: +1, −1, −0.01). Each batch takes
    round(fraction × batch) from each partition (8/8/16 of 32 by default). Fallback, when
    a partition holds fewer transitions than its share: it gives what it has (with
    replacement, at least one if it is not empty) and the missing places go to the
    other partitions in proportion to their fractions — so early in training, before
    any positive reward was seen, batches are neutral and negative only.
    """

    NAMES = ("positive", "negative", "neutral")

    def __init__(
        self,
        capacities=(20_000, 20_000, 160_000),
        fractions=(0.25, 0.25, 0.5),
        frame_shape=(84, 84),
        neutral_below: float = -0.5,
    ) -> None:
        if len(capacities) != 3 or len(fractions) != 3:
            raise ValueError(
                "PartitionedReplay needs three capacities and three fractions"
                " (positive, negative, neutral)"
            )
        if not np.isclose(sum(fractions), 1.0) or min(fractions) < 0:
            raise ValueError(f"batch fractions {fractions} must be >= 0 and sum to 1")
        # Positive and negative transitions end episodes and seldom follow one another in
        # the same partition: each brings its own stack (5 frames).
        per_transition = (FRAMES + 1.0, FRAMES + 1.0, 1.1)
        self.parts = [
            ReplayBuffer(c, frame_shape, f) for c, f in zip(capacities, per_transition, strict=True)
        ]
        self.fractions = np.asarray(fractions, np.float64)
        self.neutral_below = neutral_below
        self._open = None  # partition of the open episode's last transition

    def __len__(self) -> int:
        return sum(len(p) for p in self.parts)

    def partition_of(self, reward: float) -> int:
        if reward > 0:
            return 0
        if reward < self.neutral_below:
            return 1
        return 2

    def add(
        self,
        obs,
        action,
        reward,
        next_obs,
        done,
        episode_start,
        expert_action=-1,
        pad_cell=-1,
        pad_offset=(np.nan, np.nan),
    ) -> None:
        p = self.partition_of(reward)
        # Within a partition, a transition continues the episode only if that partition
        # also holds the previous transition; otherwise it starts its own frame chain.
        self.parts[p].add(
            obs,
            action,
            reward,
            next_obs,
            done,
            episode_start,
            continues=not episode_start and self._open == p,
            expert_action=expert_action,
            pad_cell=pad_cell,
            pad_offset=pad_offset,
        )
        self._open = None if done else p

    def counts(self, batch_size: int) -> np.ndarray:
        """How many of ``batch_size`` each partition gives now (the fallback included)."""
        sizes = np.array([len(p) for p in self.parts])
        want = np.floor(self.fractions * batch_size + 0.5).astype(int)
        want[2] += batch_size - want.sum()
        give = np.where(sizes > 0, want, 0)
        short = batch_size - give.sum()
        if short > 0:
            available = (sizes > 0) & (self.fractions > 0)
            if not available.any():
                available = sizes > 0
            weights = np.where(available, self.fractions + 1e-9, 0.0)
            extra = np.floor(short * weights / weights.sum()).astype(int)
            extra[np.argmax(weights)] += short - extra.sum()
            give = give + extra
        return give

    def get_state(self) -> dict:
        """The partitions and the open episode's partition as plain data."""
        return {
            "parts": [part.get_state() for part in self.parts],
            "fractions": self.fractions,
            "neutral_below": float(self.neutral_below),
            "open": self._open,
        }

    def set_state(self, state: dict) -> None:
        """Continue exactly from :meth:`get_state` of a replay of the same settings."""
        if len(state["parts"]) != len(self.parts):
            raise ValueError(
                f"the saved replay has {len(state['parts'])} partitions, this one"
                f" {len(self.parts)}: restore it into a replay made with the same settings"
            )
        for part, saved in zip(self.parts, state["parts"], strict=True):
            part.set_state(saved)
        self.fractions = np.asarray(state["fractions"], np.float64)
        self.neutral_below = float(state["neutral_below"])
        self._open = None if state["open"] is None else int(state["open"])

    def sample(self, rng: np.random.Generator, batch_size: int) -> Batch:
        if len(self) == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        parts = []
        for part, n in zip(self.parts, self.counts(batch_size), strict=True):
            if n > 0:
                parts.append(part.sample(rng, int(n)))
        return Batch(
            *(
                np.concatenate([getattr(b, f) for b in parts])
                for f in (
                    "obs",
                    "actions",
                    "rewards",
                    "next_obs",
                    "dones",
                    "expert_actions",
                    "pad_cells",
                    "pad_offsets",
                )
            )
        )
