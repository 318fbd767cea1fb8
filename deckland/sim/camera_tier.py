"""The camera tier: a real camera's faults applied to the renderer's clean frames.

Off by default (``WorldConfig(camera_tier=None)``): frames are exactly the renderer's.
On (``camera_tier="real"`` or a :class:`CameraTier`), each frame goes through the path a
real camera's light takes, in this order:

1. the stream's resolution: frames wider than ``stream_width`` are area-averaged down to
   it (the AR.Drone 2 streams its 1280 × 720 front sensor as 640 × 360 H.264); frames
   narrower than ``small_frame_stream_width`` (the QLaB cameras' 84 × 84) are an agent's
   downsample of a real stream that wide, so the effects below act as they would on the
   stream and then through its downsample: the optics' blur in stream pixels, the noise
   averaged over the stream pixels each frame pixel covers, and no JPEG (its 8-pixel
   blocks are about two frame pixels, and the averaging smooths their edges away);
2. motion blur: the frame averaged over ``exposure_time`` while the camera turns at the
   drone's body rates and moves at its velocity (the rotation exactly, as a homography;
   the translation as the image centre's flow at its depth);
3. optics: a Gaussian point-spread function of ``defocus_sigma`` stream pixels (the
   lens's and the codec's softness);
4. exposure: the signal times the episode's exposure;
5. sensor noise: read noise plus shot noise, whose variance grows with the signal, both
   amplified by the gain (the same brightness from fewer photons), then saturation and
   8-bit quantisation;
6. compression: JPEG at ``jpeg_quality`` (the stand-in for H.264's blocks and ringing);
7. the stream resized back to the camera's resolution, so the frame's size and the
   camera's intrinsics stay as they were.

Sun glint on water is a scene effect (the sun's specular reflection on the waves), so
the renderer draws it (``deckland.sim.render.Glint``) under the deck and the hull; the
tier gives each episode its sun. Each episode also draws its exposure and gain (an
auto-exposure that misjudges the scene) and the sun's elevation and azimuth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from deckland import checks
from deckland.sim.camera import CameraConfig
from deckland.sim.render import Glint

MAX_BLUR_SAMPLES = 16
"""Sub-frames averaged for motion blur at most (one per pixel of smear up to this)."""


@dataclass(frozen=True)
class CameraTier:
    """Parameters of the real-camera model; the defaults are calibrated on the AR.Drone
    2's front camera against thesis table 4.1 (see docs: simulator, camera tier)."""

    stream_width: int | None = 640
    """Frames wider than this many pixels pass through a stream this wide (same aspect);
    None: at the camera's own resolution."""
    small_frame_stream_width: int | None = 320
    """A frame narrower than this many pixels stands for an agent's downsample of a stream
    this wide, whose pixels are one sensor pixel each (the AR.Drone 2's bottom camera
    streams 320 × 240); None: small frames are treated as streams of their own."""
    exposure_time: float = 0.01
    """Shutter time in s: how long the motion smears each frame."""
    defocus_sigma: float = 0.72
    """Gaussian blur of the optics (and codec softness), in stream pixels."""
    exposure: float = 1.0
    """Brightness relative to the rendered frame (1: as rendered)."""
    exposure_jitter: float = 0.3
    """Standard deviation of each episode's exposure error, in stops (log2)."""
    gain: float = 2.0
    """Sensor gain: the brightness made from ``gain`` times fewer photons, so the shot
    noise's variance and the read noise's standard deviation grow with it."""
    gain_jitter: float = 0.5
    """Standard deviation of each episode's gain change, in stops (log2)."""
    read_noise: float = 0.25
    """Read noise of one sensor pixel at gain 1, in grey levels (standard deviation)."""
    electrons_per_level: float = 20.0
    """Photo-electrons per grey level at gain 1 (shot noise: variance = signal × gain /
    this, in grey levels², per sensor pixel)."""
    jpeg_quality: int | None = 50
    """JPEG quality of the stream (1–100); None: no compression."""
    glint_strength: float = 1.0
    """Peak sun glint on water, as a fraction of full white; 0: no glint."""
    glint_slope: float = 0.2
    """RMS slope of the water's facets (Cox & Munk: ≈ 0.2 in a 5 m/s wind)."""
    sun_elevation_deg: tuple[float, float] = (30.0, 75.0)
    """Each episode's sun elevation is drawn uniformly in this range (degrees)."""

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in ("stream_width", "small_frame_stream_width"):
            if getattr(self, name) is not None:
                put(name, checks.integer(f"CameraTier.{name}", getattr(self, name), 8))
        for name, above in (
            ("exposure", 0.0),
            ("gain", 0.0),
            ("electrons_per_level", 0.0),
            ("glint_slope", 0.0),
        ):
            put(name, checks.number(f"CameraTier.{name}", getattr(self, name), above=above))
        for name in (
            "exposure_time",
            "defocus_sigma",
            "exposure_jitter",
            "gain_jitter",
            "read_noise",
            "glint_strength",
        ):
            put(name, checks.number(f"CameraTier.{name}", getattr(self, name), minimum=0.0))
        if self.jpeg_quality is not None:
            quality = checks.integer("CameraTier.jpeg_quality", self.jpeg_quality, 1)
            if quality > 100:
                raise ValueError(f"CameraTier.jpeg_quality must be <= 100, got {quality}")
            put("jpeg_quality", quality)
        elevation = self.sun_elevation_deg
        if not isinstance(elevation, tuple | list) or len(elevation) != 2:
            raise ValueError(
                f"CameraTier.sun_elevation_deg must be a (low, high) pair, got {elevation!r}"
            )
        low, high = (checks.number("CameraTier.sun_elevation_deg", e, above=0.0) for e in elevation)
        if not low <= high <= 90.0:
            raise ValueError(
                f"CameraTier.sun_elevation_deg must have low <= high <= 90, got {elevation!r}"
            )
        put("sun_elevation_deg", (low, high))

    # ------------------------------------------------------------------ episodes

    def episode(self, rng: np.random.Generator) -> TierEpisode:
        """One episode's draws: its exposure, gain and sun."""
        exposure = self.exposure * 2.0 ** float(rng.normal(0.0, 1.0) * self.exposure_jitter)
        gain = self.gain * 2.0 ** float(rng.normal(0.0, 1.0) * self.gain_jitter)
        elevation = math.radians(float(rng.uniform(*self.sun_elevation_deg)))
        azimuth = float(rng.uniform(0.0, 2.0 * math.pi))
        sun = (
            math.cos(elevation) * math.cos(azimuth),
            math.cos(elevation) * math.sin(azimuth),
            math.sin(elevation),
        )
        return TierEpisode(exposure, gain, sun)

    def nominal_episode(self) -> TierEpisode:
        """The episode with no draws: nominal exposure and gain, the sun at the range's
        middle elevation in +x (before any reset)."""
        elevation = math.radians(sum(self.sun_elevation_deg) / 2)
        sun = (math.cos(elevation), 0.0, math.sin(elevation))
        return TierEpisode(self.exposure, self.gain, sun)

    def glint(self, episode: TierEpisode) -> Glint | None:
        """The sun glint the renderer draws on water this episode (None when off)."""
        if self.glint_strength == 0.0:
            return None
        strength = self.glint_strength * episode.exposure
        return Glint(episode.sun, strength, self.glint_slope)

    # ------------------------------------------------------------------ frames

    def stream_size(self, camera: CameraConfig) -> tuple[int, int]:
        """The stream's (width, height) for ``camera``."""
        small = self.small_frame_stream_width
        if small is not None and camera.width < small:
            width = small
        elif self.stream_width is not None and camera.width > self.stream_width:
            width = self.stream_width
        else:
            return camera.width, camera.height
        return width, max(1, round(camera.height * width / camera.width))

    def _processing(self, camera: CameraConfig) -> tuple[tuple[int, int], float, bool]:
        """Where the effects are computed for ``camera``: the (width, height) worked on, the
        stream pixels per worked pixel along a side (a small frame's downsample of its real
        stream; 1 otherwise), and whether the stream's JPEG applies."""
        stream = self.stream_size(camera)
        if stream[0] > camera.width:  # a small frame: worked at its own size
            return (camera.width, camera.height), stream[0] / camera.width, False
        return stream, 1.0, self.jpeg_quality is not None

    def noise_std(self, signal, gain: float, binned: float = 1.0):
        """The sensor noise's standard deviation (grey levels) at ``signal`` grey levels
        (after the exposure), for stream pixels averaging ``binned`` sensor pixels."""
        variance = (self.read_noise * gain) ** 2 + np.maximum(signal, 0) * (
            gain / self.electrons_per_level
        )
        return np.sqrt(variance / binned)

    def apply(
        self,
        image: np.ndarray,
        rng: np.random.Generator,
        episode: TierEpisode,
        camera: CameraConfig,
        motion: Motion | None = None,
    ) -> np.ndarray:
        """The frame the real camera gives for the clean ``image`` of ``camera``."""
        size = (camera.width, camera.height)
        worked, downsample, jpeg = self._processing(camera)
        scale = worked[0] / camera.width
        frame = image
        if worked != size:
            frame = cv2.resize(frame, worked, interpolation=cv2.INTER_AREA)
        frame = frame.astype(np.float32)
        if motion is not None and self.exposure_time > 0:
            frame = motion_blur(frame, camera.intrinsics(scale), motion, self.exposure_time)
        if self.defocus_sigma > 0:
            frame = cv2.GaussianBlur(frame, (0, 0), self.defocus_sigma / downsample)
        signal = frame * np.float32(episode.exposure)
        # Sensor pixels averaged into each worked pixel: a narrower stream bins them, and a
        # small frame averages downsample² stream pixels of one sensor pixel each.
        binned = (camera.width / worked[0]) * (camera.height / worked[1]) * downsample**2
        std = self.noise_std(signal, episode.gain, binned).astype(np.float32)
        signal += std * rng.standard_normal(signal.shape, dtype=np.float32)
        out = (np.clip(signal, 0.0, 255.0) + 0.5).astype(np.uint8)
        if jpeg:
            _, encoded = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
            out = cv2.imdecode(encoded, cv2.IMREAD_UNCHANGED)
        if worked != size:
            out = cv2.resize(out, size, interpolation=cv2.INTER_LINEAR)
        return out


