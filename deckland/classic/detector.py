"""Marker detection on the drone's own camera images.

``FiducialDetector``: OpenCV's aruco module and ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)``
with the camera's intrinsics, giving the marker's 6-DOF pose. ``PadDetector``: the
"AR-tracker" of the thesis's benchmark for the MBZIRC pad — normalised cross-correlation
template matching over a range of scales (and so, as in the thesis, easily defeated by a
dust-covered pad). ``PadRingDetector``: the pad's ring at the one size a known height
fixes, for the last metres (the hierarchy's touchdown, the AR-tracker's low descent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from deckland import checks
from deckland.sim.camera import CameraConfig
from deckland.sim.markers import (
    APRILTAG_DICTIONARY,
    ARUCO_DICTIONARY,
    MARKER_ID,
    PAD_SIZE,
    mbzirc_pad,
)


@dataclass
class MarkerPose:
    """A detected fiducial: the marker (= deck) frame in the camera frame."""

    rotation: np.ndarray
    """Marker-to-camera rotation (3 × 3)."""
    translation: np.ndarray
    """Marker centre in the camera frame, m."""
    corners: np.ndarray
    """Image corners (4, 2), px."""

    @property
    def distance(self) -> float:
        return float(np.linalg.norm(self.translation))


def _require_camera(camera: CameraConfig | None) -> CameraConfig:
    if camera is None:
        raise ValueError(
            "the detector needs the camera's intrinsics: pass camera=CameraConfig"
            "(...) (e.g. deckland.sim.camera.camera_profile('ardrone')['front'])"
        )
    return camera


class FiducialDetector:
    """Finds marker ``marker_id`` and solves its pose (IPPE for planar squares)."""

    def __init__(
        self,
        camera: CameraConfig | None,
        marker_size: float,
        kind: str = "aruco",
        marker_id: int = MARKER_ID,
    ) -> None:
        self.camera = _require_camera(camera)
        if not (
            isinstance(marker_size, (int, float)) and math.isfinite(marker_size) and marker_size > 0
        ):
            raise ValueError(f"marker_size must be a positive length in m, got {marker_size!r}")
        if kind not in ("aruco", "apriltag"):
            raise ValueError(f"unknown fiducial kind {kind!r}; valid: aruco, apriltag")
        dictionary = cv2.aruco.getPredefinedDictionary(
            ARUCO_DICTIONARY if kind == "aruco" else APRILTAG_DICTIONARY
        )
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self.detector = cv2.aruco.ArucoDetector(dictionary, parameters)
        self.marker_size = float(marker_size)
        self.marker_id = marker_id
        half = self.marker_size / 2
        # The order SOLVEPNP_IPPE_SQUARE expects, matching aruco's corner order.
        self.object_points = np.array(
            [[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], np.float64
        )
        self.K = self.camera.intrinsics()

    def detect(self, image: np.ndarray) -> MarkerPose | None:
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = self.detector.detectMarkers(grey)
        if ids is None:
            return None
        for marker_corners, marker_id in zip(corners, ids.ravel(), strict=True):
            if int(marker_id) != self.marker_id:
                continue
            points = marker_corners.reshape(4, 2).astype(np.float64)
            ok, rvec, tvec = cv2.solvePnP(
                self.object_points, points, self.K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            if not ok:
                return None
            return MarkerPose(cv2.Rodrigues(rvec)[0], tvec.ravel(), points)
        return None


@dataclass
class PadDetection:
    centre: np.ndarray
    """Pad centre in the image, px (x, y)."""
    size: float
    """Apparent side of the pad, px."""
    score: float
    """Normalised cross-correlation of the best match."""


class PadDetector:
    """Template matching of the MBZIRC pad, at sizes from ``min_size`` px to ``max_size``.

    A few pixels across, as from 20 m, the pad is a blob whose cross and ring are gone,
    brighter than dark ground and darker than snow. Each place and scale is scored by
    |normalised cross-correlation with the pad's template| × |difference-of-Gaussians
    contrast at the pad's size| (in units of four standard deviations of that contrast
    over the image): a pad-shaped blob that stands out. The best score above
    ``threshold`` is the detection; its apparent size gives the height, h = f·S / size.
    """

    def __init__(
        self,
        min_size: float = 3.0,
        max_size: float | None = None,
        threshold: float = 0.5,
        scales: int = 20,
    ) -> None:
        self.threshold = threshold
        self.min_size = min_size
        self.max_size = max_size
        self.scales = scales
        # The pad on a darker surround half its size again: a white square on the ground.
        art = mbzirc_pad(256).astype(np.float32)
        self._art = cv2.copyMakeBorder(art, 64, 64, 64, 64, cv2.BORDER_CONSTANT, value=90.0)
        self._cache: dict[tuple[int, int], list[tuple[float, np.ndarray]]] = {}

    def _templates(self, shape) -> list[tuple[float, np.ndarray]]:
        key = shape[:2]
        if key not in self._cache:
            largest = self.max_size or 0.6 * min(shape[:2])
            sizes = np.geomspace(self.min_size, largest, self.scales)
            # Blurred as the renderer's (and a real lens's) filtering blurs a small pad.
            self._cache[key] = [
                (
                    float(size),
                    cv2.GaussianBlur(
                        cv2.resize(
                            self._art,
                            (int(round(size * 1.5)) | 1,) * 2,
                            interpolation=cv2.INTER_AREA,
                        ),
                        (0, 0),
                        0.7,
                    ),
                )
                for size in sizes
            ]
        return self._cache[key]

    def detect(self, image: np.ndarray) -> PadDetection | None:
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        grey = grey.astype(np.float32)
        best = None
        for size, template in self._templates(grey.shape):
            if template.shape[0] > min(grey.shape):
                continue
            ncc = np.abs(cv2.matchTemplate(grey, template, cv2.TM_CCOEFF_NORMED))
            contrast = cv2.GaussianBlur(grey, (0, 0), max(0.5, size / 3.0)) - cv2.GaussianBlur(
                grey, (0, 0), 1.2 * size
            )
            half = (template.shape[0] - 1) // 2
            blob = np.abs(contrast[half : half + ncc.shape[0], half : half + ncc.shape[1]])
            score = ncc * blob / (4.0 * contrast.std() + 1e-6)
            _, value, _, loc = cv2.minMaxLoc(score)
            if best is None or value > best.score:
                best = PadDetection(np.array([loc[0] + half, loc[1] + half], float), size, value)
        if best is None or best.score < self.threshold:
            return None
        return best


ALTIMETER_BAND = 1.12
"""The largest pad size over the altimeter's, as a ratio, that its error and the deck's
tilt explain (the ring detector's default search: ±12 %)."""


class PadRingDetector:
    """The pad's offset from the drone (forward, left; m) in a bottom-camera frame taken
    ``height`` m above the deck, or None when the pad is not in it.

    From 1.5 m the pad is ~50 px of the 84 px frame and its black ring is the feature to
    match: round, so the pad's yaw does not matter, and its size is fixed by the
    altimeter (f·S/h px; ±12 % searched, for the deck's tilt and the altimeter's
    error; ``scales`` widens the search, and a match above that band puts the pad at the
    distance its size gives). The template is the ring with white bands either side, neutral grey
    elsewhere (the cross turns with the pad); normalised cross-correlation over the frame
    padded by half a template, so that a pad half out of view is still found. Offsets
    follow from the pinhole model and the measured height; image up is body forward,
    image left is body left. ``threshold`` and ``threshold_per_metre`` separate the
    best match's score on the pad from its score over bare ground at each height; how
    they were set, and the scores, are in the docs (classic pipeline). The small-blob
    score of the classic ``PadDetector`` does not separate them here: it was made for a
    pad a few pixels wide.
    """

    RING = (0.647, 0.816)
    """Inner and outer diameter of the pad's ring, in pad sides (``mbzirc_pad``)."""

    def __init__(
        self,
        hfov_deg: float = 81.0,
        image_size: int = 84,
        pad_size: float = PAD_SIZE,
        threshold: float = 0.35,
        threshold_per_metre: float = 0.08,
        scales: tuple[float, ...] = (0.88, 1.0, ALTIMETER_BAND),
    ) -> None:
        if not scales or not all(math.isfinite(x) and x > 0 for x in scales):
            raise ValueError(f"PadRingDetector scales={scales!r} must be positive numbers")
        self.scales = tuple(float(x) for x in scales)
        self.f = (image_size / 2) / math.tan(math.radians(hfov_deg) / 2)
        self.centre = (image_size - 1) / 2
        self.pad_size = pad_size
        self.threshold = threshold
        self.threshold_per_metre = threshold_per_metre
        self.score = 0.0
        """The best match of the last call (for diagnostics)."""
        self.altimeter_agrees = True
        """Whether the last call's best match had the size the altimeter gives, within
        its error band: else the altimeter reads past the deck."""
        self._templates: dict[int, list[np.ndarray]] = {}

    def threshold_at(self, height: float) -> float:
        """The match score that means "pad": ``threshold`` at 1.5 m, rising with height
        (a smaller template finds more chance matches in bare ground)."""
        return self.threshold + self.threshold_per_metre * max(0.0, height - 1.5)

    def _ring_templates(self, side: float) -> list[np.ndarray]:
        key = int(round(side * 4))  # quarter-pixel steps of pad size share templates
        if key not in self._templates:
            # Built at the step's own size, not the first caller's, so that a fix depends
            # on its frame and height alone, whatever the detector matched before.
            side = key / 4
            templates = []
            for scale in self.scales:
                size = side * scale
                n = int(math.ceil(size * 0.98)) | 1
                y, x = np.mgrid[0:n, 0:n].astype(np.float32) - (n - 1) / 2
                r = np.hypot(x, y) / size  # in pad sides
                inner, outer = self.RING[0] / 2, self.RING[1] / 2
                t = np.full((n, n), 128.0, np.float32)
                t[(r >= inner - 0.06) & (r < inner)] = 255.0
                t[(r >= outer) & (r < 0.49)] = 255.0
                t[(r >= inner) & (r <= outer)] = 0.0
                templates.append(cv2.GaussianBlur(t, (0, 0), 0.7))
            self._templates[key] = templates
        return self._templates[key]

    def offset(self, frame: np.ndarray, height: float) -> np.ndarray | None:
        side = self.f * self.pad_size / max(height, 0.3)
        grey = frame.astype(np.float32)
        best, where, matched = -1.0, None, 1.0
        for scale, template in zip(self.scales, self._ring_templates(side), strict=True):
            half = template.shape[0] // 2
            padded = cv2.copyMakeBorder(grey, half, half, half, half, cv2.BORDER_REPLICATE)
            ncc = cv2.matchTemplate(padded, template, cv2.TM_CCOEFF_NORMED)
            _, value, _, loc = cv2.minMaxLoc(ncc)
            if value > best:
                best, where, matched = value, loc, scale  # top-left in padded = centre
        self.score = float(best)
        self.altimeter_agrees = matched <= ALTIMETER_BAND
        if where is None or best < self.threshold_at(height):
            return None
        # Within the altimeter's own error band its height stands; a match larger than
        # that means the reading is not the deck's distance (a tilted beam past the deck's
        # edge reads the water below), and the pad's own size in the image gives it.
        distance = height / matched if matched > ALTIMETER_BAND else height
        forward = (self.centre - where[1]) * distance / self.f
        left = (self.centre - where[0]) * distance / self.f
        return np.array([forward, left])


class PadCloseRangeDetector:
    """The pad's offset from the drone (forward, left; m) at close range, where the pad
    overfills the frame and its ring no longer fits in it: the frame itself is the
    template, matched (normalised cross-correlation) inside the pad's own image drawn at
    the size the altimeter gives (``mbzirc_pad``, f·S/h px) with a neutral margin, at
    each of the pad's turns in ``turn_step`` degrees over a quarter turn (the pad looks
    the same every quarter turn). Only positions within ``within`` m of ``near`` (the
    offset last known) are searched, as a frame of one black bar alone fits anywhere
    along it. The match runs at ``1 / reduce`` of the frame's resolution, and once found,
    at the turns either side of the last one only, until a match fails. The frame is
    matched with its centre over the pad, so an offset reaches about half the pad's side.
    Heights under ``MIN_HEIGHT`` are taken as that, as the image drawn grows as 1/h.
    ``threshold``: the score that means "pad"; how it was set is in the docs (classic
    pipeline)."""

    MIN_HEIGHT = 0.15
    """m: the lowest height the pad's image is drawn for."""

    def __init__(
        self,
        hfov_deg: float = 81.0,
        image_size: int = 84,
        pad_size: float = PAD_SIZE,
        threshold: float = 0.5,
        turn_step: float = 6.0,
        reduce: int = 2,
    ) -> None:
        reduce = checks.integer("PadCloseRangeDetector reduce", reduce, minimum=1)
        if image_size % reduce:
            raise ValueError(
                f"PadCloseRangeDetector reduce={reduce!r} must divide image_size={image_size!r}"
            )
        if not 0.0 < turn_step <= 45.0:
            raise ValueError(
                f"PadCloseRangeDetector turn_step={turn_step!r} must be in (0, 45] degrees, e.g. 6"
            )
        if not -1.0 <= threshold <= 1.0:
            raise ValueError(
                f"PadCloseRangeDetector threshold={threshold!r} is a correlation score in"
                " [-1, 1]: give e.g. 0.5"
            )
        self.side = image_size // reduce
        self.f = (image_size / 2) / math.tan(math.radians(hfov_deg) / 2) / reduce
        self.centre = (self.side - 1) / 2
        self.pad_size = pad_size
        self.threshold = threshold
        self.turn_step = turn_step
        self.turns = np.arange(0.0, 90.0, turn_step)
        self._canvases: dict[tuple[int, float], np.ndarray] = {}
        self._pads: dict[int, np.ndarray] = {}
        self.reset()

    @classmethod
    def like(cls, ring: PadRingDetector, **options) -> PadCloseRangeDetector:
        """A detector for the camera and pad of ring detector ``ring``."""
        image_size = int(round(2 * ring.centre + 1))
        hfov = 2 * math.degrees(math.atan((image_size / 2) / ring.f))
        return cls(hfov_deg=hfov, image_size=image_size, pad_size=ring.pad_size, **options)

    def reset(self) -> None:
        self.turn: float | None = None
        """The pad's turn in the image at the last match (degrees, mod 90)."""
        self.score = 0.0
        """The best match of the last call (for diagnostics)."""

    def _canvas(self, side: int, turn: float) -> np.ndarray:
        key = (side, round(turn, 3))
        if key not in self._canvases:
            if len(self._canvases) > 256:  # bounded: each height and turn makes a canvas
                self._canvases.clear()
                self._pads.clear()
            if side not in self._pads:
                self._pads[side] = mbzirc_pad(side)
            margin = self.side // 2 + 1
            size = side + 2 * margin
            canvas = np.full((size, size), 128.0, np.float32)
            canvas[margin : margin + side, margin : margin + side] = self._pads[side]
            centre = (size - 1) / 2
            turned = cv2.getRotationMatrix2D((centre, centre), turn, 1.0)
            self._canvases[key] = cv2.warpAffine(
                canvas, turned, (size, size), flags=cv2.INTER_LINEAR, borderValue=128.0
            )
        return self._canvases[key]

    def offset(
        self, frame: np.ndarray, height: float, near: np.ndarray, within: float = 0.3
    ) -> np.ndarray | None:
        """The offset in ``frame``, taken ``height`` m over the deck, within ``within`` m
        of ``near`` (forward, left) on both axes, or None where no match there is good."""
        small = cv2.resize(
            frame.astype(np.float32), (self.side, self.side), interpolation=cv2.INTER_AREA
        )
        height = max(float(height), self.MIN_HEIGHT)
        side = int(round(self.f * self.pad_size / height))
        if self.turn is None:
            turns = self.turns
        else:
            turns = self.turn + np.array([-1.0, -0.5, 0.0, 0.5, 1.0]) * self.turn_step
        # Every turn's canvas has one size, so the matches' places have one set of offsets:
        # a top-left (u, v) puts the pad's centre at (c - u, c - v) in the frame.
        size = side + 2 * (self.side // 2 + 1)
        offsets = (self.centre - (size - 1) / 2 + np.arange(size - self.side + 1)) * (
            height / self.f
        )
        rows = np.abs(offsets - near[0]) <= within
        columns = np.abs(offsets - near[1]) <= within
        if not rows.any() or not columns.any():
            self.score, self.turn = -2.0, None
            return None
        outside = ~(rows[:, None] & columns[None, :])
        best, where, best_turn = -2.0, None, None
        for turn in turns % 90.0:
            ncc = cv2.matchTemplate(self._canvas(side, float(turn)), small, cv2.TM_CCOEFF_NORMED)
            ncc[outside] = -2.0
            _, value, _, (u, v) = cv2.minMaxLoc(ncc)
            if value > best:
                best, where, best_turn = value, (offsets[v], offsets[u]), float(turn)
        self.score = float(best)
        if where is None or best < self.threshold:
            self.turn = None  # the pad may have turned on: search every turn again
            return None
        self.turn = best_turn
        return np.array(where)
