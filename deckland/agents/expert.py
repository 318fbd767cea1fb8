"""A privileged expert for the detection and descent tasks: it reads the true pad offset.

The expert is what a demonstration would show: move along the body axis with the larger
offset towards the pad, and trigger (detection) or descend (descent) once the drone is
well inside the target zone. It sees the simulator's ``info`` (offset and yaw), never the
camera, so it is a teacher for training (DQN from demonstrations, Hester et al. 2018) and
an upper reference in benchmarks — not an agent that could fly a real drone.
"""

from __future__ import annotations

import numpy as np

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


def expert_actions_from_infos(task: str, infos: dict) -> np.ndarray:
    """The expert's actions from a vector env's ``infos`` (arrays with one row per env)."""
    return expert_actions(task, infos["offset"], infos["uav_yaw"])


class ExpertAgent:
    """The privileged expert (true offsets from ``info``) behind the ``Agent`` interface:
    an upper reference in the benchmark, not a pilot (no real drone knows the offsets)."""

    privileged = True
    """Evaluation hands it the whole ``info`` (``agent_view``), not the sensors alone."""

    def __init__(self, task: str) -> None:
        if task not in INNER_ZONE:
            raise ValueError(f"no expert for task {task!r}; valid: {', '.join(INNER_ZONE)}")
        self.task = task
        self.info = None

    def reset(self) -> None:
        self.info = None

    def observe(self, info: dict) -> None:
        self.info = info

    def act(self, observation) -> int:
        return int(expert_actions(self.task, self.info["offset"][None], [self.info["uav_yaw"]])[0])