@dataclass(frozen=True)
class TierEpisode:
    """What the tier draws once per episode."""

    exposure: float
    """The exposure this episode (``CameraTier.exposure`` times its error)."""
    gain: float
    """The sensor gain this episode."""
    sun: tuple[float, float, float]
    """Unit vector towards the sun, world frame."""


@dataclass(frozen=True)
class Motion:
    """The camera's motion during the exposure, in the camera frame (x right, y down,
    z out of the lens)."""

    angular_velocity: tuple[float, float, float]
    """rad/s about the camera's axes."""
    velocity: tuple[float, float, float]
    """m/s along the camera's axes."""
    depth: float
    """Distance (m) along the optical axis to the surface seen at the image centre;
    ``inf`` when it looks above the horizon."""


def motion_blur(
    frame: np.ndarray, K: np.ndarray, motion: Motion, exposure_time: float
) -> np.ndarray:
    """``frame`` (float32) averaged over the exposure while the camera moves: sub-frames
    warped by the rotation's homography and the translation's flow, one per pixel of the
    largest smear (at most ``MAX_BLUR_SAMPLES``)."""
    h, w = frame.shape[:2]
    turn = np.asarray(motion.angular_velocity, np.float64) * exposure_time
    depth = motion.depth if math.isfinite(motion.depth) and motion.depth > 0 else math.inf
    vx, vy, _ = np.asarray(motion.velocity, np.float64) * exposure_time
    flow = (K[0, 0] * vx / depth, K[1, 1] * vy / depth)
    # The smear in pixels: turning about x and y sweeps the whole frame, about the optical
    # axis the corners most, and the translation moves the centre by its flow.
    sweep_x = K[0, 0] * abs(turn[1]) + abs(flow[0])
    sweep_y = K[1, 1] * abs(turn[0]) + abs(flow[1])
    smear = math.hypot(sweep_x, sweep_y) + abs(turn[2]) * math.hypot(w, h) / 2
    if smear < 0.5:
        return frame
    samples = min(MAX_BLUR_SAMPLES, math.ceil(smear) + 1)
    K_inv = np.linalg.inv(K)
    total = np.zeros_like(frame)
    for s in np.linspace(-0.5, 0.5, samples):
        rotation, _ = cv2.Rodrigues(turn * s)
        M = K @ rotation @ K_inv
        M = np.array([[1.0, 0.0, flow[0] * s], [0.0, 1.0, flow[1] * s], [0.0, 0.0, 1.0]]) @ M
        total += cv2.warpPerspective(
            frame,
            M,
            (w, h),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REFLECT,
        )
    return total * np.float32(1.0 / samples)


CAMERA_TIERS = {"real": CameraTier()}
"""Named tiers: ``real`` is the calibrated AR.Drone 2 front camera."""


def camera_tier(value) -> CameraTier | None:
    """``value`` as a tier: None or ``"off"`` (no tier), a name of :data:`CAMERA_TIERS`,
    or a :class:`CameraTier`; anything else is a ValueError naming ``camera_tier``."""
    if value is None or value == "off":
        return None
    if isinstance(value, CameraTier):
        return value
    if isinstance(value, str) and value in CAMERA_TIERS:
        return CAMERA_TIERS[value]
    valid = ", ".join(("off", *CAMERA_TIERS))
    raise ValueError(f"camera_tier must be one of {valid} or a CameraTier, got {value!r}")
