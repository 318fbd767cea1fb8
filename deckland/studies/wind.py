"""How fast a hovering drone drifts in wind: with the velocity loop's integral term it
holds its place until its tilt reaches the cap; without it (``velocity_ki=0``) it settles
where its correction balances the drag (docs: simulator)."""

from __future__ import annotations

import numpy as np

from deckland import checks
from deckland.sim.vehicle import VehicleConfig, Vehicles
from deckland.sim.wind import MEAN, WindConfig


def hover_drift(
    speed: float,
    *,
    turbulence: bool = True,
    gusts: bool = True,
    drones: int = 32,
    seconds: float = 300.0,
    height: float = 20.0,
    config: VehicleConfig | None = None,
) -> dict[str, float]:
    """Measure how fast drones commanded to hover drift in a wind of ``speed`` m/s, without
    command noise or drift: their mean velocity along the mean wind over ``seconds`` after
    30 s of settling, its spread over the drones, the mean velocity across the wind, and
    how far they wander: the RMS horizontal distance from where they were after settling,
    sampled every second."""
    checks.positive_number("speed", speed)  # the drift is measured along the mean wind
    vehicles = Vehicles(
        drones,
        config,
        noise=False,
        drift=False,
        wind=WindConfig(speed, turbulence=turbulence, gusts=gusts),
    )
    index = np.arange(drones)
    start = np.tile([0.0, 0.0, height], (drones, 1))
    vehicles.reset(index, start, np.zeros(drones), np.arange(1, drones + 1, dtype=np.uint64))
    floor = np.full(drones, -1e3)  # no surface to meet, and no ground effect
    stop = np.zeros((drones, 4))
    vehicles.advance(stop, 30.0, floor)
    before = vehicles.position[:, :2].copy()
    squared = []
    for _ in range(round(seconds)):
        vehicles.advance(stop, 1.0, floor)
        squared.append(np.sum((vehicles.position[:, :2] - before) ** 2, axis=1))
    seconds = float(round(seconds))
    velocity = (vehicles.position[:, :2] - before) / seconds
    along_wind = vehicles.wind[:, MEAN] / speed
    along = np.sum(velocity * along_wind, axis=1)
    across = along_wind[:, 0] * velocity[:, 1] - along_wind[:, 1] * velocity[:, 0]
    return {
        "along": float(along.mean()),
        "along_spread": float(along.std()),
        "across": float(across.mean()),
        "wander": float(np.sqrt(np.mean(squared))),
    }
