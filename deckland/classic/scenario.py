"""Closed-loop landings of the classic pipeline in the simulated world (thesis §4.2).

``fly(scenario, seed)`` starts the drone so that the marker is first seen 2–4.5 m ahead
and 0.8–1.4 m below, runs the pipeline at its loop rate with the vessel's odometry at
50 Hz, and returns the flight log and its metrics. Only the pipeline's inputs come from
the simulator's sensors and cameras; ground truth is logged for evaluation alone.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from deckland.classic.tracker import LandingPipeline, PipelineConfig
from deckland.envs.landing import MAX_DECK_TILT, MAX_IMPACT_SPEED, check_touchdown_limits
from deckland.sim.geometry import matrix_to_euler
from deckland.sim.sensors import Sensors
from deckland.sim.vehicle import normalised_to_setpoints
from deckland.sim.wind import WindConfig
from deckland.sim.world import World, WorldConfig

SCENARIOS = (
    "static",
    "ugv-straight",
    "ugv-rotate",
    "usv-roll",
    "usv-pitch",
    "usv-roll-pitch",
    *(f"usv-sea-state-{state}" for state in range(6)),
)
"""The thesis's scenarios, and the sea states (which it did not fly)."""
THESIS_LANDING_SECONDS = {
    "static": 37.0,
    "ugv-straight": 82.0,
    "ugv-rotate": 82.0,
    "usv-roll": 25.0,
    "usv-pitch": 34.0,
    "usv-roll-pitch": 23.0,
}
ODOMETRY_HZ = 50.0


@dataclass(frozen=True)
class FlightConfig:
    """One flight: where, with which cameras, for how long."""

    scenario: str = "static"
    camera: str = "ardrone"
    """Camera profile (the thesis flew the AR.Drone's cameras)."""
    max_seconds: float = 120.0
    pipeline: PipelineConfig = field(default_factory=PipelineConfig)
    texture: str | None = None
    """Ground/sea texture; None: a sea test texture on the vessel, asphalt otherwise."""
    wind: float = 0.0
    """Mean wind, m/s (with turbulence and gusts; ``deckland.sim.wind``); 0: calm."""
    max_impact_speed: float = MAX_IMPACT_SPEED
    """m/s: the fastest touchdown (towards the deck, its motion counted) that is a landing,
    as in ``Landing-v0``."""
    max_deck_tilt: float = MAX_DECK_TILT
    """°: the steepest deck a touchdown may meet and be a landing."""
    start: str = "aligned"
    """``aligned``: the marker 2–4.5 m ahead, at most 0.3 m to the side, heading within
    8°; ``offset``: up to 2 m to the side and 25° off (the thesis's static run first saw
    the marker 1.93 m to the side), still inside the front camera's view."""

    @property
    def at_sea(self) -> bool:
        """Whether the scenario is one of the sea states, flown in the sea suite's world."""
        return self.scenario.startswith("usv-sea-state-")

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {self.scenario!r}; valid: {', '.join(SCENARIOS)}")
        if not (math.isfinite(self.max_seconds) and self.max_seconds > 0):
            raise ValueError(f"max_seconds must be positive, got {self.max_seconds}")
        WindConfig(self.wind)  # checks the speed
        check_touchdown_limits(self.max_impact_speed, self.max_deck_tilt)
        if self.start not in STARTS:
            raise ValueError(f"unknown start {self.start!r}; valid: {', '.join(STARTS)}")


@dataclass
class FlightLog:
    """Everything that happened, at the control rate."""

    time: list = field(default_factory=list)
    uav: list = field(default_factory=list)
    """True drone position and yaw (x, y, z, yaw)."""
    uav_velocity: list = field(default_factory=list)
    pad: list = field(default_factory=list)
    """True pad centre (x, y, z) and deck roll, pitch."""
    command: list = field(default_factory=list)
    offset: list = field(default_factory=list)
    """The pipeline's estimated marker offset (heading frame)."""
    seen: list = field(default_factory=list)
    camera: list = field(default_factory=list)
    phase: list = field(default_factory=list)
    frames: list = field(default_factory=list)


@dataclass
class FlightResult:
    scenario: str
    seed: int
    landed: bool
    """Touched down on the deck plate, no faster than ``max_impact_speed`` towards it and
    on a deck no steeper than ``max_deck_tilt`` (the landing env's rule)."""
    touchdown_error: float | None
    """Horizontal distance of the touchdown from the marker centre, m."""
    landing_time: float | None
    """From the first detection to touchdown, s."""
    first_detection_distance: float
    """Horizontal distance to the marker when first seen, m."""
    time_lost: float
    """Seconds without the marker in view after the first detection."""
    outcome: str
    impact_speed: float | None = None
    """Speed towards the surface at touchdown (the deck's motion counted), m/s."""
    touchdown_tilt: float | None = None
    """The deck's tilt from level at touchdown, °."""

    def as_dict(self) -> dict:
        return asdict(self)


STARTS = {"aligned": (0.3, 8.0), "offset": (2.0, 25.0)}
"""Start kinds: the largest offset to the side (m) and heading error (°)."""


