"""Damped-spring controller of tum_ardrone's autopilot (thesis eq. 4.1–4.6, table 4.4).

Each axis is a spring of stiffness K pulling towards the target, with damping
c = ξ·2√(K·m) (critically damped for ξ = 1) acting on the velocity error. Errors are
rotated into the body frame; outputs are the AR.Drone normalised commands
(roll, pitch, yaw, gaz) in [−1, 1], with zero on any axis inside its dead-band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SpringParams:
    """Controller parameters (defaults: thesis table 4.4)."""

    K_direct: float = 5.0
    """Spring of the directly controlled axes (yaw, z)."""
    K_rp: float = 0.3
    """Spring of the leaning axes (x, y)."""
    xy_damping_factor: float = 0.65
    """ξ of the leaning axes."""
    drone_mass: float = 0.525
    """The mass the springs are tuned for (tum_ardrone's value), kg."""
    max_yaw: float = 1.0
    max_gaz_rise: float = 1.0
    max_gaz_drop: float = -0.1
    max_rp: float = 1.0
    deadband_xy: float = 0.10
    """|x|, |y| error below which the leaning command is zero, m."""
    deadband_z: float = 0.75
    """|z| error below which the vertical command is zero, m."""
    deadband_yaw: float = math.radians(5.0)
    """|yaw| error below which the yaw command is zero, rad."""

    def __post_init__(self) -> None:
        for name in (
            "K_direct",
            "K_rp",
            "xy_damping_factor",
            "drone_mass",
            "max_yaw",
            "max_gaz_rise",
            "max_rp",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"SpringParams.{name} must be a positive number, got {value}")
        if not (math.isfinite(self.max_gaz_drop) and self.max_gaz_drop < 0):
            raise ValueError(f"SpringParams.max_gaz_drop must be negative, got {self.max_gaz_drop}")

    @property
    def c_rp(self) -> float:
        return self.xy_damping_factor * 2.0 * math.sqrt(self.K_rp * self.drone_mass)

    @property
    def c_direct(self) -> float:
        return 2.0 * math.sqrt(self.K_direct * self.drone_mass)


class DampedSpringController:
    """``compute(dt, observation) -> (roll, pitch, yaw, gaz)``.

    ``observation``: ``error`` (target − drone: dx, dy, dz in the heading frame, m, and
    dyaw, rad), ``velocity`` (drone velocity in the heading frame, m/s, and yaw rate) and
    optionally ``target_velocity`` (the target's own velocity, same frame).
    """

    def __init__(self, params: SpringParams | None = None) -> None:
        self.params = params or SpringParams()

    def reset(self) -> None:
        """Stateless: nothing to forget between landings."""

    def compute(self, dt: float, observation: dict) -> np.ndarray:
        p = self.params
        error = np.asarray(observation["error"], dtype=np.float64)
        velocity = np.asarray(observation["velocity"], dtype=np.float64)
        target_velocity = np.asarray(
            observation.get("target_velocity", np.zeros(4)), dtype=np.float64
        )
        relative = target_velocity - velocity
        # Heading frame: x forward, y left; the commands lean the drone along those axes.
        pitch = p.K_rp * error[0] + p.c_rp * relative[0]
        roll = p.K_rp * error[1] + p.c_rp * relative[1]
        gaz = p.K_direct * error[2] + p.c_direct * relative[2]
        yaw = p.K_direct * error[3] + p.c_direct * relative[3]
        if abs(error[0]) < p.deadband_xy:
            pitch = 0.0
        if abs(error[1]) < p.deadband_xy:
            roll = 0.0
        if abs(error[2]) < p.deadband_z:
            gaz = 0.0
        if abs(error[3]) < p.deadband_yaw:
            yaw = 0.0
        return np.array(
            [
                np.clip(roll, -p.max_rp, p.max_rp),
                np.clip(pitch, -p.max_rp, p.max_rp),
                np.clip(yaw, -p.max_yaw, p.max_yaw),
                np.clip(gaz, p.max_gaz_drop, p.max_gaz_rise),
            ]
        )
