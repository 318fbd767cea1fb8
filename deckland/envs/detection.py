"""``deckland/LandmarkDetection-v0``: find the pad from 20 m and trigger above it."""

from __future__ import annotations

import numpy as np

from deckland.envs.base import MacroAction, TaskCore, TaskEnv, TaskVectorEnv
from deckland.envs.tasks import TASKS, DetectionAction

DETECTION_ZONE = 1.5
"""Half-side of the target zone around the pad centre, in m."""
MOVE_SPEED = 0.5
MOVE_SECONDS = 2.0


def planar_moves() -> tuple[MacroAction, ...]:
    """Forward, backward, left, right: 0.5 m/s along the body axes for 2 s (≈ 1 m)."""
    v = MOVE_SPEED
    return (
        MacroAction("forward", (v, 0.0, 0.0, 0.0), MOVE_SECONDS),
        MacroAction("backward", (-v, 0.0, 0.0, 0.0), MOVE_SECONDS),
        MacroAction("left", (0.0, v, 0.0, 0.0), MOVE_SECONDS),
        MacroAction("right", (0.0, -v, 0.0, 0.0), MOVE_SECONDS),
    )


class DetectionCore(TaskCore):
    """The detection task's rules: four moves and a trigger, success inside the zone."""

    actions = (*planar_moves(), MacroAction("trigger", (0.0, 0.0, 0.0, 0.0), 0.0))
    max_steps = TASKS["detection"].max_steps
    start_box = 15.0
    zone = DETECTION_ZONE

    def outcome(self, index, actions, contact):
        offset = self.world.offset()[index]
        inside = np.all(np.abs(offset[:, :2]) <= DETECTION_ZONE, axis=1)
        trigger = actions == DetectionAction.TRIGGER
        reward = np.where(trigger, np.where(inside, 1.0, -1.0), -0.01)
        return reward, trigger, trigger & inside


class LandmarkDetectionEnv(TaskEnv):
    """Landmark detection: explore at constant height and trigger above the landing pad.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``: the last four frames of the bottom camera (grey,
    81° FOV, tilting with the drone), the first frame repeated at reset.
    One observation is 28 224 bytes (``env.unwrapped.observation_bytes``). A replay buffer
    holds two per transition: ``deckland.envs.replay_memory_bytes(env, n)`` gives its
    memory. Stable-Baselines3's default ``buffer_size`` (1 000 000) would take 52.6 GiB;
    set ``buffer_size`` (50 000: 2.6 GiB).

    ## Actions (``Discrete(5)``, ``DetectionAction``)
    | index | action | macro-action |
    |---|---|---|
    | 0 | forward | 0.5 m/s along body x for 2 s (≈ 1 m), then settle |
    | 1 | backward | −0.5 m/s along body x for 2 s |
    | 2 | left | 0.5 m/s along body y for 2 s |
    | 3 | right | −0.5 m/s along body y for 2 s |
    | 4 | trigger | ends the episode |

    After each move a zero command is held for ``settle_seconds`` (2 s) while the drone
    settles; then one frame is taken.

    ## Rewards and episode end
    Trigger with ``|dx|, |dy| <= 1.5 m`` (pad minus drone, world frame): +1, terminated,
    ``info["success"] = True``. Trigger elsewhere: −1, terminated. Any move: −0.01.
    Truncated after 20 steps.

    ## Start
    ``altitude`` (20 m) above the pad, uniform in a 15 m × 15 m box centred on the pad,
    uniform yaw. ``reset(options=...)`` accepts ``uav_position`` (x, y, z), ``uav_yaw``
    and ``texture`` to place a case exactly.

    ## Arguments
    ``textures`` (``single``, ``train``, ``test``, ``water-train``, ``water-test``,
    ``mosaic``, ``cluttered``, a folder, or a list of names), ``texture_every`` (episodes
    between texture changes, an integer >= 1; the thesis trained with 50), ``platform``,
    ``marker`` (``mbzirc``, ``mbzirc-corrupted``, ``aruco``, ``apriltag``),
    ``marker_size`` (0.05–10 m), ``altitude`` (in (1.5, 45] m), ``drift``,
    ``command_noise``, ``camera`` (profile), ``randomize_images`` (brightness, contrast,
    gamma, noise, blur per episode), ``pad_shading`` (the deck's own look per episode:
    a random gain and offset of its greys, a shadow across part of it, dust and wear; for
    training), ``altitude_low`` (start heights drawn in
    [altitude_low, altitude], for training), ``settle_seconds`` (0–60 s), ``physics_hz``
    (100–1000 Hz), ``frame_hz`` (extra frames during moves, for videos: > 0 and at most
    ``physics_hz``; None, the default, takes one frame per macro-step), ``range_hz``
    (range-finder readings per second within a step in ``info["range_history"]``, the
    sea tests' 10; None: one per step), ``gimbal`` (the bottom camera held level in roll
    and pitch, as in the sea tests; False: fixed to the body, as the thesis's), ``start_box``
    (side of the start square, 0–60 m: 15 here, 3 for the descent), ``range_finder`` and
    ``barometer`` (``deckland.sim.sensors.RangeFinder`` / ``Barometer``: the drone's
    sensors; by default the AR.Drone 2.0's 6 m ultrasound), ``render_mode``. A value out
    of its range, NaN, or of the wrong type (``True`` or ``"20"`` for a number) raises a
    ``ValueError`` that names the argument.

    Actions are integers of the action space (``True``, ``1.0`` and ``3.9`` are refused,
    not converted), in the single and the vector env alike. ``reset(seed=...)`` takes an
    integer >= 0; the vector env also a list of one seed (or None) per env.

    ## Info
    The drone's sensors: ``range`` (the range finder along the body's down axis, to the
    deck or the ground or water under it; ``inf`` without an echo: beyond its range,
    tilted past its beam, or a missed echo) and ``baro_altitude`` (the barometer: height
    above the still water or ground, z = 0, noisy, with a drifting offset). Evaluation
    hands agents these alone. Ground truth, for metrics: ``uav_position``, ``uav_yaw``,
    ``pad_position``, ``offset`` (pad − drone, world), ``height_above_deck``,
    ``pad_pixel``, ``texture``, ``steps`` and ``success``.

    ## Version history
    v0: first version (QLaB landmark detection, thesis §5.3.2).
    """

    core_class = DetectionCore


class LandmarkDetectionVectorEnv(TaskVectorEnv):
    """Batched :class:`LandmarkDetectionEnv`; same rules, next-step autoreset."""

    core_class = DetectionCore
