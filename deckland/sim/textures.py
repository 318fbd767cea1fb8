"""Ground and sea textures: procedural families, user photographs, mosaics, cluttered scenes.

Each procedural texture is generated from ``(family, index)`` alone, as a tileable
colour image of one 10 m tile (the QLaB scale: a 100 m world is 10 × 10 tiles). Within
a family, the index varies brightness, contrast, grain, pattern and orientation, so the
train indices 1–10 and the test indices 11–13 are different grounds of the same kind.

Names and sets of them resolve into textures in ``deckland.sim.texture_sets``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path, PurePosixPath

import cv2
import numpy as np
from PIL import Image, ImageFile

LAND_FAMILIES = ("asphalt", "brick", "grass", "pavement", "sand", "snow", "soil")
FAMILIES = (*LAND_FAMILIES, "water")
TRAIN_INDICES = tuple(range(1, 11))
TEST_INDICES = (11, 12, 13)
WATER_VALIDATION_INDICES = tuple(range(41, 51))
"""Waters that neither training (``water-train``) nor the benchmark's test (``water-test``)
draws: ``water-validation``, to choose marine networks on waters they never saw."""
CLUTTERED_SCENES = ("warehouse", "disaster", "powerplant")
CLUTTERED_BASE_INDEX = 20
"""Scene i of :data:`CLUTTERED_SCENES` lies on family index ``CLUTTERED_BASE_INDEX + i``."""
TILE_METRES = 10.0
TILE_PIXELS = 512
IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}
MIN_PHOTO_PIXELS = 64
"""The fewest pixels on a side of a photograph: from fewer, a 10 m tile has texels over
15 cm wide, and the ground renders as blocks."""


@dataclass
class Texture:
    """A ground image, repeated over the world plane with period ``image.shape × texel``."""

    name: str
    image: np.ndarray
    """BGR uint8 image of one period."""
    metres_per_texel: float
    water: bool = False
    """Water moves: the renderer drifts and blends two layers of it over time."""
    _pyramids: dict = field(default_factory=dict, repr=False)
    _tiled: dict = field(default_factory=dict, repr=False)

    def pyramid(self, grey: bool) -> list[np.ndarray]:
        """Gaussian mip pyramid, level 0 full resolution, each level exactly half the last.

        Levels stop before a side would turn odd, so that level ``L`` texels are exactly
        ``2**L`` level-0 texels and the geometry stays exact at every level.
        """
        if grey not in self._pyramids:
            base = cv2.cvtColor(self.image, cv2.COLOR_BGR2GRAY) if grey else self.image
            self._pyramids[grey] = mip_levels(base)
        return self._pyramids[grey]

    def tile_shifts(self, grey: bool, min_pixels: int = 512) -> np.ndarray:
        """Per level, the shift (x, y in level texels) that centres a view in its tiled image."""
        key = ("shifts", grey)
        if key not in self._tiled:
            rows = []
            for level in self.pyramid(grey):
                period_r, period_c = level.shape[:2]
                reps = max(2, -(-min_pixels // min(period_r, period_c)))
                rows.append(((reps // 2) * period_c, (reps // 2) * period_r))
            self._tiled[key] = np.array(rows, np.float64)
        return self._tiled[key]

    def tiled_level(self, grey: bool, level: int, min_pixels: int = 512) -> np.ndarray:
        """Mip ``level`` repeated to at least two periods and ``min_pixels`` a side.

        Warps that sample inside the image are several times faster than warps that
        wrap around a small one, so the renderer samples these, centred on the view.
        """
        key = (grey, level)
        if key not in self._tiled:
            base = self.pyramid(grey)[level]
            reps = max(2, -(-min_pixels // min(base.shape[:2])))
            tiles = (reps, reps) + (1,) * (base.ndim - 2)
            self._tiled[key] = np.ascontiguousarray(np.tile(base, tiles))
        return self._tiled[key]

    def __getstate__(self):
        # Pyramids are rebuilt on demand; pickles stay small.
        state = self.__dict__.copy()
        state["_pyramids"] = {}
        state["_tiled"] = {}
        return state


# ----------------------------------------------------------------------------- helpers


def _rng(*key) -> np.random.Generator:
    digest = hashlib.sha256(repr(key).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def _normalise(a: np.ndarray) -> np.ndarray:
    a = a - a.mean()
    return a / (a.std() + 1e-9)


def spectral_noise(rng, n, slope=2.0, kmin=1.0, kmax=None, anisotropy=1.0, angle=0.0):
    """Tileable noise with a power-law spectrum |k|^-slope (fBm), optionally stretched.

    ``anisotropy`` > 1 elongates features along ``angle`` (grain, ripples, streaks).
    """
    kx = np.fft.fftfreq(n) * n
    ky = np.fft.rfftfreq(n) * n
    kxx, kyy = np.meshgrid(kx, ky, indexing="ij")
    c, s = math.cos(angle), math.sin(angle)
    along = kxx * c + kyy * s
    across = -kxx * s + kyy * c
    k = np.sqrt((along * anisotropy) ** 2 + across**2)
    amp = np.where(k >= kmin, (k + 1e-9) ** (-slope / 2 - 0.5), 0.0)
    if kmax is not None:
        amp *= np.exp(-((k / kmax) ** 2))
    phase = rng.uniform(0, 2 * np.pi, amp.shape)
    spec = amp * np.exp(1j * phase) * rng.rayleigh(1.0, amp.shape)
    return _normalise(np.fft.irfft2(spec, s=(n, n)).astype(np.float32))


def _wave(n, kx: int, ky: int, warp=None, phase=0.0):
    """Tileable stripes sin(2π(kx·x + ky·y)/n) (integer wave numbers keep the tiling)."""
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    arg = 2 * np.pi * (kx * x + ky * y) / n + phase
    if warp is not None:
        arg = arg + warp
    return np.sin(arg)


def _voronoi_cells(rng, n, count):
    """Tileable Voronoi cell labels of ``count`` random seeds, and the distance to a seed."""
    pad = n // 4
    big = n + 2 * pad
    seeds = rng.uniform(0, n, (count, 2))
    mask = np.ones((big, big), np.uint8)
    labels_of = {}
    for i, (sx, sy) in enumerate(seeds):
        for ox in (-n, 0, n):
            for oy in (-n, 0, n):
                x, y = int(sx + ox + pad), int(sy + oy + pad)
                if 0 <= x < big and 0 <= y < big:
                    mask[y, x] = 0
                    labels_of[(y, x)] = i
    dist, lab = cv2.distanceTransformWithLabels(
        mask, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL
    )
    # distanceTransform labels seeds in scan order; map each back to its seed id.
    ys, xs = np.nonzero(mask == 0)
    lut = np.zeros(lab.max() + 1, np.int32)
    lut[lab[ys, xs]] = [labels_of[(y, x)] for y, x in zip(ys, xs, strict=False)]
    cells = lut[lab][pad : pad + n, pad : pad + n]
    return cells, dist[pad : pad + n, pad : pad + n]


def _edges(cells):
    """Boundary mask between differently labelled cells (wrap-around)."""
    e = (cells != np.roll(cells, 1, 0)) | (cells != np.roll(cells, 1, 1))
    return e.astype(np.float32)


def _colourise(grey: np.ndarray, colour_dark, colour_light) -> np.ndarray:
    """Map a 0–1 field onto a BGR gradient between two colours."""
    g = np.clip(grey, 0, 1)[..., None]
    dark = np.asarray(colour_dark, np.float32)
    light = np.asarray(colour_light, np.float32)
    return dark + (light - dark) * g


def _tint(rng, base, spread=12.0):
    """Vary a colour mostly in brightness, a little in hue, so a family keeps its look."""
    base = np.asarray(base, np.float32) * rng.uniform(1 - spread / 80, 1 + spread / 80)
    return np.clip(base + rng.normal(0, spread / 4, 3), 0, 255)


def _finish(img: np.ndarray, rng, grain: float) -> np.ndarray:
    img = img + rng.normal(0, grain, img.shape[:2])[..., None].astype(np.float32)
    return np.clip(img, 0, 255).astype(np.uint8)


def _wrap_blur(a, sigma):
    """Gaussian blur that treats the image as periodic (OpenCV filters cannot wrap)."""
    pad = int(math.ceil(3 * sigma)) + 1
    widths = ((pad, pad), (pad, pad)) + ((0, 0),) * (a.ndim - 2)
    padded = np.pad(a, widths, mode="wrap")
    return cv2.GaussianBlur(padded, (0, 0), sigma)[pad:-pad, pad:-pad]


def mip_levels(base: np.ndarray) -> list[np.ndarray]:
    """Box-filtered mip levels of ``base``, halving while both sides stay even and >= 8.

    Each level-``L`` texel is the mean of a 2**L block of level-0 texels (centre-aligned,
    mass-preserving, the classic mip-map); a periodic texture stays periodic.
    """
    levels = [np.ascontiguousarray(base)]
    while all(side % 2 == 0 and side >= 8 for side in levels[-1].shape[:2]):
        h, w = levels[-1].shape[:2]
        levels.append(cv2.resize(levels[-1], (w // 2, h // 2), interpolation=cv2.INTER_AREA))
    return levels


def even_size(image: np.ndarray, multiple: int = 64) -> np.ndarray:
    """Resize to sides that are multiples of ``multiple`` (mip-mapping halves them exactly)."""
    h, w = image.shape[:2]
    h2, w2 = (max(multiple, multiple * round(side / multiple)) for side in (h, w))
    if (h2, w2) == (h, w):
        return image
    interp = cv2.INTER_AREA if h2 * w2 < h * w else cv2.INTER_CUBIC
    return cv2.resize(image, (w2, h2), interpolation=interp)


def _rotate90(rng, img):
    """A random quarter turn: the same ground laid in another orientation."""
    return np.ascontiguousarray(np.rot90(img, int(rng.integers(0, 4))))


# ----------------------------------------------------------------------------- families


def _asphalt(rng, n):
    level = rng.uniform(0.2, 0.6)
    grain_size = rng.uniform(0.6, 2.0)
    fine = _wrap_blur(rng.normal(0, 1, (n, n)).astype(np.float32), grain_size)
    fine = _normalise(fine)
    low = spectral_noise(rng, n, slope=3.0, kmin=1, kmax=12)
    field = level + 0.06 * fine + rng.uniform(0.02, 0.08) * low
    # Aggregate stones: sparse bright and dark specks.
    specks = rng.random((n, n))
    density = rng.uniform(0.005, 0.03)
    field += np.where(specks < density, rng.uniform(0.1, 0.3), 0.0)
    field -= np.where(specks > 1 - density, rng.uniform(0.05, 0.15), 0.0)
    # Repair patches: regions of fresher (darker) or faded (lighter) tar.
    patches = spectral_noise(rng, n, slope=4.0, kmin=1, kmax=6) > rng.uniform(0.8, 2.0)
    field += np.where(patches, rng.choice([-0.12, 0.1]), 0.0)
    img = _colourise(field, (0, 0, 0), _tint(rng, (235, 235, 240), 6))
    # Cracks: dark random walks.
    for _ in range(int(rng.integers(0, 12))):
        pts = [rng.uniform(0, n, 2)]
        heading = rng.uniform(0, 2 * np.pi)
        for _ in range(int(rng.integers(10, 60))):
            heading += rng.normal(0, 0.5)
            pts.append(pts[-1] + 4 * np.array([math.cos(heading), math.sin(heading)]))
        cv2.polylines(img, [np.array(pts, np.int32)], False, (20, 20, 22), 1, cv2.LINE_AA)
    if rng.random() < 0.3:  # a worn road marking
        y0 = int(rng.uniform(0, n))
        colour = (200, 200, 205) if rng.random() < 0.5 else (60, 170, 200)
        cv2.rectangle(img, (0, y0), (n, y0 + 6), colour, -1)
        img = img * (1 - 0.3 * (rng.random((n, n, 1)) < 0.3))
    return _rotate90(rng, _finish(img, rng, 3.0))


def _brick(rng, n):
    rows = int(rng.choice([16, 20, 24, 32]))
    cols = int(rng.choice([8, 10, 12, 16]))
    bond = rng.choice(["running", "stack", "basket"])
    mortar = rng.uniform(1.0, 3.5)
    bh, bw = n / rows, n / cols
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    row = np.floor(y / bh)
    shift = (row % 2) * 0.5 * bw if bond == "running" else 0.0
    xs = (x + shift) % n
    col = np.floor(xs / bw)
    if bond == "basket":
        # Pairs of bricks alternate orientation in a checkerboard of squares.
        sq = n / (cols // 2)
        cell = (np.floor(x / sq) + np.floor(y / sq)) % 2
        sub_y = (y % sq) / (sq / 2)
        sub_x = (x % sq) / (sq / 2)
        row = np.where(cell == 0, np.floor(sub_y) + 2 * np.floor(y / sq), np.floor(y / sq) * 7)
        col = np.where(cell == 0, np.floor(x / sq) * 7, np.floor(sub_x) + 2 * np.floor(x / sq))
        fy = np.where(cell == 0, (y % (sq / 2)), y % sq)
        fx = np.where(cell == 0, x % sq, x % (sq / 2))
        dy = np.minimum(fy, np.where(cell == 0, sq / 2, sq) - fy)
        dx = np.minimum(fx, np.where(cell == 0, sq, sq / 2) - fx)
    else:
        dy = np.minimum(y % bh, bh - (y % bh))
        dx = np.minimum(xs % bw, bw - (xs % bw))
    joint = np.clip((np.minimum(dx, dy) - mortar) / 1.0, 0, 1)
    brick_id = (row * 131 + col * 17).astype(np.int64) % 997
    shades = rng.normal(0, rng.uniform(0.04, 0.12), 997)
    base = _tint(rng, rng.choice([(50, 60, 150), (60, 90, 160), (90, 110, 140), (70, 70, 120)]))
    mortar_colour = _tint(rng, (160, 170, 175), 15)
    shade = 1 + shades[brick_id] + 0.05 * spectral_noise(rng, n, slope=2.0, kmin=8)
    brick_img = base * shade[..., None]
    dirt = 0.1 * spectral_noise(rng, n, slope=3.0, kmax=10)[..., None]
    img = brick_img * joint[..., None] + mortar_colour * (1 - joint[..., None])
    img = img * (1 + dirt) * rng.uniform(0.7, 1.2)
    return _rotate90(rng, _finish(img, rng, 4.0))


def _grass(rng, n):
    lush = rng.uniform(0, 1)
    base_dark = _tint(rng, (20 + 20 * (1 - lush), 60 + 30 * lush, 40 + 30 * (1 - lush)), 8)
    base_light = _tint(rng, (60 + 40 * (1 - lush), 150 + 40 * lush, 120 + 50 * (1 - lush)), 10)
    clumps = spectral_noise(rng, n, slope=2.5, kmin=2)
    field = 0.5 + 0.15 * clumps
    img = _colourise(field, base_dark, base_light)
    # Blades: many short strokes around a dominant direction.
    direction = rng.uniform(0, np.pi)
    count = int(rng.uniform(6000, 16000))
    starts = rng.uniform(0, n, (count, 2))
    angles = direction + rng.normal(0, rng.uniform(0.3, 1.2), count)
    length = rng.uniform(2, 7, count)
    ends = starts + np.stack([np.cos(angles), np.sin(angles)], 1) * length[:, None]
    shades = rng.uniform(0.6, 1.4, count)
    lines = np.stack([starts, ends], 1).astype(np.int32)
    for shade_group in range(4):
        sel = (shades * 4).astype(int) % 4 == shade_group
        colour = tuple(float(c) for c in np.clip(base_light * (0.6 + 0.15 * shade_group), 0, 255))
        cv2.polylines(img, list(lines[sel]), False, colour, 1, cv2.LINE_AA)
    if rng.random() < 0.4:  # mowing stripes
        k = int(rng.integers(2, 6))
        stripes = _wave(n, k, 0) if rng.random() < 0.5 else _wave(n, 0, k)
        img *= (1 + 0.12 * np.sign(stripes))[..., None]
    dry = spectral_noise(rng, n, slope=3.5, kmax=8) > rng.uniform(1.0, 2.5)
    img = np.where(dry[..., None], img * 0.5 + np.array([60, 110, 130]) * 0.5, img)
    return _finish(img, rng, 5.0)


def _pavement(rng, n):
    style = rng.choice(["slabs", "cobbles", "hex"])
    if style == "slabs":
        rows = int(rng.choice([8, 10, 16, 20]))
        cols = rows if rng.random() < 0.5 else rows // 2
        y, x = np.mgrid[0:n, 0:n].astype(np.float32)
        bh, bw = n / rows, n / cols
        row = np.floor(y / bh)
        xs = (x + (row % 2) * 0.5 * bw * (rng.random() < 0.5)) % n
        cells = (row * 1000 + np.floor(xs / bw)).astype(np.int64)
        dy = np.minimum(y % bh, bh - (y % bh))
        dx = np.minimum(xs % bw, bw - (xs % bw))
        joint = np.clip(np.minimum(dx, dy) - rng.uniform(0.5, 2.0), 0, 1)
    else:
        count = int(rng.uniform(150, 900)) if style == "cobbles" else int(rng.uniform(80, 300))
        cells, _ = _voronoi_cells(rng, n, count)
        edge = _edges(cells)
        joint = 1 - np.clip(cv2.dilate(edge, np.ones((2, 2), np.uint8)), 0, 1)
        joint = _wrap_blur(joint, 0.7)
    shade = rng.normal(0, rng.uniform(0.03, 0.1), cells.max() + 1)[cells]
    base = _tint(
        rng, rng.choice([(150, 150, 150), (120, 125, 130), (170, 165, 160), (110, 120, 150)]), 15
    )
    stains = 0.12 * spectral_noise(rng, n, slope=3.0, kmax=16)
    grain = 0.05 * spectral_noise(rng, n, slope=0.5, kmin=30)
    img = base * (1 + shade + stains + grain)[..., None]
    joint_colour = base * rng.uniform(0.3, 0.6)
    img = img * joint[..., None] + joint_colour * (1 - joint[..., None])
    return _rotate90(rng, _finish(img * rng.uniform(0.8, 1.15), rng, 3.0))


def _sand(rng, n):
    base = _tint(
        rng, rng.choice([(140, 190, 220), (120, 170, 200), (160, 200, 215), (110, 150, 180)]), 10
    )
    k = int(rng.integers(20, 70))
    angle = rng.uniform(0, np.pi)
    kx, ky = int(round(k * math.cos(angle))), int(round(k * math.sin(angle)))
    warp = 2.5 * spectral_noise(rng, n, slope=3.0, kmax=6)
    ripples = _wave(n, kx, ky, warp) ** 3
    dunes = spectral_noise(rng, n, slope=4.0, kmax=5)
    fine = rng.normal(0, 1, (n, n)).astype(np.float32)
    field = 1 + rng.uniform(0.03, 0.12) * ripples + rng.uniform(0.04, 0.12) * dunes + 0.04 * fine
    img = base * field[..., None]
    if rng.random() < 0.4:  # footprints or tyre marks
        for _ in range(int(rng.integers(10, 60))):
            c = tuple(int(v) for v in rng.uniform(0, n, 2))
            cv2.ellipse(
                img,
                c,
                (4, 8),
                float(rng.uniform(0, 180)),
                0,
                360,
                tuple(float(v) for v in base * 0.8),
                -1,
                cv2.LINE_AA,
            )
    return _finish(img, rng, 4.0)


def _snow(rng, n):
    base = np.array([rng.uniform(215, 245)] * 3, np.float32) + np.array([8, 0, -4])
    drifts = spectral_noise(rng, n, slope=4.0, kmax=rng.uniform(4, 10))
    sastrugi = spectral_noise(
        rng,
        n,
        slope=2.0,
        anisotropy=rng.uniform(2, 6),
        angle=rng.uniform(0, np.pi),
        kmin=4,
        kmax=60,
    )
    field = 1 + rng.uniform(0.02, 0.06) * drifts + rng.uniform(0.01, 0.04) * sastrugi
    img = base * field[..., None]
    # Blue shadows in the hollows.
    hollow = np.clip(-drifts - 0.5, 0, None)[..., None]
    img = img - hollow * np.array([0, 25, 40]) * rng.uniform(0.3, 1.0)
    if rng.random() < 0.5:  # ski or tyre tracks
        for _ in range(int(rng.integers(1, 5))):
            y0, slope = rng.uniform(0, n), rng.uniform(-0.5, 0.5)
            for off in (0, 10):
                pts = np.array([[0, y0 + off], [n, y0 + off + slope * n]], np.int32)
                cv2.polylines(img, [pts], False, (200, 185, 175), 3, cv2.LINE_AA)
    sparkle = rng.random((n, n)) < 0.002
    img[sparkle] = 255
    return _finish(img, rng, 2.0)


def _soil(rng, n):
    base = _tint(rng, rng.choice([(40, 60, 90), (50, 75, 110), (30, 45, 70), (60, 80, 100)]), 10)
    cells, dist = _voronoi_cells(rng, n, int(rng.uniform(300, 1500)))
    clod = rng.normal(0, 0.1, cells.max() + 1)[cells]
    rim = np.clip(dist / 6.0, 0, 1)
    moisture = spectral_noise(rng, n, slope=3.5, kmax=8)
    field = 1 + clod + 0.15 * rim + rng.uniform(0.05, 0.2) * moisture
    if rng.random() < 0.5:  # ploughed furrows
        k = int(rng.integers(15, 50))
        furrow = _wave(n, k, int(rng.integers(-3, 4)), 1.5 * spectral_noise(rng, n, 3.0, kmax=5))
        field *= 1 + 0.25 * furrow
    img = base * field[..., None]
    pebbles = rng.uniform(0, n, (int(rng.integers(50, 400)), 2)).astype(int)
    for px, py in pebbles:
        cv2.circle(
            img,
            (int(px), int(py)),
            int(rng.integers(1, 4)),
            tuple(float(v) for v in np.clip(base * 2.0, 0, 255)),
            -1,
            cv2.LINE_AA,
        )
    return _finish(img * rng.uniform(0.7, 1.3), rng, 4.0)


def _water(rng, n):
    deep = _tint(rng, rng.choice([(70, 45, 20), (80, 60, 30), (60, 60, 40), (90, 75, 50)]), 10)
    shallow = _tint(rng, rng.choice([(150, 120, 60), (140, 130, 90), (160, 150, 120)]), 12)
    wind = rng.uniform(0, np.pi)
    swell = spectral_noise(
        rng, n, slope=3.0, anisotropy=rng.uniform(1.5, 4), angle=wind, kmin=2, kmax=30
    )
    chop = spectral_noise(rng, n, slope=1.5, anisotropy=1.5, angle=wind + 0.4, kmin=10, kmax=120)
    height = swell + rng.uniform(0.2, 0.6) * chop
    # Shade by the wave slope facing the light, as a photograph of the sea would show.
    gy, gx = np.gradient(height)
    light = rng.uniform(0, 2 * np.pi)
    shading = _normalise(gx * math.cos(light) + gy * math.sin(light))
    field = 0.5 + 0.12 * height + rng.uniform(0.08, 0.2) * shading
    img = _colourise(field, deep, shallow)
    # Foam on the crests, streaked along the wind.
    foam_noise = spectral_noise(rng, n, slope=2.0, anisotropy=3, angle=wind, kmin=6)
    foam = np.clip((height + 0.5 * foam_noise - rng.uniform(1.8, 3.0)) * 2, 0, 1)[..., None]
    img = img * (1 - foam) + np.array([235, 235, 230]) * foam
    # Sun glint: sparse very bright points on the steepest facets.
    glint = (shading > rng.uniform(2.2, 3.2)) & (rng.random((n, n)) < 0.5)
    img[glint] = 250
    return _finish(img, rng, 2.0)


GENERATORS = {
    "asphalt": _asphalt,
    "brick": _brick,
    "grass": _grass,
    "pavement": _pavement,
    "sand": _sand,
    "snow": _snow,
    "soil": _soil,
    "water": _water,
}


@lru_cache(maxsize=256)  # the wide grounds' training and validation tiles, and the tests'
def procedural(family: str, index: int, pixels: int = TILE_PIXELS) -> Texture:
    """The procedural texture ``family``-``index`` (cached)."""
    if family not in GENERATORS:
        raise ValueError(
            f"unknown texture family {family!r}; valid families: {', '.join(FAMILIES)}"
        )
    if index < 1:
        raise ValueError(f"texture index must be >= 1, got {index}")
    image = GENERATORS[family](_rng("texture", family, index), pixels)
    return Texture(f"{family}-{index}", image, TILE_METRES / pixels, water=family == "water")


# ----------------------------------------------------------------------------- composites


@lru_cache(maxsize=8)
def mosaic(k: int = 1, pixels: int = 256) -> Texture:
    """5 × 5 patches of 10 m, drawn with replacement from the 21 land test textures."""
    rng = _rng("mosaic", k)
    names = [(f, i) for f in LAND_FAMILIES for i in TEST_INDICES]
    picks = rng.choice(len(names), 25)
    tiles = [
        cv2.resize(procedural(*names[p]).image, (pixels, pixels), interpolation=cv2.INTER_AREA)
        for p in picks
    ]
    rows = [np.concatenate(tiles[r * 5 : (r + 1) * 5], axis=1) for r in range(5)]
    # The texture's corner lies at the world origin, under the pad: unshifted, the pad
    # always sat where four patches meet. Shift the seams so it lies 2-8 m into a patch.
    shift = rng.integers(pixels // 5, 4 * pixels // 5, 2)
    image = np.roll(np.concatenate(rows, axis=0), tuple(int(v) for v in shift), axis=(0, 1))
    return Texture(f"mosaic-{k}", image, TILE_METRES / pixels)


def _white_lookalike(rng, img, centre, size):
    """Shapes that resemble parts of the landing pad: white squares, rings, crosses."""
    kind = rng.integers(0, 4)
    c = tuple(int(v) for v in centre)
    s = int(size)
    if kind == 0:
        cv2.rectangle(img, (c[0] - s, c[1] - s), (c[0] + s, c[1] + s), (235, 235, 235), -1)
    elif kind == 1:
        cv2.circle(img, c, s, (240, 240, 240), max(2, s // 5), cv2.LINE_AA)
    elif kind == 2:
        cv2.rectangle(img, (c[0] - s, c[1] - s), (c[0] + s, c[1] + s), (230, 230, 230), -1)
        cv2.line(img, (c[0] - s, c[1] - s), (c[0] + s, c[1] + s), (20, 20, 20), max(2, s // 6))
    else:
        cv2.circle(img, c, s, (235, 235, 235), -1, cv2.LINE_AA)
        cv2.circle(img, c, s // 2, (30, 30, 30), max(2, s // 8), cv2.LINE_AA)


@lru_cache(maxsize=8)
def cluttered(scene: str, pixels: int = 1280) -> Texture:
    """A 50 m scene standing in for the thesis's warehouse, disaster site or power plant.

    Objects are drawn with their cast shadows (sun from one side) on a base ground, with
    white look-alike shapes that a marker detector can be fooled by.
    """
    if scene not in CLUTTERED_SCENES:
        raise ValueError(f"unknown cluttered scene {scene!r}; valid: {', '.join(CLUTTERED_SCENES)}")
    rng = _rng("cluttered", scene)
    metres = 50.0
    ppm = pixels / metres
    base_family = {"warehouse": "pavement", "disaster": "soil", "powerplant": "asphalt"}[scene]
    tile = procedural(base_family, CLUTTERED_BASE_INDEX + CLUTTERED_SCENES.index(scene)).image
    reps = int(math.ceil(metres / TILE_METRES))
    ground = np.tile(tile, (reps, reps, 1))
    img = cv2.resize(ground, (pixels, pixels), interpolation=cv2.INTER_AREA).astype(np.float32)
    shadow_dir = np.array([math.cos(0.8), math.sin(0.8)]) * ppm
    palette = {
        "warehouse": [(40, 90, 160), (120, 120, 120), (60, 130, 60), (30, 60, 140), (150, 140, 90)],
        "disaster": [(70, 80, 90), (110, 110, 100), (50, 50, 60), (90, 100, 120), (140, 150, 150)],
        "powerplant": [
            (150, 150, 150),
            (90, 90, 100),
            (40, 120, 200),
            (180, 180, 170),
            (70, 70, 70),
        ],
    }[scene]
    for _ in range(int(rng.integers(60, 110))):
        centre = rng.uniform(0, pixels, 2)
        w, h = rng.uniform(0.5, 6.0, 2) * ppm
        angle = rng.uniform(0, 180) if scene == "disaster" else rng.choice([0, 90])
        height = rng.uniform(0.3, 4.0)
        box = cv2.boxPoints(
            ((float(centre[0]), float(centre[1])), (float(w), float(h)), float(angle))
        ).astype(np.float32)
        shadow = np.concatenate([box, box + shadow_dir * height * 0.6]).astype(np.int32)
        hull = cv2.convexHull(shadow)
        overlay = img.copy()
        cv2.fillConvexPoly(overlay, hull, (0, 0, 0), cv2.LINE_AA)
        img = img * 0.55 + overlay * 0.45
        colour = np.array(palette[int(rng.integers(0, len(palette)))], np.float32)
        colour = np.clip(colour * rng.uniform(0.7, 1.2), 0, 255)
        cv2.fillConvexPoly(img, box.astype(np.int32), tuple(float(c) for c in colour), cv2.LINE_AA)
        # Roof detail: a darker inner rectangle or stripes.
        inner = ((box - centre) * 0.7 + centre).astype(np.int32)
        cv2.polylines(img, [inner], True, tuple(float(c) * 0.7 for c in colour), 2, cv2.LINE_AA)
    if scene == "powerplant":
        for _ in range(int(rng.integers(6, 14))):  # round tanks and pipes
            c = rng.uniform(0, pixels, 2)
            r = rng.uniform(1.5, 4.0) * ppm
            cv2.circle(
                img,
                (int(c[0] + shadow_dir[0] * 2), int(c[1] + shadow_dir[1] * 2)),
                int(r),
                (30, 30, 30),
                -1,
                cv2.LINE_AA,
            )
            cv2.circle(img, (int(c[0]), int(c[1])), int(r), (200, 200, 195), -1, cv2.LINE_AA)
            cv2.circle(img, (int(c[0]), int(c[1])), int(r * 0.3), (150, 150, 150), 2, cv2.LINE_AA)
        for _ in range(8):
            p0, p1 = rng.uniform(0, pixels, (2, 2)).astype(int)
            cv2.line(
                img,
                tuple(int(v) for v in p0),
                tuple(int(v) for v in p1),
                (120, 140, 150),
                int(0.4 * ppm),
                cv2.LINE_AA,
            )
    if scene == "disaster":  # rubble
        for _ in range(3000):
            c = rng.uniform(0, pixels, 2).astype(int)
            g = float(rng.uniform(40, 180))
            cv2.circle(img, (int(c[0]), int(c[1])), int(rng.integers(1, 5)), (g, g, g * 1.05), -1)
    for _ in range(int(rng.integers(8, 16))):
        _white_lookalike(rng, img, rng.uniform(0, pixels, 2), rng.uniform(0.3, 1.0) * ppm)
    return Texture(f"cluttered-{scene}", np.clip(img, 0, 255).astype(np.uint8), metres / pixels)


# ----------------------------------------------------------------------------- user photographs


def _check_whole_image(path: Path) -> None:
    """Refuse an image file that Pillow cannot decode to its end."""
    # OpenCV decodes a truncated JPEG with only a warning and fills its missing rows with
    # grey; Pillow raises instead, as long as LOAD_TRUNCATED_IMAGES stays off.
    truncated_allowed = ImageFile.LOAD_TRUNCATED_IMAGES
    ImageFile.LOAD_TRUNCATED_IMAGES = False
    try:
        with Image.open(path) as image:
            image.load()
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombError) as error:
        if "truncated" in str(error):
            raise ValueError(
                f"texture {str(path)!r} is truncated (the file ends before the image does):"
                " copy or download it again, or remove it"
            ) from None
        raise ValueError(
            f"texture {str(path)!r} is not a readable image ({error}); remove or replace it"
        ) from None
    finally:
        ImageFile.LOAD_TRUNCATED_IMAGES = truncated_allowed


SCALE_FILE = "scale.toml"
"""A photograph folder's (or sub-folder's) record of how much ground its images cover:
``metres = 10`` (each image's longer side) or ``metres_per_pixel = 0.02`` as the folder's
default, and ``[files."NAME.jpg"]`` tables with either key for single images."""
SCALE_KEYS = ("metres", "metres_per_pixel")


def _scale_entry(value, where: str, keys=SCALE_KEYS) -> tuple[str, float]:
    """One scale table: at most one of ``metres`` and ``metres_per_pixel`` (positive and
    finite) and no other key than ``keys``; ("", 0) when it sets neither."""
    if not isinstance(value, dict):
        raise ValueError(f"{where} must be a table with metres or metres_per_pixel")
    unknown = [k for k in value if k not in keys]
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; use metres or metres_per_pixel")
    given = [k for k in SCALE_KEYS if k in value]
    if len(given) > 1:
        raise ValueError(f"{where} sets both metres and metres_per_pixel; keep one")
    if not given:
        return ("", 0.0)
    number = value[given[0]]
    if isinstance(number, bool) or not isinstance(number, (int, float)):
        raise ValueError(f"{where}: {given[0]} = {number!r} is not a number; give one, e.g. 10.0")
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{where}: {given[0]} = {number!r} must be a positive, finite number")
    return (given[0], float(number))


def _scale_file(path: Path, images: set[Path]) -> tuple[tuple[str, float], dict[Path, tuple]]:
    """A scale file's folder default and its per-file entries (by the image's resolved
    path; named relative to the scale file's folder), checked against the ``images`` the
    folder loads."""
    import tomllib

    try:
        with path.open("rb") as file:  # TOML is UTF-8, whatever the locale
            table = tomllib.load(file)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"scale file {str(path)!r} is not valid TOML ({error}); fix it") from None
    default = _scale_entry(table, f"scale file {str(path)!r}", (*SCALE_KEYS, "files"))
    entries = table.get("files", {})
    if not isinstance(entries, dict):
        raise ValueError(f"scale file {str(path)!r}: files must be a table of file names")
    per_file = {}
    for name, entry in entries.items():
        where = f"scale file {str(path)!r}, files.{json.dumps(name)}"
        scale = _scale_entry(entry, where)
        if not scale[0]:
            raise ValueError(f"{where} sets neither metres nor metres_per_pixel; give one")
        image = (path.parent / PurePosixPath(name)).resolve()
        if image not in images:
            raise ValueError(
                f"{where} names no image of the folder; fix the name (relative to the scale"
                " file's folder) or remove the entry"
            )
        per_file[image] = scale
    return default, per_file


def image_scale(path: Path, root: Path, metres: float, scale_files=None) -> tuple[str, float]:
    """How much ground one photograph covers: an entry that names it in any scale file
    from its folder up to ``root`` (the nearest first), else the nearest folder default,
    else ``metres`` per image. ``scale_files``: each folder's parsed scale file, or None
    where it has none (filled in as they are read)."""
    if scale_files is None:
        scale_files = {}
    chain, folder = [], path.parent
    while True:
        if folder not in scale_files:
            found = folder / SCALE_FILE
            scale_files[folder] = _scale_file(found, {path.resolve()}) if found.is_file() else None
        if scale_files[folder] is not None:
            chain.append((folder, *scale_files[folder]))
        if folder == root or root not in folder.parents:
            break
        folder = folder.parent
    image = path.resolve()
    for _, _, per_file in chain:
        if image in per_file:
            return per_file[image]
    for _, default, _ in chain:
        if default[0]:
            return default
    return ("metres", metres)


def load_texture_folder(folder: str | os.PathLike, metres: float = TILE_METRES) -> list[Texture]:
    """Every image under ``folder`` as a texture, at the scale its folder's
    :data:`SCALE_FILE` gives (``metres`` per image, a 10 m tile, without one).

    A sub-folder's name, or else the file name up to its first ``-``/``_``, names the
    family. Raises ``ValueError``, naming the file, for a missing folder, a folder with no
    images, an image that cannot be read or is cut short (a truncated download), one
    under :data:`MIN_PHOTO_PIXELS` on a side, or a scale file that is not understood.
    """
    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"texture folder {str(root)!r} does not exist or is not a folder")
    files = sorted(p for p in root.rglob("*") if p.is_file())
    images = [p for p in files if p.suffix.lower() in IMAGE_SUFFIXES]
    if not images:
        raise ValueError(
            f"texture folder {str(root)!r} holds no images ({len(files)} other files); add"
            f" photographs with one of the suffixes {', '.join(sorted(IMAGE_SUFFIXES))}"
        )
    # Each scale file is read once, and its entries checked against the images loaded.
    resolved = {p.resolve() for p in images}
    scale_files = {f.parent: _scale_file(f, resolved) for f in files if f.name == SCALE_FILE}
    for folder in {p.parent for p in images} | {root}:
        while folder not in scale_files:
            scale_files[folder] = None
            if folder == root:
                break
            folder = folder.parent
    textures = []
    for path in images:
        _check_whole_image(path)
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"texture {str(path)!r} is not a readable image; remove or replace it")
        h, w = image.shape[:2]
        if min(h, w) < MIN_PHOTO_PIXELS:
            raise ValueError(
                f"texture {str(path)!r} is {w} × {h} px; a photograph must be at least"
                f" {MIN_PHOTO_PIXELS} px a side, or its ground renders as blocks: use a larger one"
            )
        family = path.parent.name if path.parent != root else path.stem.split("-")[0].split("_")[0]
        key, value = image_scale(path, root, metres, scale_files)
        metres_per_texel = value if key == "metres_per_pixel" else value / max(h, w)
        resized = even_size(image)
        metres_per_texel *= max(h, w) / max(resized.shape[:2])
        textures.append(Texture(f"{family}/{path.stem}", resized, metres_per_texel))
    return textures
