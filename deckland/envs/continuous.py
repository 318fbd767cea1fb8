"""``deckland/LandingContinuous-v0``: the full landing with velocity set-points (a ``Box``).

For policy-gradient methods (thesis §6.3.1): the same start, observation, touchdown
rule and limit as ``Landing-v0``, but each step holds a continuous set-point.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from deckland.envs.base import TaskEnv, TaskVectorEnv
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.landing import LandingCore

SETPOINT_SCALE = np.array([1.0, 1.0, 0.5, 0.5])
"""Action [-1, 1] → (vx, vy in m/s, vz in m/s, yaw rate in rad/s), heading frame."""


class ContinuousLandingCore(LandingCore):
    """The landing with velocity set-points in place of the macro-action table."""

    def action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (4,), np.float32)

    def action_help(self) -> str:
        return "4 numbers in [-1, 1]: forward, left, up, yaw-left set-points"

    def command_of(self, actions: np.ndarray):
        actions = np.clip(np.asarray(actions, np.float64).reshape(-1, 4), -1.0, 1.0)
        return actions * SETPOINT_SCALE, np.full(len(actions), MOVE_SECONDS)

    def outcome(self, index, actions, contact):
        # Touchdown by descending onto a surface; there is no "land" action to take.
        return super().outcome(index, np.zeros(len(index), np.int64), contact)


class LandingContinuousEnv(TaskEnv):
    """Full landing with continuous velocity set-points.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``, the last four bottom-camera frames.

    ## Actions (``Box(-1, 1, (4,))``)
    Heading-frame set-points, scaled to (vx ±1 m/s, vy ±1 m/s, vz ±0.5 m/s, yaw rate
    ±0.5 rad/s), held for 2 s, then 2 s of settling and one frame.

    ## Rewards and episode end
    Touchdown (descending onto a surface) on the pad: +1, ``success``; anywhere else: −1;
    both terminate. Otherwise −0.01; truncated after 80 steps.

    ## Start, arguments and info
    As `LandingEnv` (`deckland/Landing-v0`).

    ## Version history
    v0: first version.
    """

    core_class = ContinuousLandingCore


class LandingContinuousVectorEnv(TaskVectorEnv):
    """Batched :class:`LandingContinuousEnv`."""

    core_class = ContinuousLandingCore