def start_pose(world: World, rng: np.random.Generator, start: str = "aligned"):
    """Drone start: marker 2–4.5 m ahead, 0.8–1.4 m below, to the side and off the heading
    as ``start`` allows (``STARTS``), within 80 % of the front camera's view."""
    side, heading_error = STARTS[start]
    pad, rotation = world.pad_pose(np.array([0]))
    heading = math.atan2(rotation[0, 1, 0], rotation[0, 0, 0]) + rng.uniform(-math.pi, math.pi)
    front = world.cameras["front"]
    vfov = 2 * math.atan(front.height / 2 / front.fy)
    hfov = 2 * math.atan(front.width / 2 / front.fx)
    while True:
        ahead, below = rng.uniform(2.0, 4.5), rng.uniform(0.8, 1.4)
        lateral = rng.uniform(-side, side)
        off = rng.uniform(-math.radians(heading_error), math.radians(heading_error))
        # The marker's bearing from the camera axis (left positive): the drone stands
        # `lateral` to the pad's left, and its yaw is `off` left of the heading.
        bearing = math.atan2(-lateral, ahead) - off
        if math.atan2(below, ahead) < 0.8 * vfov / 2 and abs(bearing) < 0.8 * hfov / 2:
            break
    yaw = heading + off
    c, s = math.cos(heading), math.sin(heading)
    position = pad[0] + np.array([-ahead * c - lateral * s, -ahead * s + lateral * c, below])
    return position, yaw


def fly(
    config: FlightConfig, seed: int = 0, record_frames: int = 0
) -> tuple[FlightResult, FlightLog]:
    """Fly one landing; ``record_frames`` > 0 keeps every n-th camera frame for a video."""
    marker_size = config.pipeline.marker_size
    platform = config.scenario
    texture = config.texture or ("water-12" if platform.startswith("usv") else "asphalt-12")
    world = World(
        1,
        WorldConfig(
            platform=platform,
            marker="aruco",
            marker_size=marker_size,
            camera=config.camera,
            wind=WindConfig(config.wind),
            # At sea, the sea suite's world: drag and ground effect, and the real camera.
            aerodynamics=config.at_sea,
            camera_tier="real" if config.at_sea else None,
        ),
    )
    rng = np.random.default_rng(seed)
    world.reset(np.array([0]), rng, np.zeros((1, 3)), np.zeros(1), [texture], [None])
    position, yaw = start_pose(world, rng, config.start)
    world.vehicles.state[0, 0:3] = position
    world.vehicles.state[0, 8] = yaw
    sensors = Sensors(world, 0, seed=seed + 1)
    pipeline = LandingPipeline(world.cameras["front"], world.cameras["bottom"], config.pipeline)
    log = FlightLog()
    control_dt = 1.0 / config.pipeline.rate_hz
    substeps = max(1, int(round(ODOMETRY_HZ * control_dt)))
    camera = "front"
    first_seen: float | None = None
    first_distance = float("nan")
    lost_time = 0.0
    contact = False
    tick = 0
    while world.time[0] < config.max_seconds:
        image = world.image(0, camera)
        step = pipeline.compute(
            control_dt, {"image": image, "camera": camera, "drone": sensors.drone()}
        )
        pad, rotation = world.pad_pose(np.array([0]))
        if step.seen and first_seen is None:
            first_seen = float(world.time[0])
            first_distance = float(np.hypot(*(pad[0, :2] - world.uav_position[0, :2])))
        if first_seen is not None and not step.seen and step.motors:
            lost_time += control_dt
        _log(log, world, pad[0], rotation[0], step, camera)
        if record_frames and tick % record_frames == 0:
            log.frames.append((len(log.time) - 1, camera, image))
        tick += 1
        camera = step.camera
        world.vehicles.motors[0] = step.motors
        setpoint = normalised_to_setpoints(step.command, world.config.vehicle)[None]
        for _ in range(substeps):
            contact = bool(world.advance(setpoint, control_dt / substeps)[0])
            pipeline.vessel(sensors.vessel())
            if contact:
                break
        if contact:
            break
    return _result(config, seed, world, contact, first_seen, first_distance, lost_time), log


def _log(log: FlightLog, world: World, pad, rotation, step, camera) -> None:
    rpy = matrix_to_euler(rotation)
    log.time.append(float(world.time[0]))
    log.uav.append([*world.uav_position[0], world.uav_attitude[0, 2]])
    log.uav_velocity.append(list(world.vehicles.velocity[0]))
    log.pad.append([*pad, rpy[0], rpy[1]])
    log.command.append(list(step.command))
    log.offset.append(list(step.offset))
    log.seen.append(step.seen)
    log.camera.append(camera)
    log.phase.append(step.phase)


def _result(config, seed, world, contact, first_seen, first_distance, lost_time) -> FlightResult:
    on_deck = bool(contact and world.on_deck(world.uav_position)[0])
    touched = bool(world.touched[0])
    gentle = touched and float(world.impact_speed[0]) <= config.max_impact_speed
    level = touched and float(world.touchdown_tilt[0]) <= config.max_deck_tilt
    error = None
    landed_time = None
    outcome = "timeout"
    if contact:
        local = world.deck_coordinates(world.uav_position)[0]
        error = float(np.hypot(local[0], local[1]))
        outcome = (
            "missed the deck"
            if not on_deck
            else "too hard"
            if not gentle
            else "deck too steep"
            if not level
            else "landed"
        )
        if first_seen is not None:
            landed_time = float(world.time[0]) - first_seen
    elif first_seen is None:
        outcome = "never saw the marker"
    return FlightResult(
        config.scenario,
        seed,
        on_deck and gentle and level,
        error,
        landed_time,
        first_distance,
        lost_time,
        outcome,
        float(world.impact_speed[0]) if touched else None,
        float(world.touchdown_tilt[0]) if touched else None,
    )
