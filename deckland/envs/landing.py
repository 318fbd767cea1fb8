"""``deckland/Landing-v0``: the whole landing, from 20 m to touchdown, in one task."""

from __future__ import annotations

import numpy as np

from deckland.envs.base import MacroAction, TaskCore, TaskEnv, TaskVectorEnv, number_argument
from deckland.envs.descent import descend_action
from deckland.envs.detection import MOVE_SECONDS, planar_moves
from deckland.envs.tasks import TASKS

LAND_SPEED = 0.5
LAND_MAX_SECONDS = 120.0
LAND_CHUNK_SECONDS = 0.5
MAX_IMPACT_SPEED = 1.0
"""m/s: the fastest touchdown (towards the deck, its motion counted) that is a landing."""
MAX_DECK_TILT = 15.0
"""°: the steepest deck a touchdown may meet and be a landing."""


def check_touchdown_limits(max_impact_speed, max_deck_tilt) -> None:
    """The touchdown limits a landing is judged by, or a ValueError naming the bad one."""
    for name, value, top in (
        ("max_impact_speed", max_impact_speed, 10.0),
        ("max_deck_tilt", max_deck_tilt, 90.0),
    ):
        if not 0 < number_argument(name, value) <= top:
            raise ValueError(f"{name}={value!r} must be a number in (0, {top:g}]")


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

    def __init__(
        self,
        n: int = 1,
        *,
        max_impact_speed: float = MAX_IMPACT_SPEED,
        max_deck_tilt: float = MAX_DECK_TILT,
        **kwargs,
    ) -> None:
        check_touchdown_limits(max_impact_speed, max_deck_tilt)
        super().__init__(n, **kwargs)
        self.max_impact_speed = float(max_impact_speed)
        self.max_deck_tilt = float(max_deck_tilt)

    def run(self, index, command, seconds):
        contact = super().run(index, command, seconds)
        # Land is the zero-second descent at LAND_SPEED: a held set-point of that speed
        # (the continuous task's full descent) is no land action.
        landing = np.flatnonzero((command[:, 2] == -LAND_SPEED) & (seconds == 0))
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
        # Where it touched down, not where it is when the step ends: the deck heaves, rolls
        # and drifts under a drone resting on it for the rest of its step.
        on_pad = world.touchdown_on_pad[index]
        # A landing holds only if it is gentle enough for the gear and the deck level enough.
        gentle = world.impact_speed[index] <= self.max_impact_speed
        level = world.touchdown_tilt[index] <= self.max_deck_tilt
        on_pad = on_pad & gentle & level
        reward = np.where(contact, np.where(on_pad, 1.0, -1.0), -0.01)
        return reward, contact, contact & on_pad


class LandingEnv(TaskEnv):
    """Full landing: find the pad from 20 m, descend and touch down on it.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``, the last four bottom-camera frames.
    One observation is 28 224 bytes (``env.unwrapped.observation_bytes``). A replay buffer
    holds two per transition: ``deckland.envs.replay_memory_bytes(env, n)`` gives its
    memory. Stable-Baselines3's default ``buffer_size`` (1 000 000) would take 52.6 GiB;
    set ``buffer_size`` (50 000: 2.6 GiB).

    ## Actions (``Discrete(7)``, ``LandingAction``)
    | index | action | macro-action |
    |---|---|---|
    | 0–3 | forward, backward, left, right | 0.5 m/s for 2 s (≈ 1 m), then settle |
    | 4 | stop | hover for 2 s, then settle |
    | 5 | descend | −0.25 m/s for 4 s (≈ 1 m), then settle |
    | 6 | land | descend at 0.5 m/s until touchdown |

    ## Rewards and episode end
    A touchdown (by ``land`` or by descending onto a surface) is a landing, +1 and
    ``success``, when all three hold: it is on the marker (inside the pad square, in the
    deck's frame); its speed towards the deck at contact (the deck's own motion counted)
    is at most ``max_impact_speed`` (1.0 m/s); the deck is tilted at most
    ``max_deck_tilt`` (15°) from level then. Any other touchdown (too hard, too steep,
    the deck's edge, the ground, the water): −1. Both terminate. Otherwise −0.01;
    truncated after 80 steps (a timeout is a failure).

    ## Start, arguments and info
    As `LandmarkDetectionEnv` (`deckland/LandmarkDetection-v0`), and the touchdown limits
    ``max_impact_speed`` (m/s) and ``max_deck_tilt`` (°). After a touchdown ``info`` holds
    ``impact_speed`` (m/s), ``touchdown_tilt`` (°) and ``touchdown_offset`` (m, in the
    deck's frame from the pad centre); the vector env masks them before one.

    ## Version history
    v0: first version; 2026-12-15: a touchdown is a landing only within the impact-speed
    and deck-tilt limits; 2026-12-21: it is judged on the marker where it came down, not
    where the drone rests when its step ends (a moving deck carried landings off it).
    """

    core_class = LandingCore


class LandingVectorEnv(TaskVectorEnv):
    """Batched :class:`LandingEnv`; same rules, next-step autoreset."""

    core_class = LandingCore
