"""``deckland/Landing-v0``: the whole landing, from 20 m to touchdown, in one task."""

from __future__ import annotations

import numpy as np

from deckland.envs.base import MacroAction, TaskCore, TaskEnv, TaskVectorEnv
from deckland.envs.descent import descend_action
from deckland.envs.detection import MOVE_SECONDS, planar_moves
from deckland.envs.tasks import TASKS

LAND_SPEED = 0.5
LAND_MAX_SECONDS = 120.0
LAND_CHUNK_SECONDS = 0.5


class LandingCore(TaskCore):
    """The whole landing's rules: moves, hover, descend and land; success is a touchdown on
    the marker."""

    actions = (
        *planar_moves(),
        MacroAction("stop", (0.0, 0.0, 0.0, 0.0), MOVE_SECONDS),
        descend_action(),
        MacroAction("land", (0.0, 0.0, -LAND_SPEED, 0.0), 0.0),
    )
    max_steps = TASKS["landing"].max_steps
    start_box = 15.0

    def run(self, index, command, seconds):
        contact = super().run(index, command, seconds)
        landing = np.flatnonzero(command[:, 2] == -LAND_SPEED)
        if len(landing) == 0:
            return contact
        # Land: descend until touchdown, in short pieces so that the floor under the
        # drone (a moving deck, or the ground beside it) is re-read as it changes.
        waited = 0.0
        while waited < LAND_MAX_SECONDS:
            pending = landing[~contact[landing]]
            if len(pending) == 0:
                break
            piece = np.full(len(pending), LAND_CHUNK_SECONDS)
            contact[pending] |= super().run(index[pending], command[pending], piece)
            waited += LAND_CHUNK_SECONDS
        return contact

    def outcome(self, index, actions, contact):
        world = self.world
        on_pad = world.on_pad(world.uav_position)[index]
        reward = np.where(contact, np.where(on_pad, 1.0, -1.0), -0.01)
        return reward, contact, contact & on_pad


class LandingEnv(TaskEnv):
    """Full landing: find the pad from 20 m, descend and touch down on it.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``, the last four bottom-camera frames.

    ## Actions (``Discrete(7)``, ``LandingAction``)
    | index | action | macro-action |
    |---|---|---|
    | 0–3 | forward, backward, left, right | 0.5 m/s for 2 s (≈ 1 m), then settle |
    | 4 | stop | hover for 2 s, then settle |
    | 5 | descend | −0.25 m/s for 4 s (≈ 1 m), then settle |
    | 6 | land | descend at 0.5 m/s until touchdown |

    ## Rewards and episode end
    Touchdown (by ``land`` or by descending onto a surface) on the marker (inside the
    pad square, in the deck's frame): +1, ``success``; touchdown anywhere else (deck
    edge, ground, water): −1. Both terminate. Otherwise −0.01; truncated after 80 steps
    (a timeout is a failure).

    ## Start, arguments and info
    As `LandmarkDetectionEnv` (`deckland/LandmarkDetection-v0`).

    ## Version history
    v0: first version.
    """

    core_class = LandingCore


class LandingVectorEnv(TaskVectorEnv):
    """Batched :class:`LandingEnv`; same rules, next-step autoreset."""

    core_class = LandingCore
