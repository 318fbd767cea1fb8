"""Largest distance at which the fiducial detector finds the marker, against marker size.

As thesis table 4.1, on the simulated front camera: the drone hovers ``height`` above the
deck, level, facing the marker, and backs away in 5 cm steps; the figure is the
largest distance of a detection. (The marker lies flat on the deck, so it is seen at a
grazing angle from afar: a harder view than a marker facing the camera.)
"""

from __future__ import annotations

import numpy as np

from deckland.classic.detector import FiducialDetector
from deckland.sim.world import World, WorldConfig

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


def largest_distance(
    size_m: float,
    camera: str = "ardrone",
    height: float = 1.0,
    step: float = 0.05,
    farthest: float = 15.0,
) -> float:
    """The farthest distance at which a marker of this size is still detected."""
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
    for distance in np.arange(step, farthest, step):
        world.vehicles.state[0, 0:3] = pad + np.array([-distance, 0.0, height])
        if detector.detect(world.image(0, "front")) is not None:
            best = float(distance)
    return best


def marker_study(
    sizes_cm=tuple(THESIS_TABLE_4_1), camera: str = "ardrone", height: float = 1.0
) -> dict[int, float]:
    """The largest detection distance of each marker size."""
    return {int(s): largest_distance(s / 100.0, camera, height) for s in sizes_cm}


def marker_table(result: dict[int, float]) -> str:
    """The study as a markdown table beside the thesis's."""
    lines = ["| marker side [cm] | deckland [m] | thesis table 4.1 [m] |", "|---:|---:|---:|"]
    for size, distance in result.items():
        thesis = THESIS_TABLE_4_1.get(size)
        lines.append(f"| {size} | {distance:.2f} | {'' if thesis is None else f'{thesis:.2f}'} |")
    return "\n".join(lines) + "\n"
