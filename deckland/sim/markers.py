"""Landing markers drawn on the deck: the MBZIRC pad, its corrupted version, ArUco/AprilTag."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np

from deckland.sim.textures import mip_levels, spectral_noise

PAD_SIZE = 1.485
"""Side S of the MBZIRC-style pad in m (QLaB)."""
FIDUCIAL_SIZE = 0.30
"""Side of the ArUco marker of the classic pipeline in m (thesis §4.2)."""
MARKERS = ("mbzirc", "mbzirc-corrupted", "aruco", "apriltag")
ARUCO_DICTIONARY = cv2.aruco.DICT_4X4_50
APRILTAG_DICTIONARY = cv2.aruco.DICT_APRILTAG_36h11
MARKER_ID = 0


def mbzirc_pad(pixels: int) -> np.ndarray:
    """The pad, grey uint8 ``pixels`` square: white square, black ring, black 45° cross."""
    scale = 4  # draw large, then area-average: anti-aliased edges
    n = pixels * scale
    img = np.full((n, n), 255, np.uint8)
    c = n / 2
    s = n  # the image spans exactly the side S
    outer, inner = 0.816 * s / 2, 0.647 * s / 2
    y, x = np.mgrid[0:n, 0:n].astype(np.float32) + 0.5
    r = np.hypot(x - c, y - c)
    img[(r <= outer) & (r >= inner)] = 0
    half_len, half_w = 0.544 * s / 2, 0.091 * s / 2
    for angle in (math.pi / 4, -math.pi / 4):
        u = (x - c) * math.cos(angle) + (y - c) * math.sin(angle)
        v = -(x - c) * math.sin(angle) + (y - c) * math.cos(angle)
        img[(np.abs(u) <= half_len) & (np.abs(v) <= half_w)] = 0
    return cv2.resize(img, (pixels, pixels), interpolation=cv2.INTER_AREA)


def corrupt(pad: np.ndarray, seed: int = 3) -> np.ndarray:
    """Cover the pad with a semi-transparent dust-like layer (thesis fig. 5.7-i)."""
    rng = np.random.default_rng(seed)
    n = pad.shape[0]
    density = spectral_noise(rng, n, slope=2.5, kmin=2)
    alpha = np.clip(0.45 + 0.25 * density, 0.15, 0.85)
    speckle = rng.random((n, n)) < 0.05
    dust_level = 150 + 30 * spectral_noise(rng, n, slope=1.5, kmin=8)
    dusty = pad * (1 - alpha) + dust_level * alpha
    dusty[speckle] = dust_level[speckle] * 0.8
    return np.clip(dusty, 0, 255).astype(np.uint8)


def fiducial(kind: str, pixels: int) -> np.ndarray:
    """An ArUco (4×4) or AprilTag (36h11) marker, id 0, border included, ``pixels`` square."""
    dictionary = cv2.aruco.getPredefinedDictionary(
        ARUCO_DICTIONARY if kind == "aruco" else APRILTAG_DICTIONARY
    )
    return cv2.aruco.generateImageMarker(dictionary, MARKER_ID, pixels, borderBits=1)


LOOK_CACHE = 64
"""Plates with their own shadow and wear kept at once (one per recent episode)."""
DUST_GREY = 150.0
"""The grey level that dust and scuffs pull the plate towards."""
SHADOW_PENUMBRA = 0.05
"""m: the width of a shadow's soft edge on the plate."""


