"""``deckland render``: what the cameras see under a default set of conditions."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from deckland import checks, files
from deckland.sim.textures import CLUTTERED_SCENES, LAND_FAMILIES
from deckland.sim.world import World, WorldConfig


@dataclass(frozen=True)
class View:
    """One picture: a world, where the drone is, which camera."""

    label: str
    texture: str
    position: tuple[float, float, float]
    yaw: float = 0.3
    platform: str = "static"
    marker: str = "mbzirc"
    camera: str = "bottom"
    seconds: float = 0.0


def default_views() -> list[View]:
    """The views the contact sheet shows: each camera over the grounds and platforms."""
    views = [
        View(f"{family} (test 11), 10 m", f"{family}-11", (0.8, -0.5, 10.0))
        for family in LAND_FAMILIES
    ]
    views.append(
        View("water (test 11), 10 m", "water-11", (0.8, -0.5, 10.0), platform="usv-static")
    )
    views += [
        View("grass-3 from 20 m", "grass-3", (2.0, 3.0, 20.0)),
        View("snow-12 from 5 m", "snow-12", (0.3, 0.2, 5.0)),
        View("mosaic, 20 m", "mosaic-1", (4.0, -2.0, 20.0)),
        View("mosaic, 10 m", "mosaic-2", (1.0, 1.0, 10.0)),
        View("randomised ground, 20 m", "wide-6", (3.0, -1.0, 20.0)),
        View("unseen family (crops), 10 m", "wide-unseen-3", (1.0, 0.5, 10.0)),
    ]
    views += [
        View(f"cluttered {scene}, 15 m", f"cluttered-{scene}", (2.0, 1.0, 15.0))
        for scene in CLUTTERED_SCENES
    ]
    views += [
        View("corrupted marker, 6 m", "asphalt-12", (0.2, 0.3, 6.0), marker="mbzirc-corrupted"),
        View(
            "rolling + pitching deck, 4 m",
            "water-12",
            (0.5, 0.4, 4.0),
            platform="usv-roll-pitch",
            seconds=1.2,
        ),
        View("ground robot, 3 m", "sand-11", (0.3, 0.0, 3.0), platform="ugv-straight"),
        View(
            "front camera, vessel 4 m ahead",
            "water-13",
            (-4.0, 0.3, 1.6),
            yaw=-0.05,
            platform="usv-roll-pitch",
            marker="aruco",
            camera="front",
            seconds=2.0,
        ),
        View("front camera, pad 8 m ahead", "grass-12", (-8.0, 1.0, 2.5), yaw=-0.1, camera="front"),
    ]
    return views


def render_view(view: View, seed: int = 0) -> np.ndarray:
    """What one view's camera sees, as an image."""
    world = World(
        1, WorldConfig(platform=view.platform, marker=view.marker, command_noise=False, drift=False)
    )
    rng = np.random.default_rng(seed)
    world.reset(
        np.array([0]), rng, np.array([view.position]), np.array([view.yaw]), [view.texture], [None]
    )
    if view.seconds:
        world.advance(np.zeros((1, 4)), view.seconds)
    return world.image(0, view.camera)


def contact_sheet(
    images: list[np.ndarray], labels: list[str], tile: int = 252, columns: int = 5
) -> np.ndarray:
    """The views tiled into one labelled image."""
    rows = math.ceil(len(images) / columns)
    sheet = np.full((rows * (tile + 26), columns * tile, 3), 255, np.uint8)
    for k, (img, label) in enumerate(zip(images, labels, strict=False)):
        if img.ndim == 2:
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        h, w = img.shape[:2]
        scale = tile / max(h, w)
        interp = cv2.INTER_NEAREST if scale > 1 else cv2.INTER_AREA
        img = cv2.resize(img, (int(w * scale), int(h * scale)), interpolation=interp)
        r, c = divmod(k, columns)
        y, x = r * (tile + 26), c * tile
        oy = (tile - img.shape[0]) // 2
        sheet[y + oy : y + oy + img.shape[0], x : x + img.shape[1]] = img
        cv2.putText(
            sheet,
            label,
            (x + 4, y + tile + 18),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.42,
            (30, 30, 30),
            1,
            cv2.LINE_AA,
        )
    return sheet


