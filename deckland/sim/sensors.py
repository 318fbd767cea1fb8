"""What a real drone and vessel can measure: noisy readings, never the ground truth itself.

The classic pipeline sees only these (and its camera images): the drone's velocity,
attitude and height over what is below it, and the vessel's own odometry message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deckland.sim.geometry import matrix_to_euler


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the simulated sensors."""

    velocity: float = 0.03
    """Drone velocity (optical-flow odometry), m/s."""
    attitude: float = 0.005
    """Drone roll/pitch/yaw (IMU + magnetometer), rad."""
    altitude: float = 0.02
    """Height over the surface below (ultrasound), m."""
    vessel_position: float = 0.02
    """Vessel odometry position, m."""
    vessel_attitude: float = 0.005
    """Vessel odometry attitude, rad."""
    vessel_velocity: float = 0.02
    """Vessel odometry velocity, m/s."""


@dataclass
class DroneReadings:
    """The drone's own sensors at one instant."""

    time: float
    velocity_heading: np.ndarray
    """(vx, vy, vz) in the heading frame (yaw-rotated world), m/s."""
    attitude: np.ndarray
    """(roll, pitch, yaw), rad."""
    altitude: float
    """Height of the body over the surface below it (deck, ground or water), m."""


@dataclass
class VesselOdometry:
    """The one message the vessel may send: its own pose and velocity, with noise."""

    time: float
    position: np.ndarray
    """Pad centre in the shared local frame, m."""
    attitude: np.ndarray
    """Deck roll, pitch, yaw, rad."""
    velocity: np.ndarray
    """Pad centre velocity, m/s."""


class Sensors:
    """Noisy readings of world ``i``, drawn from their own generator."""

    def __init__(self, world, i: int = 0, noise: SensorNoise | None = None, seed: int = 0):
        self.world = world
        self.i = i
        self.noise = noise or SensorNoise()
        self.rng = np.random.default_rng(seed)

    def drone(self) -> DroneReadings:
        w, i, n = self.world, self.i, self.noise
        attitude = w.uav_attitude[i]
        yaw = attitude[2]
        c, s = np.cos(yaw), np.sin(yaw)
        v = w.vehicles.velocity[i]
        heading = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
        surface = w.floor_height()[i]
        return DroneReadings(
            time=float(w.time[i]),
            velocity_heading=heading + self.rng.normal(0, n.velocity, 3),
            attitude=attitude + self.rng.normal(0, n.attitude, 3),
            altitude=float(w.uav_position[i, 2] - surface + self.rng.normal(0, n.altitude)),
        )

    def vessel(self) -> VesselOdometry:
        w, i, n = self.world, self.i, self.noise
        position, rotation = w.pad_pose(np.array([i]))
        rpy = matrix_to_euler(rotation[0])
        velocity = w.platform.velocity(w.time[i : i + 1], np.array([i]))[0]
        return VesselOdometry(
            time=float(w.time[i]),
            position=position[0] + self.rng.normal(0, n.vessel_position, 3),
            attitude=rpy + self.rng.normal(0, n.vessel_attitude, 3),
            velocity=velocity + self.rng.normal(0, n.vessel_velocity, 3),
        )
