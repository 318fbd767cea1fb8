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

from dataclasses import dataclass

import numpy as np

from deckland.agents.heave import GENTLE_SHARE
from deckland.envs.continuous import DEFAULT_CONTROL, SETPOINT_SCALE
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.landing import MAX_DECK_TILT, MAX_IMPACT_SPEED
from deckland.envs.tasks import TASKS, LandingAction
from deckland.envs.tasks import DetectionAction as Move
from deckland.sim.world import LEG_CLEARANCE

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
HEAVE_GRID = 0.05
"""s between the looked-ahead samples: 2.5 cm of a full-rate descent."""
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


@dataclass(frozen=True)
class DeckAhead:
    """The deck under each of k drones over the next two steps (its own and a hover after
    it, so that a label never leaves the drone where the next crest meets it while it
    hovers), or over :func:`deck_ahead`'s shorter ``look_ahead``, every ``HEAVE_GRID``
    from one grid step after now: the simulator's own future, so for a training expert
    only."""

    gap: np.ndarray
    """(k, T) m: the height the drone's body would rest at on the pad, minus its height now."""
    climb: np.ndarray
    """(k, T) m/s: the pad's vertical speed."""
    tilt: np.ndarray
    """(k, T) degrees: the deck's tilt from level."""
    drone_climb: np.ndarray
    """(k,) m/s: the drone's vertical speed now."""
    drift: np.ndarray
    """(k,) m/s: the autopilot's drift on the vertical set-point now."""
    response_rate: float
    """1/s: how fast the drone's vertical speed follows its set-point. The velocity loop is
    a PD on the speed, kp (v* - v) - kd a, so it is first order with rate kp / (1 + kd)."""


def deck_ahead(
    world, index: np.ndarray, settle_seconds: float, look_ahead: float | None = None
) -> DeckAhead:
    """What :class:`DeckAhead` holds for the drones ``index`` of a ``deckland.sim.World``
    whose steps settle for ``settle_seconds`` after each held set-point. ``look_ahead``
    (s, to the nearest grid step) cuts the future shorter than the two steps: a contact
    later than that is not foreseen, as by a pilot who can predict the deck only so far
    ahead."""
    horizon = 2 * (MOVE_SECONDS + settle_seconds)
    if look_ahead is not None:
        if not HEAVE_GRID <= look_ahead <= horizon:
            raise ValueError(
                f"look_ahead={look_ahead!r} must be between {HEAVE_GRID:g} s and the two"
                f" steps' {horizon:g} s"
            )
        horizon = look_ahead
    times = np.arange(1, round(horizon / HEAVE_GRID) + 1) * HEAVE_GRID
    rows = np.repeat(index, len(times))
    at = world.time[rows] + np.tile(times, len(index))
    position, rotation = world.platform.deck_matrix(at, rows)
    shape = (len(index), len(times))
    tilt = np.degrees(np.arccos(np.clip(rotation[:, 2, 2], -1.0, 1.0)))
    vehicle = world.vehicles.config
    return DeckAhead(
        gap=position[:, 2].reshape(shape) + LEG_CLEARANCE - world.uav_position[index, 2][:, None],
        climb=world.platform.velocity(at, rows)[:, 2].reshape(shape),
        tilt=tilt.reshape(shape),
        drone_climb=world.vehicles.velocity[index, 2].copy(),
        drift=world.vehicles.drift[index, 2].copy(),
        response_rate=vehicle.velocity_kp / (1.0 + vehicle.velocity_kd),
    )


def meets_deck(ahead: DeckAhead, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether each drone, holding the set-point ``up`` (k,) for its step and then hovering,
    meets the deck within the look-ahead, and whether gently (impact speed and tilt within
    ``GENTLE_SHARE`` of the landing's limits, a margin for the noise of the flown
    set-points). The drone's vertical speed follows its set-point, drift included, at the
    velocity loop's rate. (``deckland.agents.heave`` predicts the same touchdown for a
    pilot, from a model fitted to its sensors; the expert reads the deck's true future.)"""
    steps = ahead.gap.shape[1]
    held = int(np.sum(np.arange(1, steps + 1) * HEAVE_GRID <= MOVE_SECONDS))
    # Each grid step closes the same share of the gap to a target that is constant while
    # the step is held and while it hovers after, so the lag's speeds are geometric.
    keep = np.exp(-HEAVE_GRID * ahead.response_rate)
    holding = (up * SETPOINT_SCALE[2] + ahead.drift)[:, None]
    start = ahead.drone_climb.astype(np.float64)[:, None]
    decay = keep ** np.arange(1, held + 1)
    during = holding + (start - holding) * decay
    end = during[:, -1:] if held else start
    hover = ahead.drift[:, None]
    after = hover + (end - hover) * keep ** np.arange(1, steps - held + 1)
    speed = np.concatenate([during, after], axis=1)
    below = np.cumsum(speed, axis=1) * HEAVE_GRID <= ahead.gap
    meets = below.any(axis=1)
    first = np.argmax(below, axis=1)  # the first contact, where there is one
    rows = np.arange(len(first))
    impact = ahead.climb[rows, first] - speed[rows, first]
    gentle = (impact <= GENTLE_SHARE * MAX_IMPACT_SPEED) & (
        ahead.tilt[rows, first] <= GENTLE_SHARE * MAX_DECK_TILT
    )
    return meets, meets & gentle


def time_to_heave(up: np.ndarray, inside: np.ndarray, ahead: DeckAhead) -> np.ndarray:
    """The vertical labels ``up`` (k,) timed to the deck: a descent that the deck would meet
    hard becomes a hover, and a hover that it would meet (hard, or at all outside the
    landing zone, where a touchdown may miss the pad) becomes a climb."""
    meets, gentle = meets_deck(ahead, np.full(len(up), -1.0))
    up = np.where((up == -1.0) & meets & ~gentle, 0.0, up)
    meets, gentle = meets_deck(ahead, np.zeros(len(up)))
    risky = meets & (~gentle | ~inside)
    return np.where((up == 0.0) & risky, 1.0, up)


def expert_setpoints(
    offset: np.ndarray,
    yaw: np.ndarray,
    climb_outside: float = 0.0,
    climb_ceiling: float = 0.0,
    descent_cone: float = DESCENT_ZONE_PER_METRE,
    land_within: float = LANDING_LAND_WITHIN,
    recentre_below: float = 0.0,
    ahead: DeckAhead | None = None,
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
    With ``ahead`` (the deck's future, :func:`deck_ahead`) the labels are timed to the
    deck's heave (:func:`time_to_heave`), so that a camera-only policy with the range
    finder's history can learn to wait for a quiet deck.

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
    if ahead is not None:
        up = time_to_heave(up, inside, ahead)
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
        if task == "continuous":
            # Its set-points cover a share of the offset in one 2-s hold and its settle.
            self.control = dict(DEFAULT_CONTROL)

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
