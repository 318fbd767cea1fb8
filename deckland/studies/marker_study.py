"""Largest distance at which the fiducial detector finds the marker, against marker size.

As thesis table 4.1, on the simulated front camera: the drone hovers ``height`` above the
deck, level, facing the marker, and backs away in 5 cm steps; the figure is the
largest distance of a detection. (The marker lies flat on the deck, so it is seen at a
grazing angle from afar: a harder view than a marker facing the camera.)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from deckland import checks, files
from deckland.classic.detector import FiducialDetector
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
) -> float:
    """The farthest distance at which a marker of this size is still detected; ``bar`` (a
    tqdm bar) advances by one at each distance tried."""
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
        world.vehicles.state[0, 0:3] = pad + np.array([-distance, 0.0, height])
        if detector.detect(world.image(0, "front")) is not None:
            best = float(distance)
        if bar is not None:
            bar.update()
    return best


def marker_study(
    sizes_cm=tuple(THESIS_TABLE_4_1),
    camera: str = "ardrone",
    height: float = 1.0,
    step: float = 0.05,
    progress: bool = True,
) -> dict[int, float]:
    """The largest detection distance of each marker size, with a progress bar over every
    distance tried (its rate and time left)."""
    step = checks.positive_number("step", step)
    farthest = 15.0
    total = len(sizes_cm) * len(_distances(step, farthest))
    with tqdm(total=total, desc="marker-study", unit="view", disable=not progress) as bar:
        return {
            int(s): largest_distance(s / 100.0, camera, height, step, farthest, bar)
            for s in sizes_cm
        }


def marker_study_report(
    out: str | Path,
    camera: str = "ardrone",
    sizes_cm=tuple(THESIS_TABLE_4_1),
    step: float = 0.05,
    progress: bool = True,
) -> dict[int, float]:
    """Run the study and write ``marker_study.md``, ``.json`` and ``.png`` into ``out``,
    which is checked before the study starts; returns the study's result."""
    out = checks.output_folder("--out", out)
    result = marker_study(sizes_cm, camera, step=step, progress=progress)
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
