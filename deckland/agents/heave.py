"""Timing a touchdown to the deck's heave: predict the deck from its recent motion, and
land when the deck will be quiet as the drone meets it.

A hull in a narrow-banded sea heaves with a memory of several seconds, so an
autoregressive model fitted to the last minute of the deck's height predicts the next
seconds: the quiescent-period prediction of ship motion used for helicopter deck
landings (Triantafyllou et al. 1983). The deck's height comes from the drone's own range
finder while it hovers, its height held by the velocity loop: the deck's height relative
to the drone is minus the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeaveFit:
    """An autoregressive model of the deck's height on a uniform time grid, run forward
    from the last samples: ``height(t)`` and ``velocity(t)`` for times from the last
    sample on (earlier times read the last sample)."""

    dt: float
    coefficients: np.ndarray
    """AR weights of the last ``order`` heights (oldest first), then the intercept."""
    recent: np.ndarray
    """The last ``order`` heights on the grid, the newest at ``t_last``."""
    t_last: float

    def _run(self, steps: int) -> np.ndarray:
        order = len(self.recent)
        history = list(self.recent)
        for _ in range(steps):
            history.append(float(np.dot(self.coefficients[:-1], history[-order:])))
            history[-1] += float(self.coefficients[-1])
        return np.asarray(history[order - 1 :])  # the last sample, then the predictions

    def height(self, t) -> np.ndarray:
        ahead = np.maximum(np.asarray(t, np.float64) - self.t_last, 0.0) / self.dt
        path = self._run(int(np.ceil(np.max(ahead, initial=0.0))) + 1)
        return np.interp(ahead, np.arange(len(path)), path)

    def velocity(self, t) -> np.ndarray:
        t = np.asarray(t, np.float64)
        return (self.height(t + self.dt / 2) - self.height(t - self.dt / 2)) / self.dt


class HeavePredictor:
    """Fits the deck's recent heights and predicts them a few seconds ahead.

    ``add(t, height)`` stores one sample (seconds on the drone's clock, metres in any fixed
    frame); ``fit()`` resamples the last ``window`` seconds onto a grid of ``dt`` and fits
    an autoregressive model of ``memory`` seconds by least squares. An AR model of a
    narrow-banded heave predicts seconds ahead better than a fit of a few sinusoids: on
    sea state 4 (the docs give the figures) it is the one that beat holding the last
    height by a wide margin."""

    def __init__(
        self, window: float = 60.0, dt: float = 0.25, memory: float = 6.0, min_span: float = 20.0
    ) -> None:
        for name, value in (("window", window), ("dt", dt), ("memory", memory)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"HeavePredictor {name}={value!r} must be a positive number")
        if not memory < min_span <= window:
            raise ValueError("HeavePredictor needs memory < min_span <= window (seconds)")
        self.window, self.dt, self.min_span = window, dt, min_span
        self.order = max(2, round(memory / dt))
        self.reset()

    def reset(self) -> None:
        self.times: list[float] = []
        self.heights: list[float] = []

    def add(self, t: float, height: float) -> None:
        if not (math.isfinite(t) and math.isfinite(height)):
            return  # a dropped echo: no sample
        if self.times and t <= self.times[-1]:
            raise ValueError(f"heave samples must come in time order: {t} after {self.times[-1]}")
        self.times.append(float(t))
        self.heights.append(float(height))
        while self.times[0] < t - self.window:
            self.times.pop(0)
            self.heights.pop(0)

    @property
    def span(self) -> float:
        return self.times[-1] - self.times[0] if len(self.times) > 1 else 0.0

    def fit(self) -> HeaveFit | None:
        """The fit, or None while the samples span less than ``min_span`` seconds."""
        if self.span < self.min_span:
            return None
        grid = np.arange(self.times[-1], self.times[0], -self.dt)[::-1]
        z = np.interp(grid, self.times, self.heights)
        p = self.order
        lagged = np.stack([z[i : len(z) - p + i] for i in range(p)], 1)
        design = np.concatenate([lagged, np.ones((len(lagged), 1))], 1)
        coefficients = np.linalg.lstsq(design, z[p:], rcond=None)[0]
        return HeaveFit(self.dt, coefficients, z[-p:], float(grid[-1]))


def predicted_touchdown(
    fit: HeaveFit,
    start: float,
    descent_speed: float,
    drone_height: float = 0.0,
    horizon: float = 15.0,
) -> tuple[float, float]:
    """When and how hard a drone hovering at ``drone_height`` (in the fit's frame) meets
    the deck if it starts down at ``descent_speed`` at time ``start``: (seconds after
    ``start``, closing speed in m/s at contact, the deck's own motion counted)."""
    times = start + np.arange(0.0, horizon, 0.02)
    drone = drone_height - descent_speed * (times - start)
    below = np.flatnonzero(drone <= fit.height(times))
    if len(below) == 0:
        return horizon, descent_speed
    contact = times[below[0]]
    return float(contact - start), float(descent_speed + fit.velocity(contact))


def land_now(
    fit: HeaveFit | None,
    now: float,
    descent_speed: float,
    wait: float,
    max_impact_speed: float,
    margin: float = 0.8,
) -> bool:
    """Whether a hovering drone should start its touchdown now rather than hover ``wait``
    seconds more. The fit is of the deck's height relative to the hovering drone (minus
    the range finder's reading), so the drone sits at 0 in its frame. Now if no fit is
    ready (a calm deck needs none), if a touchdown now is predicted gentle (below
    ``margin`` × ``max_impact_speed``), or if waiting is predicted no gentler."""
    if fit is None:
        return True
    _, impact_now = predicted_touchdown(fit, now, descent_speed)
    if impact_now <= margin * max_impact_speed:
        return True
    later = [predicted_touchdown(fit, now + d, descent_speed)[1] for d in (wait, 2 * wait)]
    return impact_now <= min(later)
