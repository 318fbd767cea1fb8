"""Wind and ground effect: the air the drone flies in, and the surface under its rotors.

The wind at the drone is the sum of three parts, all in the world frame:

- a **mean wind** of ``speed`` m/s, horizontal and uniform with height, blowing towards
  a direction drawn per episode from the drone's seed;
- **Dryden turbulence**, low-altitude form of MIL-F-8785C §3.7.2 (MIL-HDBK-1797): along
  the mean wind (u), across it (v) and vertical (w), with the intensities and length
  scales of :func:`dryden_low_altitude` at the drone's height;
- **discrete gusts** along the mean wind, of the MIL-F-8785C §3.7.4 "1 − cos" shape
  (:func:`gust_speed`), starting at random times.

The air acts on the drone through linear rotor drag (``VehicleConfig.drag``), and the
surface under the rotors adds the ground effect of :func:`ground_effect` to the thrust;
both are applied inside the vehicle's compiled integrator (``deckland.sim.vehicle``),
which draws the random numbers from the drone's own counter-based stream.

Turbulence discretisation: each axis is a first-order Gauss–Markov process with the
Dryden variance σ² and correlation length L, seen at airspeed V through Taylor's frozen
field, i.e. correlation time τ = L / V. A unit-variance state η is advanced exactly over
a step dt, ``η ← a η + √(1 − a²) ε`` with ``a = exp(−V dt / L)``, and the wind is σ η:
its variance is σ² and its autocorrelation exp(−V |t| / L) whatever dt, and σ and L may
follow the height from one step to the next. The filters step every
``turbulence_period`` (0.04 s: every 4th physics step at 100 Hz) and hold their output
in between, which leaves the variance as it is and the autocorrelation within 0.1 % at
the lags that matter, for a quarter of the cost. The innovations ε are uniform with unit
variance (the drone's stream draws uniforms); the state sums many of them, so its excess
kurtosis is −1.2 (1 − a²) / (1 + a²): −0.16 at the shortest correlation time (10 ft in
10 m/s), −0.01 at 20 m in 6 m/s, where a Gaussian has 0. For the
longitudinal axis this is the Dryden spectrum itself; the lateral and vertical Dryden
spectra are second order (their 1 + 3(LΩ)² numerator), which this first-order form
replaces by the same variance and correlation length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

import deckland.checks as checks

FOOT = 0.3048
"""m: the specification's formulas take heights in feet."""
MAX_WIND = 20.0
"""m/s: the highest mean wind accepted; a drone whose tilt is capped at 0.5 rad cannot hold
its place in much more than 10 m/s already."""

# Columns of a drone's wind state, shape (n, WIND_STATE_SIZE).
MEAN = slice(0, 2)  # mean wind (x, y), m/s
ETA = 2  # 2, 3, 4: unit-variance Gauss–Markov states along u, v, w
GUST_X = 5  # m of air travelled into the current gust; negative: none under way
GUST_PEAK = 6  # v_m of the current gust, m/s
GUST_LENGTH = 7  # d_m of the current gust, m
GUST_WAIT = 8  # s until the next gust starts
AIR = 9  # 9, 10, 11: the air velocity at the drone at its last physics step, m/s
TURBULENCE = 12  # 12, 13, 14: the turbulence's part of it (world frame), held between steps
WIND_STATE_SIZE = 15