@dataclass
class DeckTexture:
    """The deck plate's top face: grey plate with the marker in the middle."""

    image: np.ndarray
    """Grey uint8 image; x of the deck along columns, y (left) along rows upward."""
    size: tuple[float, float]
    """Deck plate length (x) and width (y) in m."""
    marker: str
    marker_size: float
    _pyramids: dict = field(default_factory=dict, repr=False)
    _looks: dict = field(default_factory=dict, repr=False)

    @property
    def metres_per_texel(self) -> float:
        return self.size[0] / self.image.shape[1]

    def pyramid(self) -> list[np.ndarray]:
        """BGRA mip levels, opaque over the plate.

        Warped with a transparent border, the alpha channel becomes the plate's coverage
        of each pixel, blended across levels exactly like the colour. (Four channels also
        warp more than twice as fast as grey + alpha in OpenCV.)
        """
        if not self._pyramids:
            self._pyramids[0] = mip_levels(cv2.cvtColor(self.image, cv2.COLOR_GRAY2BGRA))
        return self._pyramids[0]

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_pyramids"] = {}
        state["_looks"] = {}
        return state

    def look(self, shadow: float, angle: float, edge: float, wear: float, seed: int):
        """This plate with a cast shadow and wear, as an episode sees it (cached).

        ``shadow``: the share of light taken away beyond a soft straight edge, whose normal
        points along ``angle`` (rad, deck frame) at ``edge`` m from the centre; ``wear``
        (0-1): dust blotches and scuffs, drawn from ``seed``, that pull the plate's greys
        towards a dusty mid-grey, lowering the marker's contrast where they lie."""
        key = (round(shadow, 4), round(angle, 4), round(edge, 4), round(wear, 4), int(seed))
        if key not in self._looks:
            if len(self._looks) >= LOOK_CACHE:
                self._looks.pop(next(iter(self._looks)))  # the oldest episode's look
            self._looks[key] = self._draw_look(shadow, angle, edge, wear, int(seed))
        return self._looks[key]

    def _draw_look(self, shadow, angle, edge, wear, seed) -> DeckTexture:
        image = self.image.astype(np.float32)
        rows, cols = image.shape
        texel = self.metres_per_texel
        x = (np.arange(cols) + 0.5) * texel - self.size[0] / 2
        y = self.size[1] / 2 - (np.arange(rows) + 0.5) * texel  # rows run along -y
        if wear > 0:
            rng = np.random.default_rng(seed)
            dust = spectral_noise(rng, max(rows, cols), slope=2.5, kmin=2)[:rows, :cols]
            # The worst-worn share of the plate (a quarter at full wear) takes the dust.
            cover = np.clip((dust - np.quantile(dust, 1 - 0.25 * wear)) / 0.5 + 0.5, 0, 1)
            scuffs = np.zeros_like(image)
            for _ in range(int(12 * wear)):
                a, b = rng.uniform(0, [cols, rows]), rng.uniform(-60, 60, 2)
                thickness = int(rng.integers(1, 3))
                ends = (tuple(np.int32(a)), tuple(np.int32(a + b)))
                cv2.line(scuffs, *ends, 1.0, thickness, cv2.LINE_AA)
            cover = np.maximum(cover, 0.7 * scuffs)
            strength = 0.7 * min(wear, 1.0) * cover
            image = image * (1 - strength) + DUST_GREY * strength
        if shadow > 0:
            along = x[None, :] * math.cos(angle) + y[:, None] * math.sin(angle) - edge
            beyond = np.clip(0.5 + along / SHADOW_PENUMBRA, 0.0, 1.0)
            image = image * (1 - shadow * beyond)
        worn = np.clip(image + 0.5, 0, 255).astype(np.uint8)
        return DeckTexture(worn, self.size, self.marker, self.marker_size)


def deck_size_for(
    marker: str, marker_size: float, platform_deck: tuple[float, float]
) -> tuple[float, float]:
    """A deck plate at least as large as the platform's and with a margin around the marker."""
    # A fiducial sits on a landing plate of at least a metre, as a real helipad would.
    side = marker_size * 1.1 if marker.startswith("mbzirc") else max(1.0, marker_size * 1.5)
    return (max(platform_deck[0], side), max(platform_deck[1], side))


@lru_cache(maxsize=16)
def deck_texture(
    marker: str, marker_size: float, deck_size: tuple[float, float], pixels: int = 512
) -> DeckTexture:
    """Render the deck plate top with ``marker`` of side ``marker_size`` at its centre.

    The plate's long side is ``pixels`` texels and its short side a multiple of 64, so
    its mip levels halve exactly.
    """
    if marker not in MARKERS:
        raise ValueError(f"unknown marker {marker!r}; valid markers: {', '.join(MARKERS)}")
    if not marker_size > 0:
        raise ValueError(f"marker_size must be > 0 m, got {marker_size}")
    metres_per_texel = max(deck_size) / pixels
    w = max(64, 64 * round(deck_size[0] / metres_per_texel / 64))
    h = max(64, 64 * round(deck_size[1] / metres_per_texel / 64))
    deck_size = (w * metres_per_texel, h * metres_per_texel)
    rng = np.random.default_rng(11)
    plate = 95 + 8 * spectral_noise(rng, max(w, h), slope=2.0, kmin=4)[:h, :w]
    m = int(round(marker_size / metres_per_texel))
    if marker.startswith("mbzirc"):
        art = mbzirc_pad(m)
        if marker == "mbzirc-corrupted":
            art = corrupt(art)
    else:
        # Quiet zone: a white margin of one module around the code, as printed markers have.
        quiet = int(round(m * 0.15))
        art = cv2.copyMakeBorder(
            fiducial(marker, m), quiet, quiet, quiet, quiet, cv2.BORDER_CONSTANT, value=255
        )
    plate = np.clip(plate, 0, 255).astype(np.uint8)
    y0, x0 = (h - art.shape[0]) // 2, (w - art.shape[1]) // 2
    ys0, xs0 = max(0, -y0), max(0, -x0)
    crop = art[ys0 : ys0 + min(h, art.shape[0]), xs0 : xs0 + min(w, art.shape[1])]
    plate[max(0, y0) : max(0, y0) + crop.shape[0], max(0, x0) : max(0, x0) + crop.shape[1]] = crop
    # Image rows run along -y of the deck (row 0 = left edge) so the top view reads naturally.
    return DeckTexture(plate, deck_size, marker, marker_size)
