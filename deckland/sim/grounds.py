"""Randomised grounds: a training world wide enough that a real ground is inside it.

The procedural families draw each ground at one scale, in one orientation, with the
family's own look. A *wide* ground is composed from them with everything a real ground
varies in: each part's scale (0.3–3 ×) and rotation, its colour, brightness, contrast and
gamma; one family, two blended, or a mosaic of several with seams and kerbs along them;
road markings and paths; cast shadows; and bright look-alikes of the pad that a detector
must not trigger on.

Every ground is a pure function of its name, ``wide-<k>`` (or ``wide<W>-<k>``: the same
draw at ``W`` % of the full width, ``wide0-<k>`` being a plain family tile), so runs and
their checkpoints name grounds and rebuild them. The names split into:

- training, ``wide-train``: grounds 1 … :data:`TRAIN_GROUNDS`, composed from the
  families' training indices 1–10;
- validation, ``wide-validation``: grounds from :data:`VALIDATION_FIRST` on, composed from
  family indices that training and the benchmark never draw
  (:data:`VALIDATION_INDICES`: held-out generator seeds);
- an unseen family, ``wide-unseen``: ``wide-unseen-<k>``, composed only from
  :data:`UNSEEN_FAMILY` (field crops in rows), which no training ground contains.

*Sea* grounds, ``wide-sea-<k>``, are the same for open water: one water or two blended,
each at its own scale, angle and look, under the soft shadows of clouds. ``wide-sea-train``
is composed from the training waters (indices 1–10) and ``wide-sea-validation`` from the
held-out ones of ``water-validation`` (41–50).

The benchmark's test textures (family indices 11–13) are in none of them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from deckland.sim.textures import (
    CLUTTERED_BASE_INDEX,
    CLUTTERED_SCENES,
    LAND_FAMILIES,
    TEST_INDICES,
    TRAIN_INDICES,
    WATER_VALIDATION_INDICES,
    Texture,
    _finish,
    _rng,
    _tint,
    _white_lookalike,
    _wrap_blur,
    procedural,
    spectral_noise,
)

GROUND_METRES = 30.0
"""Side of one wide ground (it repeats beyond): about the view from 20 m."""
GROUND_PIXELS = 1024
"""Its pixels a side (2.9 cm each, finer than the descent's last metres need)."""
TRAIN_GROUNDS = 20_000
"""Grounds in ``wide-train`` (a 50k-step run draws a few thousand)."""
VALIDATION_FIRST = 1_000_001
VALIDATION_GROUNDS = 200
UNSEEN_GROUNDS = 100
VALIDATION_INDICES = tuple(range(30, 40))
"""Family indices only validation grounds are made of (train 1–10; the benchmark's test
grounds 11–13 and its cluttered scenes' 20–22)."""
UNSEEN_FAMILY = "crops"
MAX_LAYERS = 5
"""Different grounds in one mosaic at most (more regions reuse them)."""
SCALE_RANGE = (0.3, 3.0)
"""How much larger or smaller than its 10 m tile a family's ground may be laid."""
WIDE_SETS = (
    "wide-train",
    "wide-validation",
    "wide-unseen",
    "wide-sea-train",
    "wide-sea-validation",
)
NAME = re.compile(r"^wide(?P<width>\d{1,3})?-(?P<kind>unseen-|sea-)?(?P<k>\d+)$")
SET_NAME = re.compile(r"^wide(?P<width>\d{1,3})?-(?P<sea>sea-)?(?P<split>train|validation|unseen)$")

BENCHMARK_INDICES = frozenset(TEST_INDICES) | frozenset(
    CLUTTERED_BASE_INDEX + i for i in range(len(CLUTTERED_SCENES))
)
"""Family indices the benchmark's tests are drawn on."""
if set(VALIDATION_INDICES) & (set(TRAIN_INDICES) | BENCHMARK_INDICES):
    raise ImportError("the wide validation indices overlap training or the benchmark")


@dataclass(frozen=True)
class Layer:
    """One part of a ground: a family tile laid at a scale and angle, with its own look.

    The tile is laid along the lattice vector (a, b): ``√(a² + b²)`` tiles span the
    ground's side, at the angle ``atan2(b, a)``, so that the ground repeats seamlessly
    at its own period whatever the scale and angle."""

    family: str
    index: int
    lattice: tuple[int, int]
    brightness: float
    contrast: float
    gamma: float
    hue: float
    """Hue shift in OpenCV's half-degrees."""
    saturation: float

    @property
    def scale(self) -> float:
        """The tile's size against its 10 m (0.3–3)."""
        return GROUND_METRES / (10.0 * math.hypot(*self.lattice))

    @property
    def angle(self) -> float:
        return math.atan2(self.lattice[1], self.lattice[0])


@dataclass(frozen=True)
class GroundDraw:
    """Everything a wide ground's picture is made from (a pure function of its name)."""

    name: str
    layout: str
    """``single``, ``blend`` or ``mosaic``."""
    layers: tuple[Layer, ...]
    regions: int
    kerbs: bool
    lines: int
    shadows: int
    lookalikes: int
    seed: int

    @property
    def sea(self) -> bool:
        """Whether it is open water (rendered and shaded as the sea)."""
        return self.layers[0].family == "water"


def parse_ground_name(name: str) -> tuple[float, str, int] | None:
    """(width, kind, k) of a wide ground's name, kind being ``land``, ``unseen`` or
    ``sea``; None when it is not one."""
    match = NAME.match(name)
    if match is None:
        return None
    width = 100 if match["width"] is None else int(match["width"])
    k = int(match["k"])
    kind = (match["kind"] or "land-").rstrip("-")
    if width > 100 or k < 1:
        raise ValueError(
            f"wide ground {name!r}: the width is 0-100 % and the ground number >= 1,"
            " as in wide-17 or wide50-17"
        )
    if match["width"] is not None and (kind == "unseen" or k >= VALIDATION_FIRST):
        raise ValueError(f"wide ground {name!r}: validation grounds have one width; drop the W")
    return width / 100, kind, k


def ground_set_names(spec: str) -> list[str] | None:
    """The names of a wide set (``wide-train``, ``wide50-train``, ``wide-validation``,
    ``wide-unseen``); None when ``spec`` is not one."""
    match = SET_NAME.match(spec)
    if match is None:
        return None
    width = match["width"]
    prefix = "wide" if width is None else f"wide{int(width)}"
    if width is not None and int(width) > 100:
        raise ValueError(f"{spec!r}: the width is 0-100 %, as in wide50-train")
    split, sea = match["split"], "sea-" if match["sea"] else ""
    if sea and split == "unseen":
        raise ValueError(f"{spec!r}: sea grounds have no unseen family; use wide-sea-validation")
    if split == "train":
        return [f"{prefix}-{sea}{k}" for k in range(1, TRAIN_GROUNDS + 1)]
    if width is not None:
        # Validation is the one fixed target: the full width, whatever width trained.
        raise ValueError(f"{spec!r}: validation grounds have one width; use wide-{sea}{split}")
    if split == "validation":
        first = VALIDATION_FIRST
        return [f"wide-{sea}{k}" for k in range(first, first + VALIDATION_GROUNDS)]
    return [f"wide-unseen-{k}" for k in range(1, UNSEEN_GROUNDS + 1)]


def is_validation_ground(name: str) -> bool:
    """Whether ``name`` is a wide validation ground (held-out seeds, land or sea, or the
    unseen family)."""
    parsed = parse_ground_name(name)
    return parsed is not None and (parsed[1] == "unseen" or parsed[2] >= VALIDATION_FIRST)


def _spread(rng, width: float, low: float, high: float, neutral: float = 1.0) -> float:
    """A factor drawn log-uniformly in [low, high], pulled towards ``neutral`` as the width
    narrows (width 0: always ``neutral``)."""
    drawn = math.exp(rng.uniform(math.log(low), math.log(high)))
    return float(math.exp((1 - width) * math.log(neutral) + width * math.log(drawn)))


def _layer(rng, width: float, families, indices) -> Layer:
    scale = _spread(rng, width, *SCALE_RANGE)
    angle = width * rng.uniform(-math.pi, math.pi)
    tiles = GROUND_METRES / (10.0 * scale)  # tiles across the ground's side
    lattice = (round(tiles * math.cos(angle)), round(tiles * math.sin(angle)))
    return Layer(
        family=str(rng.choice(families)),
        index=int(rng.choice(indices)),
        lattice=lattice if lattice != (0, 0) else (1, 0),
        brightness=_spread(rng, width, 0.55, 1.6),
        contrast=_spread(rng, width, 0.5, 1.8),
        gamma=_spread(rng, width, 0.6, 1.7),
        hue=float(width * rng.uniform(-12, 12)),
        saturation=_spread(rng, width, 0.4, 1.6),
    )


def draw_ground(name: str) -> GroundDraw:
    """The parameters of the wide ground ``name`` (checked; see the module docstring)."""
    parsed = parse_ground_name(name)
    if parsed is None:
        raise ValueError(f"{name!r} is not a wide ground; names are wide-<k> or wide<W>-<k>")
    width, kind, k = parsed
    if kind == "sea":
        return _draw_sea(name, width, k)
    unseen = kind == "unseen"
    # Every draw is made at every width, so that a narrower ground is the same ground with
    # its spread pulled in, not another one.
    rng = _rng("wide", unseen, k)
    families = (UNSEEN_FAMILY,) if unseen else LAND_FAMILIES
    indices = VALIDATION_INDICES if unseen or k >= VALIDATION_FIRST else TRAIN_INDICES
    layout_draw, mosaic_regions, kerb_draw = rng.random(), int(rng.integers(2, 9)), rng.random()
    if layout_draw < 0.4 * width:
        layout, regions = "mosaic", mosaic_regions
    elif layout_draw < 0.65 * width:
        layout, regions = "blend", 2
    else:
        layout, regions = "single", 1
    layers = tuple(_layer(rng, width, families, indices) for _ in range(MAX_LAYERS))
    counts = rng.random(3)
    return GroundDraw(
        name=name,
        layout=layout,
        layers=layers[: min(regions, MAX_LAYERS)],
        regions=regions,
        kerbs=layout == "mosaic" and bool(kerb_draw < 0.5),
        lines=int(width * counts[0] * 3),
        shadows=int(width * counts[1] * 4),
        lookalikes=int(width * counts[2] * 7),
        seed=int(rng.integers(2**31)),
    )


def _draw_sea(name: str, width: float, k: int) -> GroundDraw:
    """Open water: no seams, markings or look-alikes, but every water's scale, angle and
    look, two waters blended (a current's edge, a slick) and cloud shadows."""
    rng = _rng("wide-sea", k)
    indices = WATER_VALIDATION_INDICES if k >= VALIDATION_FIRST else TRAIN_INDICES
    blend = rng.random() < 0.35 * width
    layers = tuple(_layer(rng, width, ("water",), indices) for _ in range(2))
    clouds = rng.random()
    return GroundDraw(
        name=name,
        layout="blend" if blend else "single",
        layers=layers if blend else layers[:1],
        regions=2 if blend else 1,
        kerbs=False,
        lines=0,
        shadows=int(clouds < 0.6 * width),
        lookalikes=0,
        seed=int(rng.integers(2**31)),
    )


# ----------------------------------------------------------------------------- rendering


def _family_tile(family: str, index: int) -> np.ndarray:
    if family == UNSEEN_FAMILY:
        return _crops_tile(index)
    return procedural(family, index).image


@lru_cache(maxsize=16)
def _crops_tile(index: int, n: int = 512) -> np.ndarray:
    """The family no training ground holds: a field of crops in rows, 0.4–1 m apart, on
    bare soil, with gaps, weeds and tractor tramlines."""
    rng = _rng("texture", UNSEEN_FAMILY, index)
    rows = int(rng.choice([10, 12, 16, 20, 25]))  # per 10 m tile
    soil = _tint(rng, rng.choice([(60, 90, 120), (80, 110, 140), (50, 70, 90)]), 10)
    leaf = _tint(rng, rng.choice([(40, 120, 60), (50, 140, 90), (60, 150, 140)]), 12)
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    wobble = 3.0 * spectral_noise(rng, n, slope=3.0, kmax=6)
    phase = 2 * np.pi * rows * (y + wobble) / n
    growth = rng.uniform(0.2, 0.8)
    plants = (np.cos(phase) + 1) / 2 > 1 - growth
    clumps = spectral_noise(rng, n, slope=1.5, kmin=20) > rng.uniform(-1.0, 0.3)
    cover = (plants & clumps).astype(np.float32)
    weeds = spectral_noise(rng, n, slope=2.0, kmin=8) > rng.uniform(1.5, 2.5)
    cover = np.maximum(cover, weeds.astype(np.float32))
    cover = _wrap_blur(cover, 0.8)[..., None]
    shade = 1 + 0.15 * spectral_noise(rng, n, slope=2.5, kmin=2)[..., None]
    img = (soil * (1 - cover) + leaf * cover) * shade
    if rng.random() < 0.6:  # tramlines: two wheel tracks across the rows
        xt = int(rng.uniform(0, n))
        for dx in (0, int(n * 0.18)):
            cv2.line(
                img, ((xt + dx) % n, 0), ((xt + dx) % n, n), tuple(float(c) for c in soil * 0.8), 5
            )
    return _finish(np.rot90(img, int(rng.integers(0, 4))), rng, 3.0)


def _laid(tile: np.ndarray, layer: Layer) -> np.ndarray:
    """The tile repeated over the ground along the layer's lattice vector (seamless at the
    ground's period)."""
    n = GROUND_PIXELS
    a, b = layer.lattice
    side = max(8, min(tile.shape[0], round(n / math.hypot(a, b))))  # the tile's pixels
    tile = cv2.resize(tile, (side, side), interpolation=cv2.INTER_AREA)
    v, u = np.mgrid[0:n, 0:n].astype(np.float64)
    # Moving one period (n pixels) along u or v moves a whole number of tiles.
    map_x = np.mod((a * u + b * v) * side / n, side).astype(np.float32)
    map_y = np.mod((-b * u + a * v) * side / n, side).astype(np.float32)
    return cv2.remap(tile, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)


def _looked(image: np.ndarray, layer: Layer) -> np.ndarray:
    """The layer's colour, brightness, contrast and gamma."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV).astype(np.float32)
    hsv[..., 0] = (hsv[..., 0] + layer.hue) % 180
    hsv[..., 1] = np.clip(hsv[..., 1] * layer.saturation, 0, 255)
    img = cv2.cvtColor(hsv.astype(np.uint8), cv2.COLOR_HSV2BGR).astype(np.float32) / 255
    mean = float(img.mean())
    img = np.clip((img - mean) * layer.contrast + mean, 0, 1) ** layer.gamma
    return np.clip(img * layer.brightness, 0, 1)


FEATURES = ("regions", "kerbs", "lines", "shadows", "softness", "lookalikes", "clouds")
"""The features of a ground that draw their own random numbers."""


def _feature_rng(draw: GroundDraw, feature: str, i: int = 0) -> np.random.Generator:
    """One stream per feature and per item, so that a narrower ground keeps the first of
    its wider self's items where they were."""
    return np.random.default_rng([draw.seed, FEATURES.index(feature), i])


def _periodic_labels(seeds: np.ndarray, n: int) -> np.ndarray:
    """Voronoi regions of ``seeds`` on the torus of side ``n`` (the ground repeats)."""
    coords = np.arange(n, dtype=np.float32)
    best = np.full((n, n), np.inf, np.float32)
    labels = np.zeros((n, n), np.int32)
    for k, (sx, sy) in enumerate(seeds):
        dx = np.abs(coords - sx)
        dy = np.abs(coords - sy)
        dx, dy = np.minimum(dx, n - dx), np.minimum(dy, n - dy)
        distance = dy[:, None] ** 2 + dx[None, :] ** 2
        closer = distance < best
        best[closer], labels[closer] = distance[closer], k
    return labels


def _region_masks(draw: GroundDraw) -> np.ndarray:
    """Per pixel, each layer's weight (layers × H × W), summing to 1; periodic."""
    n, k = GROUND_PIXELS, len(draw.layers)
    rng = _feature_rng(draw, "regions")
    if draw.layout == "single":
        return np.ones((1, n, n), np.float32)
    if draw.layout == "blend":
        field = spectral_noise(rng, n, slope=3.5, kmax=6)
        # A soft border 0.5-3 m wide: the field's slope where it crosses zero sets how
        # far its ramp from 0 to 1 must run.
        gy, gx = np.gradient(field)
        slope = float(np.median(np.hypot(gx, gy)[np.abs(field) < 0.1]))
        border_px = rng.uniform(0.5, 3.0) * n / GROUND_METRES
        alpha = np.clip(0.5 + field / (slope * border_px), 0, 1).astype(np.float32)
        return np.stack([alpha, 1 - alpha])
    labels = _periodic_labels(rng.uniform(0, n, (draw.regions, 2)), n) % k
    return np.stack([(labels == i).astype(np.float32) for i in range(k)])


def _wrapped(draw_at, n: int) -> None:
    """Call ``draw_at(dx, dy)`` at the nine copies of the ground around it, so that what
    crosses an edge comes back in at the other (the ground repeats)."""
    for dy in (-n, 0, n):
        for dx in (-n, 0, n):
            draw_at(dx, dy)


def _kerbs(img: np.ndarray, masks: np.ndarray, draw: GroundDraw) -> None:
    """Light or dark bands 0.1-0.3 m wide along the seams: kerbs, field and road borders."""
    rng = _feature_rng(draw, "kerbs")
    labels = np.argmax(masks, 0)
    edges = (labels != np.roll(labels, 1, 0)) | (labels != np.roll(labels, 1, 1))
    width = max(1, round(rng.uniform(0.1, 0.3) / (GROUND_METRES / GROUND_PIXELS)))
    pad = width + 1
    padded = np.pad(edges.astype(np.uint8), pad, mode="wrap")
    band = cv2.dilate(padded, np.ones((width, width), np.uint8))[pad:-pad, pad:-pad] > 0
    img[band] = rng.uniform(0.1, 0.3) if rng.random() < 0.4 else rng.uniform(0.6, 0.9)


def _lines(img: np.ndarray, draw: GroundDraw) -> None:
    """Road markings and paths: long straight bands across the ground."""
    n = GROUND_PIXELS
    for i in range(draw.lines):
        rng = _feature_rng(draw, "lines", i)
        # Within one period of the ground either way, so the nine copies cover it.
        p0 = rng.uniform(0, n, 2)
        p1 = p0 + rng.uniform(-n, n, 2)
        shade = rng.uniform(0.75, 0.95) if rng.random() < 0.6 else rng.uniform(0.15, 0.4)
        thickness = max(1, round(rng.uniform(0.1, 1.5) * n / GROUND_METRES))

        def line(dx, dy, p0=p0, p1=p1, shade=shade, thickness=thickness):
            a, b = (int(p0[0] + dx), int(p0[1] + dy)), (int(p1[0] + dx), int(p1[1] + dy))
            cv2.line(img, a, b, (shade,) * 3, thickness)

        _wrapped(line, n)


def _shadows(img: np.ndarray, draw: GroundDraw) -> np.ndarray:
    """Shadows of buildings and trees: soft-edged dark shapes 2-12 m across."""
    n = GROUND_PIXELS
    ppm = n / GROUND_METRES
    if not draw.shadows:
        return img
    shade = np.ones((n, n), np.float32)
    for i in range(draw.shadows):
        rng = _feature_rng(draw, "shadows", i)
        centre = rng.uniform(0, n, 2)
        size = rng.uniform(2.0, 12.0) * ppm
        depth = float(rng.uniform(0.35, 0.75))
        if rng.random() < 0.5:  # a building's: a long quadrilateral
            box = cv2.boxPoints(((float(centre[0]), float(centre[1])),
                                 (float(size), float(size * rng.uniform(0.2, 1.0))),
                                 float(rng.uniform(0, 180))))  # fmt: skip
        else:  # a tree's: a lumpy blob
            radius = size / 2 * (1 + 0.25 * rng.standard_normal(12))
            angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
            box = centre + np.stack([np.cos(angles), np.sin(angles)], 1) * radius[:, None]

        def polygon(dx, dy, box=box, depth=depth):
            cv2.fillPoly(shade, [(box + (dx, dy)).astype(np.int32)], depth)

        _wrapped(polygon, n)
    shade = _wrap_blur(shade, _feature_rng(draw, "softness").uniform(0.1, 0.6) * ppm)
    # Skylight fills shadows: they turn slightly blue as well as dark.
    tint = np.array([1.08, 1.0, 0.92], np.float32)
    return img * (shade[..., None] * (1 + (1 - shade[..., None]) * (tint - 1)))


def _cloud_shadows(img: np.ndarray, draw: GroundDraw) -> np.ndarray:
    """A cloud's shadow on the sea: a soft-edged darker patch tens of metres across, so a
    view holds its edge or lies wholly in or out of it."""
    if not draw.shadows:
        return img
    rng = _feature_rng(draw, "clouds")
    cover = spectral_noise(rng, GROUND_PIXELS, slope=3.5, kmax=3)
    edge = rng.uniform(0.3, 1.5)  # the edge's width, in units of the field's spread
    shade = 1 - rng.uniform(0.15, 0.5) * np.clip(0.5 + cover / edge, 0, 1)
    return img * shade[..., None].astype(np.float32)


def _lookalikes(img: np.ndarray, draw: GroundDraw) -> None:
    """Bright look-alikes of the pad 0.4-1.5 m across, kept off the ground's edge."""
    ppm = GROUND_PIXELS / GROUND_METRES
    margin = 0.8 * ppm
    for i in range(draw.lookalikes):
        rng = _feature_rng(draw, "lookalikes", i)
        centre = rng.uniform(margin, GROUND_PIXELS - margin, 2)
        _white_lookalike(rng, img, centre, rng.uniform(0.2, 0.75) * ppm)


def render_ground(draw: GroundDraw) -> np.ndarray:
    """The BGR picture of a drawn ground; it repeats seamlessly at its side."""
    masks = _region_masks(draw)
    img = np.zeros((GROUND_PIXELS, GROUND_PIXELS, 3), np.float32)
    for mask, layer in zip(masks, draw.layers, strict=True):
        laid = _looked(_laid(_family_tile(layer.family, layer.index), layer), layer)
        img += mask[..., None] * laid
    if draw.kerbs:
        _kerbs(img, masks, draw)
    _lines(img, draw)
    img = np.clip((_cloud_shadows if draw.sea else _shadows)(img, draw) * 255, 0, 255)
    _lookalikes(img, draw)
    return (img + 0.5).astype(np.uint8)


@lru_cache(maxsize=16)  # each holds its mip pyramid and tiled levels, ~20 MB
def wide_ground(name: str) -> Texture:
    """The wide ground ``name`` as a texture (cached)."""
    draw = draw_ground(name)
    return Texture(name, render_ground(draw), GROUND_METRES / GROUND_PIXELS, water=draw.sea)
