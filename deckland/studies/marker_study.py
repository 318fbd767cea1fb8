"""Largest distance at which the fiducial detector finds the marker, against marker size.

As thesis table 4.1, on the simulated front camera: the drone hovers ``height`` above the
deck, level, facing the marker, and backs away in 5 cm steps; the figure is the
largest distance of a detection. (The marker lies flat on the deck, so it is seen at a
grazing angle from afar: a harder view than a marker facing the camera.)

``view="facing"`` stands the marker upright in front of the lens, at the lens's height,
printed on a sheet twice its side, as a marker is held up to a camera (the view the
thesis's constant distance-to-size ratio implies); its distance is the lens's.

With a camera tier (``tier="real"``) every distance is judged on ``frames`` noisy frames
of the one rendering: the marker counts as detected there when at least half of them
find it, and the figure is the largest such distance. Each distance's frames come from
a generator seeded by ``seed`` and the distance, so a study repeats exactly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from tqdm import tqdm

from deckland import checks, files
from deckland.classic.detector import FiducialDetector
from deckland.sim.camera_tier import CameraTier, camera_tier
from deckland.sim.markers import deck_texture
from deckland.sim.render import DeckView
from deckland.sim.world import World, WorldConfig
from deckland.viz.plots import marker_study_plot

THESIS_TABLE_4_1 = {
    4: 0.86,
    7: 1.72,
    10: 1.95,
    13: 2.77,
    16: 3.54,
    19: 3.96,
    22: 4.37,
    25: 5.30,
    28: 6.42,
    31: 6.62,
}


VIEWS = ("flat", "facing")
FRAMES = 5
"""Noisy frames per distance with a camera tier."""
# Deck-to-world rotation of a marker standing upright, facing a camera that looks along +x:
# texture columns run to the image's right (world -y), rows down (world -z).
_FACING = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
SHEET_TEXELS = 1024
"""Texels across the facing view's sheet: ~85 per code cell, sharp at any distance tried."""


def _distances(step: float, farthest: float) -> np.ndarray:
    """The distances the drone backs away through."""
    return np.arange(step, farthest, step)


def largest_distance(
    size_m: float,
    camera: str = "ardrone",
    height: float = 1.0,
    step: float = 0.05,
    farthest: float = 15.0,
    bar=None,
    tier: CameraTier | str | None = None,
    frames: int = FRAMES,
    view: str = "flat",
    seed: int = 0,
) -> float:
    """The farthest distance at which a marker of this size is still detected; ``bar`` (a
    tqdm bar) advances by one at each distance tried."""
    tier = camera_tier(tier)
    view = _view(view)
    world = World(
        1,
        WorldConfig(
            platform="static",
            marker="aruco",
            marker_size=size_m,
            camera=camera,
            command_noise=False,
            drift=False,
        ),
    )
    world.reset(
        np.array([0]),
        np.random.default_rng(0),
        np.zeros((1, 3)),
        np.zeros(1),
        ["asphalt-12"],
        [None],
    )
    detector = FiducialDetector(world.cameras["front"], size_m)
    pad = world.pad_pose()[0][0]
    best = 0.0
    for distance in _distances(step, farthest):
        if view == "facing":
            image = _facing_frame(world, pad, distance, height)
        else:
            world.vehicles.state[0, 0:3] = pad + np.array([-distance, 0.0, height])
            image = world.image(0, "front")
        if tier is None:
            seen = detector.detect(image) is not None
        else:
            rng = np.random.default_rng((seed, int(round(distance * 1000))))
            seen = _seen_in_most(detector, image, tier, rng, frames, world.cameras["front"])
        if seen:
            best = float(distance)
        if bar is not None:
            bar.update()
    return best


def _view(view: str) -> str:
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    return view


