"""Pinhole cameras on the drone, fixed to its body or on a gimbal, with the QLaB and AR.Drone
profiles."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deckland.sim.geometry import euler_to_matrix

# Columns: the camera's x (right), y (down) and z (out of the lens) axes in the body frame.
_MOUNTS = {
    "bottom": np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]).T,
    "front": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]).T,
}


@dataclass(frozen=True)
class CameraConfig:
    """A camera: resolution, field of view, mounting and rendering quality."""

    width: int = 84
    """Image width in pixels."""
    height: int = 84
    """Image height in pixels."""
    hfov_deg: float = 81.0
    """Horizontal field of view in degrees."""
    vfov_deg: float | None = None
    """Vertical field of view in degrees; None means square pixels."""
    mount: str = "bottom"
    """``bottom`` (looking down, image top = forward) or ``front`` (looking forward)."""
    grey: bool = True
    """Grey images (one channel) or BGR colour."""
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Lens position in the body frame, m."""
    supersample: int = 2
    """Render at this many times the resolution, then area-average down (anti-aliasing)."""
    gimbal: bool = False
    """On a two-axis gimbal that holds the camera level in roll and pitch, so that it turns
    with the body's yaw alone (a drone made to land at sea carries one: holding its place in
    a wind tilts the drone into it, and a fixed camera's view with it). False: fixed to the
    body, as the thesis's AR.Drone's."""
    mip_filter: str = "trilinear"
    """``trilinear``: blend the two mip levels around each pixel's footprint (smooth as the
    height changes); ``nearest``: the single nearest level, bilinear within it — still a
    filtered down-sample, one warp instead of two per plane (the benchmark camera's
    choice: it frames once per 4 s macro-step, where level changes cannot be seen)."""

    def __post_init__(self) -> None:
        if self.mount not in _MOUNTS:
            raise ValueError(f"unknown camera mount {self.mount!r}; valid: {', '.join(_MOUNTS)}")
        if self.width < 8 or self.height < 8:
            raise ValueError(f"camera resolution {self.width}x{self.height} is below 8x8")
        if not 1.0 < self.hfov_deg < 170.0:
            raise ValueError(f"camera hfov_deg={self.hfov_deg} must lie in (1, 170) degrees")
        if self.supersample < 1:
            raise ValueError(f"camera supersample={self.supersample} must be >= 1")
        if self.mip_filter not in ("trilinear", "nearest"):
            raise ValueError(f"camera mip_filter={self.mip_filter!r}; valid: trilinear, nearest")

    @property
    def fx(self) -> float:
        return (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)

    @property
    def fy(self) -> float:
        if self.vfov_deg is None:
            return self.fx
        return (self.height / 2) / math.tan(math.radians(self.vfov_deg) / 2)

    def intrinsics(self, scale: float = 1.0) -> np.ndarray:
        """The 3×3 matrix K (pixel centres at integer coordinates) at ``scale`` × resolution."""
        return np.array(
            [
                [self.fx * scale, 0.0, (self.width * scale - 1) / 2],
                [0.0, self.fy * scale, (self.height * scale - 1) / 2],
                [0.0, 0.0, 1.0],
            ]
        )

    @property
    def body_to_camera_axes(self) -> np.ndarray:
        """Rotation whose columns are the camera axes in the body frame."""
        return _MOUNTS[self.mount]

    def mount_rotation(self, attitude: np.ndarray) -> np.ndarray:
        """Rotations (..., 3, 3) of what the camera is fixed to, for body attitudes (..., 3)
        (roll, pitch, yaw): the body's, or on a gimbal a frame that turns with its yaw alone."""
        attitude = np.asarray(attitude, dtype=np.float64)
        if self.gimbal:
            attitude = attitude * np.array([0.0, 0.0, 1.0])
        return euler_to_matrix(attitude)

    def rotation(self, attitude: np.ndarray) -> np.ndarray:
        """Camera-to-world rotations (..., 3, 3) for body attitudes (..., 3)."""
        return self.mount_rotation(attitude) @ self.body_to_camera_axes

    def pose(self, position: np.ndarray, attitude: np.ndarray):
        """Camera centres (..., 3) and camera-to-world rotations (..., 3, 3) for bodies at
        ``position`` (..., 3) with ``attitude`` (..., 3: roll, pitch, yaw); the lens sits at
        ``offset`` on the body either way."""
        body = euler_to_matrix(attitude)
        mount = self.mount_rotation(attitude) if self.gimbal else body
        return position + body @ np.asarray(self.offset), mount @ self.body_to_camera_axes


CAMERA_PROFILES: dict[str, dict[str, CameraConfig]] = {
    "qlab": {
        "bottom": CameraConfig(84, 84, 81.0, None, "bottom", supersample=1, mip_filter="nearest"),
        "front": CameraConfig(
            640, 360, 81.0, None, "front", grey=False, offset=(0.2, 0, 0), supersample=1
        ),
    },
    "ardrone": {
        "bottom": CameraConfig(320, 240, 47.5, 36.5, "bottom", grey=False, supersample=1),
        "front": CameraConfig(
            1280, 720, 73.5, 58.5, "front", grey=False, offset=(0.2, 0, 0), supersample=1
        ),
    },
}


def camera_profile(name: str) -> dict[str, CameraConfig]:
    """The bottom and front cameras of profile ``name``, or a ValueError naming the valid ones."""
    if name not in CAMERA_PROFILES:
        raise ValueError(f"unknown camera profile {name!r}; valid: {', '.join(CAMERA_PROFILES)}")
    return CAMERA_PROFILES[name]