def texture_sheet(indices=(1, 2, 3, 11, 12, 13), tile: int = 160) -> np.ndarray:
    """One row per family: a 10 m tile of each index (train 1–10, test 11–13), top-down."""
    from deckland.sim.textures import FAMILIES, procedural

    rows = []
    for family in FAMILIES:
        cells = [
            cv2.resize(procedural(family, i).image, (tile, tile), interpolation=cv2.INTER_AREA)
            for i in indices
        ]
        row = np.concatenate(cells, axis=1)
        label = np.full((tile, 110, 3), 255, np.uint8)
        cv2.putText(
            label,
            family,
            (6, tile // 2),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.55,
            (30, 30, 30),
            1,
            cv2.LINE_AA,
        )
        rows.append(np.concatenate([label, row], axis=1))
    header = np.full((26, rows[0].shape[1], 3), 255, np.uint8)
    for k, i in enumerate(indices):
        text = f"{i} ({'test' if i > 10 else 'train'})"
        cv2.putText(
            header,
            text,
            (116 + k * tile, 18),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            (30, 30, 30),
            1,
            cv2.LINE_AA,
        )
    return np.concatenate([header, *rows], axis=0)


WIDE_SHEET_ROWS = (
    ("training, 0 % width", [f"wide0-{k}" for k in range(1, 5)]),
    ("training, 50 %", [f"wide50-{k}" for k in range(1, 5)]),
    ("training, 100 %", [f"wide-{k}" for k in range(1, 5)]),
    ("validation", [f"wide-{k}" for k in range(1_000_001, 1_000_005)]),
    ("unseen family", [f"wide-unseen-{k}" for k in range(1, 5)]),
    ("sea, training", [f"wide-sea-{k}" for k in range(1, 5)]),
    ("sea, validation", [f"wide-sea-{k}" for k in range(1_000_001, 1_000_005)]),
)
"""The randomised grounds the sheet shows: the same four training grounds at three widths,
validation grounds of held-out seeds and of the unseen family, then sea grounds."""


def wide_sheet(tile: int = 160) -> np.ndarray:
    """One row per kind of randomised ground, each 30 m ground seen whole, top-down."""
    from deckland.sim.texture_sets import get_texture

    rows = []
    for title, names in WIDE_SHEET_ROWS:
        cells = [
            cv2.resize(get_texture(n).image, (tile, tile), interpolation=cv2.INTER_AREA)
            for n in names
        ]
        label = np.full((tile, 150, 3), 255, np.uint8)
        cv2.putText(
            label, title, (6, tile // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (30, 30, 30), 1,
            cv2.LINE_AA,
        )  # fmt: skip
        rows.append(np.concatenate([label, *cells], axis=1))
    return np.concatenate(rows, axis=0)


def _write_png(path: Path, image: np.ndarray) -> Path:
    """``image`` as a PNG at ``path``, written atomically."""
    # cv2.imwrite reports a failure only by returning False; encoding first fails loudly.
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"could not encode {path.name} as a PNG")
    return files.write_bytes(path, data.tobytes())


def render_gallery(out: str | Path, views: list[View] | None = None, progress: bool = True) -> Path:
    """Write one PNG per view, ``contact_sheet.png``, ``textures.png`` and
    ``wide_grounds.png``; returns the sheet.
    The output folder is checked before the first view is rendered."""
    out = checks.output_folder("--out", out)
    views = views or default_views()
    images = []
    for k, view in enumerate(tqdm(views, desc="render", unit="view", disable=not progress)):
        img = render_view(view)
        images.append(img)
        name = "".join(ch if ch.isalnum() else "_" for ch in view.label).strip("_")
        _write_png(out / f"{k:02d}_{name}.png", img)
    sheet_path = _write_png(
        out / "contact_sheet.png", contact_sheet(images, [v.label for v in views])
    )
    _write_png(out / "textures.png", texture_sheet())
    _write_png(out / "wide_grounds.png", wide_sheet())
    return sheet_path
