"""A privileged expert for every task: it reads the true pad offset.

The expert is what a demonstration would show: move along the body axis with the larger
offset towards the pad, and trigger (detection) or descend (descent, landing) once the
drone is well inside the target zone. On the continuous landing it sets a velocity
towards the pad and descends at full rate while inside the same zone. It sees the
simulator's ``info`` (offset and yaw), never the camera, so it is a teacher for training
(DQN from demonstrations, Hester et al. 2018) and an upper reference in benchmarks — not
an agent that could fly a real drone.
"""

from __future__ import annotations

import numpy as np

from deckland.envs.continuous import SETPOINT_SCALE
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.tasks import TASKS, LandingAction
from deckland.envs.tasks import DetectionAction as Move

INNER_ZONE = {"detection": 0.9, "descent": 0.35, "landing": 0.35}
"""Half-side (m) inside which the expert finishes. Detection: well inside the 1.5 m zone,
so that a ~1 m move that over- or undershoots by 20 % still ends inside. Descent: a
descent step (6 s with the settle) drifts the drone up to ~0.4 m sideways, so close to
the end the expert centres to 0.35 m first. The landing descends as the descent does."""
DESCENT_ZONE_PER_METRE = 0.08
"""Higher up the descent zone widens to 0.08 m per metre of height: a pixel there spans
more ground, so demanding 0.35 m from 20 m (under a pixel) would teach a network to
hover and search; the later, lower steps centre the drone anyway."""

LANDING_TOUCHDOWN_HEIGHT = 1.5
LANDING_LAND_WITHIN = 0.5
"""Landing: below 1.5 m the expert lands within 0.5 m of the centre (the pad's half-side
is 0.74 m; the 3 s of the landing drift the drone a little)."""

CONTINUOUS_GAIN = 0.9
"""Share of the sideways offset one continuous step aims to cover: a set-point held for
2 s moves the drone about twice its speed, and the settle carries it a little further,
so aiming short keeps it from overshooting."""
EXPERT_TASKS = (*INNER_ZONE, "continuous")
"""The tasks the expert plays (the continuous one with :func:`expert_setpoints`)."""


def body_offsets(offset: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World-frame pad offsets (k, ≥2) in the drone's body frame (x forward, y left)."""
    offset = np.atleast_2d(np.asarray(offset, np.float64))
    yaw = np.atleast_1d(np.asarray(yaw, np.float64))
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * offset[:, 0] + s * offset[:, 1], -s * offset[:, 0] + c * offset[:, 1]], 1)


