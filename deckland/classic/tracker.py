"""The landing loop of thesis algorithm 1, from the drone's own sensors only.

Phases:

- ``approach``: the front camera sees the marker; the damped spring flies the drone
  towards it at constant height, turning in 10° steps to keep it within ±10°.
- ``bottom``: once the marker has left the front view close by, the bottom camera takes
  over; the drone centres above the marker and descends.
- ``search``: marker lost by the bottom camera: fly to where the marker should be now —
  its last observation moved by the deck's motion since then, as the EKF over the
  vessel's odometry estimates it — climbing 0.5 m per second lost to widen the view.
- ``touchdown``: at 0.75 m above the marker, centred, the power is reduced progressively
  (thesis ch. 4): the drone descends at a steady ``touchdown_speed`` while it keeps
  following the deck, until it meets it.

The drone's own position is dead-reckoned from its velocity readings; the marker's
pose (camera frame) is turned into a world-aligned offset with the measured attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deckland.classic.controller import DampedSpringController, SpringParams
from deckland.classic.detector import FiducialDetector, MarkerPose
from deckland.classic.ekf import DeckEKF, EKFConfig
from deckland.sim.camera import CameraConfig
from deckland.sim.geometry import euler_to_matrix
from deckland.sim.sensors import DroneReadings, VesselOdometry

PHASES = ("approach", "bottom", "search", "touchdown")


@dataclass(frozen=True)
class PipelineConfig:
    """Parameters of the landing loop."""

    marker_size: float = 0.30
    """Side of the fiducial, m."""
    rate_hz: float = 5.0
    """Control loop rate (the thesis ran at 1 Hz)."""
    touchdown_height: float = 0.75
    """Height of the camera above the marker at which the touchdown starts, m."""
    touchdown_speed: float = 0.5
    """Descent rate of the touchdown, m/s (the landing env's ``land``; the AR.Drone's
    vertical cap): the power is reduced progressively, not cut."""
    touchdown_tolerance: float = 0.15
    """Largest horizontal error at which a touchdown is started, m."""
    descend_within: float = 0.3
    """The descent waits until the drone is this close (horizontally) above the marker, m."""
    yaw_window: float = math.radians(10.0)
    """The marker is kept within ± this bearing in the front view."""
    yaw_step: float = math.radians(10.0)
    """Heading changes in steps of this size."""
    switch_distance: float = 2.5
    """Front → bottom camera only when the marker is lost closer than this (horizontal), m."""
    view_margin: float = math.radians(3.0)
    """The marker counts as below the front view this far inside its lower edge, rad."""
    bottom_patience: float = 0.6
    """Seconds of a missing marker in the bottom view before searching (and the longest
    time since the last sighting at which a touchdown may start)."""
    blind_height: float = 0.6
    """Within this height above the touchdown height, a lost marker is flown blind..."""
    blind_seconds: float = 4.0
    """...for this long."""
    front_patience: float = 1.5
    """Seconds of a missing marker, close by, after which the front view is given up."""
    climb_rate: float = 0.5
    """Climb per second with the marker lost, m (thesis: 0.5 m per 1 Hz cycle)."""
    max_climb: float = 3.0
    """Highest climb above the height where the marker was lost, m."""
    drift_time_constant: float = 1.5
    """Time constant of the drift estimate taken off the leaning commands, s (0: off,
    the thesis's controller as it was)."""
    spring: SpringParams = field(default_factory=SpringParams)
    ekf: EKFConfig = field(default_factory=EKFConfig)


@dataclass
class PipelineStep:
    """What one control tick decided, for the logs and plots."""

    command: np.ndarray
    """Normalised (roll, pitch, yaw, gaz)."""
    camera: str
    """Camera the next image should come from."""
    motors: bool
    phase: str
    seen: bool
    offset: np.ndarray
    """Estimated marker − drone (heading frame x, y, z) used as the target, m."""


class LandingPipeline:
    """``reset()``, ``vessel(odometry)`` at 50 Hz, ``compute(dt, observation)`` at the loop rate."""

    def __init__(
        self,
        front: CameraConfig | None,
        bottom: CameraConfig | None,
        config: PipelineConfig | None = None,
    ) -> None:
        self.config = config or PipelineConfig()
        self.detectors = {
            "front": FiducialDetector(front, self.config.marker_size),
            "bottom": FiducialDetector(bottom, self.config.marker_size),
        }
        self.cameras = {"front": front, "bottom": bottom}
        self.controller = DampedSpringController(self.config.spring)
        self.ekf = DeckEKF(self.config.ekf)
        self.reset()

    def reset(self) -> None:
        self.ekf.reset()
        self.controller.reset()
        self.phase = "approach"
        self.camera = "front"
        self.position = np.zeros(3)  # dead-reckoned, in the drone's own local frame
        self.last_time: float | None = None
        self.marker: np.ndarray | None = None  # marker position (local frame) when last seen
        self.marker_time: float | None = None
        self.lost_since: float | None = None
        self.lost_height = 0.0
        self.hold_height: float | None = None
        self.motors = True
        self.drift = np.zeros(2)
        self.last_command = np.zeros(4)

    def vessel(self, odometry: VesselOdometry) -> None:
        self.ekf.update(odometry.time, odometry.position, odometry.attitude, odometry.velocity)

    def _marker_offset(self, pose: MarkerPose, camera: str, drone: DroneReadings) -> np.ndarray:
        """Marker centre relative to the drone, world-aligned axes, from the camera pose."""
        cam = self.cameras[camera]
        # The lens sits on the body; the camera's axes turn with its mount (body or gimbal).
        in_mount = cam.body_to_camera_axes @ pose.translation
        body = euler_to_matrix(drone.attitude)
        return cam.mount_rotation(drone.attitude) @ in_mount + body @ np.asarray(cam.offset)

    def compute(self, dt: float, observation: dict) -> PipelineStep:
        """One tick: ``observation`` has ``image``, ``camera`` and ``drone`` (readings)."""
        drone: DroneReadings = observation["drone"]
        now = drone.time
        yaw = drone.attitude[2]
        c, s = math.cos(yaw), math.sin(yaw)
        velocity_world = np.array(
            [
                c * drone.velocity_heading[0] - s * drone.velocity_heading[1],
                s * drone.velocity_heading[0] + c * drone.velocity_heading[1],
                drone.velocity_heading[2],
            ]
        )
        if self.last_time is not None:
            self.position = self.position + velocity_world * (now - self.last_time)
        self.last_time = now
        if not self.motors:
            return self._step(np.zeros(4), False, np.zeros(3))

        camera = observation["camera"]
        pose = self.detectors[camera].detect(observation["image"])
        seen = pose is not None
        if seen:
            offset_world = self._marker_offset(pose, camera, drone)
            self.marker = self.position + offset_world
            self.marker_time = now
            self.lost_since = None
        elif self.marker is None:
            # Nothing seen yet: hold the height (against drift) and look ahead.
            if self.hold_height is None:
                self.hold_height = self.position[2]
            error = np.array([0.0, 0.0, self.hold_height - self.position[2], 0.0])
            velocity = np.array([*drone.velocity_heading, 0.0])
            return self._step(
                self.controller.compute(dt, {"error": error, "velocity": velocity}),
                False,
                error[:3],
            )

        target = self.marker.copy()
        if not seen:
            if self.lost_since is None:
                self.lost_since = now
                self.lost_height = self.position[2]
            try:
                target = target + self.ekf.motion_since(self.marker_time, now)
            except ValueError:
                pass  # no odometry yet: the last observation is the best guess
        offset_world = target - self.position
        horizontal = float(np.hypot(offset_world[0], offset_world[1]))
        height = -offset_world[2]

        # Phase changes. The front view is given up once the marker should have left it
        # (below its lower edge), or after it has been missing for a while close by.
        front = self.cameras["front"]
        lower_edge = math.atan(front.height / 2 / front.fy) - self.config.view_margin
        below_view = math.atan2(height, max(horizontal, 1e-3)) > lower_edge
        lost_for = now - self.marker_time
        if (
            self.phase == "approach"
            and not seen
            and horizontal < self.config.switch_distance
            and (below_view or lost_for > self.config.front_patience)
        ):
            self.phase, self.camera = "bottom", "bottom"
        elif (
            self.phase == "bottom"
            and not seen
            and camera == "bottom"
            and lost_for > self._patience(height, horizontal)
        ):
            self.phase = "search"
        elif self.phase == "search" and seen:
            self.phase = "bottom"
        if (
            self.phase == "bottom"
            and lost_for <= self._patience(height, horizontal)
            and height <= self.config.touchdown_height
            and horizontal <= self.config.touchdown_tolerance
        ):
            self.phase = "touchdown"

        # Target of the spring, per phase, in the heading frame.
        error = np.zeros(4)
        error[0] = c * offset_world[0] + s * offset_world[1]
        error[1] = -s * offset_world[0] + c * offset_world[1]
        if self.phase == "approach":
            # Hold the height of the first sighting while the front camera leads.
            if self.hold_height is None:
                self.hold_height = self.position[2]
            error[2] = self.hold_height - self.position[2]
            bearing = math.atan2(error[1], error[0])
            if abs(bearing) > self.config.yaw_window:
                error[3] = math.copysign(self.config.yaw_step, bearing)
        elif self.phase in ("bottom", "touchdown"):
            # Target: the marker itself; the z dead-band (0.75 m) stops the descent where
            # the touchdown starts.
            error[2] = offset_world[2]
            if horizontal > self.config.descend_within:
                error[2] = max(error[2], 0.0)  # centre first, then descend
        else:
            # Search: fly to the predicted marker, climbing to widen the view.
            climb = min(self.config.climb_rate * (now - self.lost_since), self.config.max_climb)
            error[2] = self.lost_height + climb - self.position[2]
        velocity = np.array(
            [drone.velocity_heading[0], drone.velocity_heading[1], drone.velocity_heading[2], 0.0]
        )
        # The target moves with the deck: its velocity (EKF) is the spring's reference
        # velocity (eq. 4.1–4.2), so a moving platform is followed without lag.
        target_velocity = np.zeros(4)
        if self.ekf.time is not None:
            deck_velocity = self.ekf.x[6:8]
            target_velocity[0] = c * deck_velocity[0] + s * deck_velocity[1]
            target_velocity[1] = -s * deck_velocity[0] + c * deck_velocity[1]
        command = self.controller.compute(
            dt, {"error": error, "velocity": velocity, "target_velocity": target_velocity}
        )
        # The drone takes velocity set-points: following a moving deck needs its velocity
        # as a set-point too, or the spring trails it by v/K_rp (0.33 m at 0.1 m/s).
        command[1] += target_velocity[0]
        command[0] += target_velocity[1]
        if self.config.drift_time_constant > 0:
            # The drone flies its velocity commands with a slowly varying bias (drift):
            # estimate it from measured minus commanded velocity and take it off, or the
            # spring settles a drift/K_rp (≈ 0.1 m) beside the marker.
            gain = min(1.0, dt / self.config.drift_time_constant)
            commanded = np.array([self.last_command[1], self.last_command[0]])
            self.drift = self.drift + gain * (velocity[:2] - commanded - self.drift)
            command[1] -= self.drift[0]
            command[0] -= self.drift[1]
            command[:2] = np.clip(
                command[:2], -self.config.spring.max_rp, self.config.spring.max_rp
            )
        if self.phase == "touchdown":
            command[3] = -self.config.touchdown_speed
        self.last_command = command.copy()
        return self._step(command, seen, error[:3])

    def _patience(self, height: float, horizontal: float) -> float:
        """How long a lost marker is flown on its prediction before searching.

        Close above the marker it leaves the narrow bottom view at the slightest offset,
        yet the prediction (last sighting + deck motion) is then at its most accurate:
        the final metre is flown blind for a few seconds rather than climbing away.
        """
        near = (
            height <= self.config.touchdown_height + self.config.blind_height
            and horizontal <= self.config.descend_within
        )
        return self.config.blind_seconds if near else self.config.bottom_patience

    def _step(self, command, seen, offset) -> PipelineStep:
        return PipelineStep(
            np.asarray(command, dtype=np.float64),
            self.camera,
            self.motors,
            self.phase,
            bool(seen),
            np.asarray(offset, dtype=np.float64),
        )


__all__ = ["PHASES", "LandingPipeline", "PipelineConfig", "PipelineStep"]
