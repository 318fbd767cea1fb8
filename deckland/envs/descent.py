"""``deckland/VerticalDescent-v0``: descend to 1.5 m above the deck keeping the pad centred."""

from __future__ import annotations

import numpy as np

from deckland.envs.base import MacroAction, TaskCore, TaskEnv, TaskVectorEnv, number_argument
from deckland.envs.detection import planar_moves
from deckland.envs.tasks import TASKS

DESCENT_ZONE = 0.75
"""Half-side of the target zone at the end of the descent, in m."""
END_HEIGHT = 1.5
"""The descent ends at this height above the deck, in m (by default)."""


def descend_action() -> MacroAction:
    """0.25 m/s down for 4 s (≈ 1 m)."""
    return MacroAction("descend", (0.0, 0.0, -0.25, 0.0), 4.0)


DESCEND_STEP = -descend_action().command[2] * descend_action().seconds
"""m: how far one descend step takes the drone; exploring starts begin at least this far
above the end."""


class DescentCore(TaskCore):
    """The descent task's rules: four moves and descend, success on reaching ``end_height``
    (1.5 m) over the pad; exploring starts at any height above it."""

    actions = (*planar_moves(), descend_action())
    max_steps = TASKS["descent"].max_steps
    start_box = 3.0

    def __init__(
        self,
        n: int = 1,
        *,
        end_height: float = END_HEIGHT,
        end_zone: float = DESCENT_ZONE,
        **kwargs,
    ) -> None:
        super().__init__(n, **kwargs)
        self.end_height = number_argument("end_height", end_height)
        if self.end_height < END_HEIGHT:
            raise ValueError(
                f"end_height={end_height!r} must be >= {END_HEIGHT:g} m, the task's own end"
            )
        highest = self.altitude - DESCEND_STEP
        if self.end_height > highest:
            raise ValueError(
                f"end_height={end_height!r} must be <= altitude - {DESCEND_STEP:g} ="
                f" {highest:g} m, to leave a descend step; lower it or raise altitude"
            )
        self.end_zone = number_argument("end_zone", end_zone)
        if not 0 < self.end_zone <= 10:
            raise ValueError(f"end_zone={end_zone!r} must be a half-side in (0, 10] m")

    def start_positions(self, rng, k, pad):
        # Exploring starts: any height from just above the end of the task to `altitude`.
        start = super().start_positions(rng, k, pad)
        lowest = self.end_height + DESCEND_STEP
        start[:, 2] = pad[:, 2] + rng.uniform(lowest, self.altitude, k)
        return start

    def outcome(self, index, actions, contact):
        world = self.world
        offset = world.offset()[index]
        height = -offset[:, 2]
        reached = (height <= self.end_height) | contact
        inside = np.all(np.abs(offset[:, :2]) <= self.end_zone, axis=1)
        reward = np.where(reached, np.where(inside, 1.0, -1.0), -0.01)
        return reward, reached, reached & inside


class VerticalDescentEnv(TaskEnv):
    """Vertical descent: come down to 1.5 m above the deck with the pad under the drone.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``, the last four bottom-camera frames.
    One observation is 28 224 bytes (``env.unwrapped.observation_bytes``). A replay buffer
    holds two per transition: ``deckland.envs.replay_memory_bytes(env, n)`` gives its
    memory. Stable-Baselines3's default ``buffer_size`` (1 000 000) would take 52.6 GiB;
    set ``buffer_size`` (50 000: 2.6 GiB).

    ## Actions (``Discrete(5)``, ``DescentAction``)
    | index | action | macro-action |
    |---|---|---|
    | 0 | forward | 0.5 m/s along body x for 2 s (≈ 1 m), then settle |
    | 1 | backward | −0.5 m/s along body x for 2 s |
    | 2 | left | 0.5 m/s along body y for 2 s |
    | 3 | right | −0.5 m/s along body y for 2 s |
    | 4 | descend | −0.25 m/s vertically for 4 s (≈ 1 m), then settle |

    ## Rewards and episode end
    After a move, if the drone is ``end_height`` (1.5 m) or less above the deck (or touched
    it): +1 with ``|dx|, |dy| <= end_zone`` (0.75 m), else −1; terminated either way.
    Otherwise −0.01. Truncated after 40 steps.

    ## Start
    Uniform in a 3 m × 3 m box over the pad, height above the deck uniform in
    [``end_height`` + 1 m, ``altitude``] (exploring starts; 20 m by default), uniform yaw.
    ``reset(options=...)``: ``uav_position``, ``uav_yaw``, ``texture``.

    ## Arguments and info
    As `LandmarkDetectionEnv` (`deckland/LandmarkDetection-v0`), and ``end_height`` and
    ``end_zone`` (m): a descent that ends higher, e.g. a hierarchy's centring stage from
    20 m down to where its descent network takes over.

    ## Version history
    v0: first version (QLaB vertical descent, thesis §5.3.3).
    """

    core_class = DescentCore


class VerticalDescentVectorEnv(TaskVectorEnv):
    """Batched :class:`VerticalDescentEnv`; same rules, next-step autoreset."""

    core_class = DescentCore