def expert_actions(task: str, offset: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """The expert's action for each row of ``offset`` (pad − drone, world; x, y, z) and
    ``yaw``."""
    if task not in INNER_ZONE:
        raise ValueError(f"no expert for task {task!r}; valid: {', '.join(INNER_ZONE)}")
    body = body_offsets(offset, yaw)
    along_x = np.abs(body[:, 0]) >= np.abs(body[:, 1])
    move = np.where(
        along_x,
        np.where(body[:, 0] > 0, Move.FORWARD, Move.BACKWARD),
        np.where(body[:, 1] > 0, Move.LEFT, Move.RIGHT),
    )
    height = -np.atleast_2d(np.asarray(offset, np.float64))[:, 2]
    zone = np.full(len(body), INNER_ZONE[task])
    if task != "detection":
        zone = np.maximum(zone, DESCENT_ZONE_PER_METRE * height)
    final = np.full(len(body), TASKS[task].final_action)
    if task == "landing":
        # The whole landing: descend as in the descent task down to 1.5 m, then land once
        # within 0.5 m of the pad's centre.
        low = height <= LANDING_TOUCHDOWN_HEIGHT
        zone = np.where(low, LANDING_LAND_WITHIN, zone)
        final = np.where(low, LandingAction.LAND, LandingAction.DESCEND)
    inside = np.all(np.abs(body) <= zone[:, None], axis=1)
    return np.where(inside, final, move).astype(np.int64)


def lateral_setpoints(body: np.ndarray) -> np.ndarray:
    """(k, 2) forward and left set-points in [-1, 1] that cover ``CONTINUOUS_GAIN`` of each
    body-frame offset (k, 2) in one held set-point."""
    return np.clip(body * CONTINUOUS_GAIN / (MOVE_SECONDS * SETPOINT_SCALE[:2]), -1.0, 1.0)


def expert_setpoints(
    offset: np.ndarray,
    yaw: np.ndarray,
    climb_outside: float = 0.0,
    climb_ceiling: float = 0.0,
    descent_cone: float = DESCENT_ZONE_PER_METRE,
    land_within: float = LANDING_LAND_WITHIN,
    recentre_below: float = 0.0,
) -> np.ndarray:
    """The continuous expert's set-points (k, 4) in [-1, 1] for ``deckland/LandingContinuous-v0``:
    a velocity towards the pad, and full descent while inside the landing's zone (by
    default as the discrete landing's expert: 0.08 m per metre of height, 0.5 m below
    1.5 m). ``descent_cone`` sets the zone above 1.5 m to that many metres per metre of
    height, so that a wider one asks a camera-only policy for less precision high up,
    where the pad is a few pixels. ``land_within`` sets the zone below 1.5 m, so that a
    narrower one leaves more of the pad for a gust to drift the drone over in the last step.
    Below ``recentre_below`` (m) a drone outside the zone climbs rather than hold its
    height, so that it re-centres above the deck's crests instead of where one meets it.

    With ``climb_outside`` above 0 it also climbs at full rate while the pad is farther off
    than that share of the height on either body axis (the camera's half-view is
    tan(hfov/2) = 0.85 of it, ``CameraConfig.hfov_deg``), so that a drone which has
    drifted low beside the pad, or lost it from view, regains it: a camera-only policy
    can learn that, the pad being at the frame's edge or beyond. With ``climb_ceiling``
    above 0 it climbs so only below that height: higher up, the pad of a few pixels gives
    a camera-only policy no edge to learn from.
    """
    body = body_offsets(offset, yaw)
    lateral = lateral_setpoints(body)
    height = -np.atleast_2d(np.asarray(offset, np.float64))[:, 2]
    zone = np.where(
        height <= LANDING_TOUCHDOWN_HEIGHT,
        land_within,
        np.maximum(INNER_ZONE["landing"], descent_cone * height),
    )
    inside = np.all(np.abs(body) <= zone[:, None], axis=1)
    # -1 is full descent (0.5 m/s): a touchdown at that speed is a gentle one.
    up = np.where(inside, -1.0, 0.0)
    if climb_outside > 0:
        far = np.any(np.abs(body) > climb_outside * np.maximum(height, 0.0)[:, None], axis=1)
        if climb_ceiling > 0:
            far &= height < climb_ceiling
        up = np.where(far & ~inside, 1.0, up)
    up = np.where((height < recentre_below) & ~inside, 1.0, up)
    return np.column_stack([lateral, up, np.zeros(len(body))]).astype(np.float32)


def expert_actions_from_infos(task: str, infos: dict) -> np.ndarray:
    """The expert's actions from a vector env's ``infos`` (arrays with one row per env)."""
    return expert_actions(task, infos["offset"], infos["uav_yaw"])


class ExpertAgent:
    """The privileged expert (true offsets from ``info``) behind the ``Agent`` interface:
    an upper reference in the benchmark, not a pilot (no real drone knows the offsets)."""

    privileged = True
    """Evaluation hands it the whole ``info`` (``agent_view``), not the sensors alone."""

    def __init__(self, task: str) -> None:
        if task not in EXPERT_TASKS:
            raise ValueError(f"no expert for task {task!r}; valid: {', '.join(EXPERT_TASKS)}")
        self.task = task
        self.info = None

    def reset(self) -> None:
        self.info = None

    def observe(self, info: dict) -> None:
        self.info = info

    def act(self, observation):
        if self.info is None:
            raise ValueError("the expert reads the env's info: call observe(info) before act()")
        offset, yaw = self.info["offset"][None], [self.info["uav_yaw"]]
        if self.task == "continuous":
            return expert_setpoints(offset, yaw)[0]
        return int(expert_actions(self.task, offset, yaw)[0])
