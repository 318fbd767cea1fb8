"""Irregular seas and a small twin hull's response to them.

A sea state is a significant wave height Hs and a peak period Tp (the NATO / WMO code,
:data:`SEA_STATES`). Its JONSWAP (or Pierson–Moskowitz) spectrum is cut into bands; each
episode draws a frequency inside every band, a direction about a mean direction (cos²
spreading) and a phase, so that every episode is its own sea and the motion never
repeats within one. The water surface is the sum of those components
(:meth:`Sea.elevation`); the hull heaves, rolls and pitches through a linear response
(:func:`hull_response`): the surface averaged over its waterplane, the slope of a plank
fitted to the surface over its length and beam, each through a damped second-order
system at the hull's natural frequency. The model, its parameters and its sources are in
the docs (simulator page).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GRAVITY = 9.81

SEA_STATES: dict[int, tuple[float, float]] = {
    0: (0.0, 0.0),
    1: (0.05, 2.0),
    2: (0.3, 7.5),
    3: (0.88, 7.5),
    4: (1.88, 8.8),
    5: (3.25, 9.7),
    6: (5.0, 12.4),
}
"""Sea state code → (significant wave height Hs in m, peak period Tp in s): the mean Hs and
most probable modal period of the NATO open-ocean sea-state table (STANAG 4194; Lee &
Bales 1984); sea state 1's period, which the table leaves out, is a wind sea's 2 s."""

SPECTRA = ("jonswap", "pierson-moskowitz")


def jonswap(omega: np.ndarray, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """Wave spectrum S(ω) in m²·s/rad (one-sided) of the JONSWAP form, DNV-RP-C205 §3.5.5:
    a Pierson–Moskowitz spectrum of the same Hs and Tp times the peak enhancement γ
    (γ = 1 is Pierson–Moskowitz itself), normalised by A_γ = 1 − 0.287 ln γ."""
    if not (hs >= 0 and tp > 0 and gamma >= 1):
        raise ValueError(f"need Hs >= 0, Tp > 0 and gamma >= 1, got {hs}, {tp}, {gamma}")
    omega = np.asarray(omega, dtype=np.float64)
    wp = 2 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        pm = 5 / 16 * hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (omega / wp) ** -4.0)
        sigma = np.where(omega <= wp, 0.07, 0.09)
        peak = gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)
    spectrum = (1 - 0.287 * math.log(gamma)) * pm * peak
    return np.where(omega > 0, np.nan_to_num(spectrum), 0.0)


@dataclass(frozen=True)
class HullModel:
    """A Kingfisher-sized catamaran (the thesis's vessel) as a linear response model.

    Natural frequencies from the hydrostatic restoring and the mass with added mass
    (two 1.35 × 0.2 m pontoons 0.78 m apart, 29 kg): heave ≈ 8.6 rad/s, roll and pitch
    ≈ 11 rad/s, far above the waves' frequencies, so in long waves the hull follows the
    surface; damping ratios are typical of small hulls. The docs give the derivation.
    """

    length: float = 1.35
    beam: float = 0.98
    draft: float = 0.075
    """m: 29 kg over ρ and the two pontoons' waterplane (about 0.38 m²)."""
    heave_frequency: float = 8.6
    roll_frequency: float = 11.0
    pitch_frequency: float = 11.5
    heave_damping: float = 0.15
    roll_damping: float = 0.10
    pitch_damping: float = 0.15


def _second_order(omega_e: np.ndarray, natural: float, damping: float) -> np.ndarray:
    """The complex gain of a damped oscillator driven at ``omega_e`` (1 at ω → 0)."""
    r = omega_e / natural
    return 1.0 / (1.0 - r**2 + 2j * damping * r)


def _averaged(x: np.ndarray) -> np.ndarray:
    """sin x / x: a cosine wave's mean over a length 2x/k (the waterplane's filter)."""
    return np.sinc(x / math.pi)


def _plank_slope(x: np.ndarray) -> np.ndarray:
    """3 (sin x − x cos x) / x³: the slope of the least-squares line through a cosine wave
    over a length 2x/k, over the wave's own slope (1 at x → 0)."""
    x = np.asarray(x, dtype=np.float64)
    small = np.abs(x) < 1e-3
    safe = np.where(small, 1.0, x)
    value = 3 * (np.sin(safe) - safe * np.cos(safe)) / safe**3
    return np.where(small, 1.0 - x**2 / 10, value)


def hull_response(
    k: np.ndarray, relative_direction: np.ndarray, omega_e: np.ndarray, hull: HullModel
) -> dict[str, np.ndarray]:
    """Complex heave, roll and pitch per metre of wave amplitude for waves of wavenumber
    ``k`` coming at ``relative_direction`` (rad, 0: travelling along the bow) and met at
    the encounter frequency ``omega_e``.

    Heave: the elevation averaged over the waterplane, reduced with depth by e^(−kT)
    (Smith), through the heave oscillator. Roll and pitch: the slope of a plank fitted to
    the surface across the beam and along the length, through their oscillators. The
    slopes lag the elevation by a quarter period, hence the factor −i.
    """
    along = k * np.cos(relative_direction)
    across = k * np.sin(relative_direction)
    elevation = (
        _averaged(along * hull.length / 2)
        * _averaged(across * hull.beam / 2)
        * np.exp(-k * hull.draft)
    )
    heave = elevation * _second_order(omega_e, hull.heave_frequency, hull.heave_damping)
    # Pitch is positive bow down (deckland.sim.geometry), so it follows minus the slope.
    pitch = (
        1j
        * along
        * _plank_slope(along * hull.length / 2)
        * _averaged(across * hull.beam / 2)
        * _second_order(omega_e, hull.pitch_frequency, hull.pitch_damping)
    )
    roll = (
        -1j
        * across
        * _plank_slope(across * hull.beam / 2)
        * _averaged(along * hull.length / 2)
        * _second_order(omega_e, hull.roll_frequency, hull.roll_damping)
    )
    return {"heave": heave, "roll": roll, "pitch": pitch}


def _cos2_quantiles(u: np.ndarray) -> np.ndarray:
    """Directions (rad about the mean) of cos² spreading, D(θ) = (2/π) cos² θ on |θ| ≤ π/2,
    at probabilities ``u`` (inverse CDF by interpolation)."""
    theta = np.linspace(-math.pi / 2, math.pi / 2, 513)
    cdf = (theta + np.sin(theta) * np.cos(theta)) / math.pi + 0.5
    return np.interp(u, cdf, theta)


class Sea:
    """``n`` independent seas of one sea state, each redrawn in :meth:`reset`."""

    def __init__(
        self,
        n: int,
        state: int,
        components: int = 48,
        spectrum: str = "jonswap",
        gamma: float = 3.3,
    ) -> None:
        if state not in SEA_STATES:
            raise ValueError(
                f"unknown sea state {state!r}; valid: {', '.join(map(str, SEA_STATES))}"
            )
        if spectrum not in SPECTRA:
            raise ValueError(f"unknown wave spectrum {spectrum!r}; valid: {', '.join(SPECTRA)}")
        if components < 32:
            raise ValueError(f"components={components}: use at least 32 so the sea does not repeat")
        self.n = n
        self.state = state
        self.hs, self.tp = SEA_STATES[state]
        self.gamma = 1.0 if spectrum == "pierson-moskowitz" else gamma
        if self.hs > 0:
            wp = 2 * math.pi / self.tp
            # Bands from half to four times the peak frequency hold all but ~0.5 % of the
            # energy; each band's amplitude is its energy, whatever frequency it draws.
            edges = np.linspace(0.5 * wp, 4.0 * wp, components + 1)
            fine = np.linspace(edges[0], edges[-1], 64 * components + 1)
            density = jonswap(fine, self.hs, self.tp, self.gamma)
            cumulative = np.concatenate(
                [[0.0], np.cumsum((density[1:] + density[:-1]) / 2 * np.diff(fine))]
            )
            energy = np.diff(np.interp(edges, fine, cumulative))
            self.band_edges = edges
            self.amplitude = np.sqrt(2 * energy)
        else:
            self.band_edges = np.zeros(1)
            self.amplitude = np.zeros(0)
        m = len(self.amplitude)
        self.omega = np.zeros((n, m))
        self.k = np.zeros((n, m))
        self.direction = np.zeros((n, m))
        self.phase = np.zeros((n, m))
        self.mean_direction = np.zeros(n)

    STATE = ("omega", "k", "direction", "phase", "mean_direction")

    def reset(self, index: np.ndarray, rng: np.random.Generator) -> None:
        """New seas for ``index``: a mean direction, and per component a frequency inside
        its band, a direction (cos² about the mean) and a phase."""
        k, m = len(index), len(self.amplitude)
        self.mean_direction[index] = rng.uniform(-math.pi, math.pi, k)
        if m == 0:
            return
        low, width = self.band_edges[:-1], np.diff(self.band_edges)
        omega = low + width * rng.random((k, m))
        self.omega[index] = omega
        self.k[index] = omega**2 / GRAVITY  # deep water
        spread = _cos2_quantiles(rng.random((k, m)))
        self.direction[index] = self.mean_direction[index, None] + spread
        self.phase[index] = rng.uniform(0, 2 * math.pi, (k, m))

    def elevation(self, points: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The water's height (m) at world points (n, ≥2) of each sea at times t (n,)."""
        if len(self.amplitude) == 0:
            return np.zeros(len(points))
        x, y = points[:, 0:1], points[:, 1:2]
        along = x * np.cos(self.direction) + y * np.sin(self.direction)
        phase = self.omega * np.asarray(t)[:, None] - self.k * along + self.phase
        return np.sum(self.amplitude * np.cos(phase), axis=1)