@dataclass(frozen=True)
class WindConfig:
    """The wind of a world (per-episode draws come from each drone's seed)."""

    speed: float = 0.0
    """Mean wind in m/s, taken as the wind at 20 ft (W20) and uniform with height; 0 is
    calm and leaves the vehicle model as it was without wind."""
    turbulence: bool = True
    """Add Dryden turbulence (intensities proportional to ``speed``)."""
    gusts: bool = True
    """Add discrete 1 − cos gusts along the mean wind."""
    gust_interval: float = 20.0
    """Mean seconds from the end of one gust to the start of the next (exponential)."""
    gust_peak: tuple[float, float] = (0.2, 0.4)
    """Range of a gust's peak v_m as a fraction of ``speed``: one to two σ_u of the
    low-altitude model near 20 ft, where σ_u ≈ 0.19 W20."""
    gust_length: tuple[float, float] = (5.0, 30.0)
    """Range of a gust's length d_m (m of air to its peak): at a few m/s it peaks within
    1–10 s, the time scale at which the drone's velocity loop answers."""
    min_airspeed: float = 1.0
    """m/s: floor on the airspeed that turns the turbulence's lengths into times (Taylor's
    frozen field has no meaning for a drone drifting with the air)."""
    turbulence_period: float = 0.04
    """s between two steps of the turbulence filters (held in between): its shortest
    correlation time, L_w / V at 10 ft and 10 m/s, is 0.3 s, eight periods."""

    def __post_init__(self) -> None:
        speed = checks.number("wind", self.speed, minimum=0.0)
        if speed > MAX_WIND:
            raise ValueError(f"wind must be at most {MAX_WIND:g} m/s, got {speed:g}")
        object.__setattr__(self, "speed", speed)  # a float, whatever number it was given as
        checks.positive_number("gust_interval", self.gust_interval)
        checks.positive_number("min_airspeed", self.min_airspeed)
        checks.positive_number("turbulence_period", self.turbulence_period)
        checks.number("gust_peak", self.gust_peak[0], minimum=0.0)
        # A gust of no length would divide by zero in its shape.
        checks.positive_number("gust_length", self.gust_length[0])
        for name in ("gust_peak", "gust_length"):
            low, high = getattr(self, name)
            if not checks.number(name, high) >= low:
                raise ValueError(f"{name} must be a range (low, high), got {(low, high)!r}")

    def packed(self) -> np.ndarray:
        """The parameters in the order the compiled loop reads them (after the vehicle's
        aerodynamic ones, see ``Vehicles``)."""
        return np.array(
            [
                self.speed,
                float(self.turbulence),
                float(self.gusts),
                self.gust_interval,
                *self.gust_peak,
                *self.gust_length,
                self.min_airspeed,
            ],
            dtype=np.float64,
        )


@njit(cache=True, inline="always")
def dryden_low_altitude(height: float, w20: float):
    """σ_u (= σ_v), σ_w (m/s) and L_u (= L_v), L_w (m) of the low-altitude Dryden model at
    ``height`` m for a 20-ft wind ``w20`` m/s (MIL-F-8785C §3.7.2.3, MIL-HDBK-1797):
    L_u = h / (0.177 + 0.000823 h)^1.2, L_w = h, σ_w = 0.1 W20,
    σ_u = σ_w / (0.177 + 0.000823 h)^0.4, h in feet, held within the model's 10–1000 ft."""
    h = min(max(height / FOOT, 10.0), 1000.0)
    f = 0.177 + 0.000823 * h
    f04 = math.exp(0.4 * math.log(f))  # one log and one exp give both powers
    sigma_w = 0.1 * w20
    return sigma_w / f04, sigma_w, h / (f04 * f04 * f04) * FOOT, h * FOOT


@njit(cache=True, inline="always")
def gust_speed(x: float, peak: float, length: float) -> float:
    """The gust at ``x`` m of air into it: MIL-F-8785C's v_m/2 (1 − cos(π x / d_m)) rising
    to v_m over d_m, then its mirror image back to 0 over the next d_m (0 outside)."""
    if x < 0.0 or x > 2.0 * length:
        return 0.0
    return 0.5 * peak * (1.0 - math.cos(math.pi * x / length))


@njit(cache=True, inline="always")
def ground_effect(height: float, radius: float) -> float:
    """Thrust in ground effect over thrust out of it, T_IGE / T_OGE = 1 / (1 − (R / 4z)²),
    for the rotor plane ``height`` m above the surface (Cheeseman & Bennett 1955); below
    z = R/2 the method-of-images formula diverges, so it is held at its value there, 4/3."""
    z = max(height, 0.5 * radius)
    r = radius / (4.0 * z)
    return 1.0 / (1.0 - r * r)


def steady_drift(
    speed: float,
    kp: float = 5.0,
    drag: float = 0.58,
    g: float = 9.81,
    ki: float = 0.0,
    max_tilt: float = 0.5,
) -> float:
    """The speed (m/s) at which a drone commanded to hover drifts downwind in a steady wind
    of ``speed`` blowing along its heading. With an integral term (``ki > 0``) the loop
    trims out the drag and holds its place until the tilt reaches its cap; beyond it, it
    drifts where the capped tilt's thrust, g tan(max_tilt), balances drag (speed - v).
    Without one it settles where g tan(kp v / g) balances the drag (solved by bisection)."""
    if ki > 0.0:
        return max(0.0, speed - g * math.tan(max_tilt) / drag)
    low, high = 0.0, speed
    for _ in range(60):
        v = 0.5 * (low + high)
        if g * math.tan(min(kp * v / g, max_tilt)) < drag * (speed - v):
            low = v
        else:
            high = v
    return 0.5 * (low + high)