def _facing_frame(world: World, pad: np.ndarray, distance: float, height: float) -> np.ndarray:
    """The clean front frame of the marker standing ``distance`` in front of the lens."""
    camera = world.cameras["front"]
    world.vehicles.state[0, 0:3] = pad + np.array([-distance - camera.offset[0], 0.0, height])
    centre, rotation = world.camera_pose(0, "front")
    side = 2 * world.deck_texture.marker_size
    sheet = deck_texture("aruco", world.deck_texture.marker_size, (side, side), SHEET_TEXELS)
    board = DeckView(centre + np.array([distance, 0.0, 0.0]), _FACING, sheet, ())
    ground = float(world.surface_height(world.uav_position)[0])
    return world.renderer("front").render(
        centre, rotation, world.textures[0], float(world.time[0]), board, ground_height=ground
    )


def _seen_in_most(detector, image, tier, rng, frames, camera) -> bool:
    """Whether at least half of ``frames`` tier draws of ``image`` show the marker (it
    stops as soon as the answer is known). Each frame is its own episode: its own
    exposure and gain, as the camera would give on another day."""
    needed = math.ceil(frames / 2)
    hits = misses = 0
    while hits < needed and misses <= frames - needed:
        frame = tier.apply(image, rng, tier.episode(rng), camera)
        if detector.detect(frame) is not None:
            hits += 1
        else:
            misses += 1
    return hits >= needed


def marker_study(
    sizes_cm=tuple(THESIS_TABLE_4_1),
    camera: str = "ardrone",
    height: float = 1.0,
    step: float = 0.05,
    progress: bool = True,
    tier: CameraTier | str | None = None,
    view: str = "flat",
    frames: int = FRAMES,
    seed: int = 0,
) -> dict[int, float]:
    """The largest detection distance of each marker size, with a progress bar over every
    distance tried (its rate and time left); ``tier`` runs it through a camera tier
    (``"real"``: the calibrated one), judged on ``frames`` frames per distance."""
    step = checks.positive_number("step", step)
    tier, view = camera_tier(tier), _view(view)
    frames, seed = checks.positive_int("frames", frames), checks.seed("seed", seed)
    farthest = 15.0
    total = len(sizes_cm) * len(_distances(step, farthest))
    options = {"tier": tier, "frames": frames, "view": view, "seed": seed}
    with tqdm(total=total, desc="marker-study", unit="view", disable=not progress) as bar:
        return {
            int(s): largest_distance(s / 100.0, camera, height, step, farthest, bar, **options)
            for s in sizes_cm
        }


def marker_study_report(
    out: str | Path,
    camera: str = "ardrone",
    sizes_cm=tuple(THESIS_TABLE_4_1),
    step: float = 0.05,
    progress: bool = True,
    tier: CameraTier | str | None = None,
    view: str = "flat",
) -> dict[int, float]:
    """Run the study and write ``marker_study.md``, ``.json`` and ``.png`` into ``out``,
    which is checked, as ``tier`` and ``view`` are, before the study starts; returns the
    study's result."""
    out = checks.output_folder("--out", out)
    tier, view = camera_tier(tier), _view(view)
    result = marker_study(sizes_cm, camera, step=step, progress=progress, tier=tier, view=view)
    files.write_text(out / "marker_study.md", marker_table(result))
    files.write_text(out / "marker_study.json", json.dumps(result, indent=2))
    with files.atomic_path(out / "marker_study.png") as tmp:
        marker_study_plot(list(result), list(result.values()), tmp, THESIS_TABLE_4_1)
    return result


def marker_table(result: dict[int, float]) -> str:
    """The study as a markdown table beside the thesis's."""
    lines = ["| marker side [cm] | deckland [m] | thesis table 4.1 [m] |", "|---:|---:|---:|"]
    for size, distance in result.items():
        thesis = THESIS_TABLE_4_1.get(size)
        lines.append(f"| {size} | {distance:.2f} | {'' if thesis is None else f'{thesis:.2f}'} |")
    return "\n".join(lines) + "\n"
