"""Extended Kalman filter over the vessel's pose, fed by the vessel's own odometry.

State ``[x y z φ θ ψ ẋ ẏ ż φ̇ θ̇ ψ̇]`` with a constant-velocity model; measurements are
the odometry's pose (and, when sent, its velocity). Estimates are kept by time stamp, so
that when the marker is lost the pipeline can ask how far the deck has moved since the
instant of its last observation (thesis §4.1.3).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from deckland.sim.geometry import wrap_angle

STATE = 12


@dataclass(frozen=True)
class EKFConfig:
    """Noise model of the filter."""

    acceleration_noise: float = 0.1
    """Spectral density of the unmodelled linear acceleration, m/s² /√Hz."""
    angular_acceleration_noise: float = 0.5
    """Same for the attitude, rad/s² /√Hz."""
    position_noise: float = 0.02
    """Standard deviation of the odometry position, m."""
    attitude_noise: float = 0.005
    """Standard deviation of the odometry attitude, rad."""
    velocity_noise: float = 0.02
    """Standard deviation of the odometry velocity, m/s."""
    history_seconds: float = 60.0
    """How long estimates are kept."""


class DeckEKF:
    """Constant-velocity EKF of the deck pose with a time-stamped history of estimates."""

    def __init__(self, config: EKFConfig | None = None) -> None:
        self.config = config or EKFConfig()
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros(STATE)
        self.P = np.eye(STATE) * 1e3
        self.time: float | None = None
        self._times: list[float] = []
        self._states: list[np.ndarray] = []

    def predict(self, time: float) -> None:
        if self.time is None:
            self.time = time
            return
        dt = time - self.time
        if dt < 0:
            raise ValueError(f"EKF time went backwards: {time} < {self.time}")
        F = np.eye(STATE)
        F[0:6, 6:12] = np.eye(6) * dt
        q = np.array(
            [self.config.acceleration_noise] * 3 + [self.config.angular_acceleration_noise] * 3
        )
        # Discrete white-acceleration noise of a constant-velocity model.
        Q = np.zeros((STATE, STATE))
        for k in range(6):
            s2 = q[k] ** 2
            Q[k, k] = s2 * dt**3 / 3
            Q[k, k + 6] = Q[k + 6, k] = s2 * dt**2 / 2
            Q[k + 6, k + 6] = s2 * dt
        self.x = F @ self.x
        self.x[3:6] = wrap_angle(self.x[3:6])
        self.P = F @ self.P @ F.T + Q
        self.time = time

    def update(
        self,
        time: float,
        position: np.ndarray,
        attitude: np.ndarray,
        velocity: np.ndarray | None = None,
    ) -> None:
        """Fuse one odometry message (the measurement model is linear: H selects states)."""
        first = self.time is None
        self.predict(time)
        c = self.config
        if first:
            self.x[0:3], self.x[3:6] = position, attitude
            if velocity is not None:
                self.x[6:9] = velocity
        z = np.concatenate([position, attitude] + ([velocity] if velocity is not None else []))
        m = len(z)
        H = np.zeros((m, STATE))
        H[0:6, 0:6] = np.eye(6)
        if velocity is not None:
            H[6:9, 6:9] = np.eye(3)
        R = np.diag(
            [c.position_noise**2] * 3
            + [c.attitude_noise**2] * 3
            + ([c.velocity_noise**2] * 3 if velocity is not None else [])
        )
        innovation = z - H @ self.x
        innovation[3:6] = wrap_angle(innovation[3:6])
        S = H @ self.P @ H.T + R
        K = np.linalg.solve(S, H @ self.P).T
        self.x = self.x + K @ innovation
        self.x[3:6] = wrap_angle(self.x[3:6])
        # Joseph form: keeps P symmetric positive definite despite rounding.
        I_KH = np.eye(STATE) - K @ H
        self.P = I_KH @ self.P @ I_KH.T + K @ R @ K.T
        self._store(time)

    def _store(self, time: float) -> None:
        self._times.append(time)
        self._states.append(self.x.copy())
        horizon = time - self.config.history_seconds
        while self._times and self._times[0] < horizon:
            self._times.pop(0)
            self._states.pop(0)

    def estimate_at(self, time: float) -> np.ndarray:
        """The stored estimate nearest in time before or at ``time`` (extrapolated if newer)."""
        if not self._times:
            raise ValueError("the EKF has no estimates yet; feed it vessel odometry first")
        k = bisect.bisect_right(self._times, time) - 1
        if k < 0:
            return self._states[0].copy()
        state = self._states[k].copy()
        dt = time - self._times[k]
        state[0:6] += state[6:12] * dt
        return state

    def motion_since(self, time: float, now: float) -> np.ndarray:
        """How far the deck moved (m) between ``time`` and ``now``, by the estimates."""
        return self.estimate_at(now)[0:3] - self.estimate_at(time)[0:3]
