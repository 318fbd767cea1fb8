"""``deckland sea-states``: how much each sea state moves the deck, beside STANAG 4154.

For every ``usv-sea-state-N`` platform, many episodes (each its own sea) are sampled over
a long window; the figures are the deck's RMS heave, heave velocity, roll and pitch, the
ones a helicopter-deck operating limit is written in.
"""

from __future__ import annotations

import numpy as np

from deckland.sim.platforms import make_platform
from deckland.sim.waves import SEA_STATES
from deckland.sim.world import platform_deck_size

STANAG_4154_LIMITS = {"roll_deg": 2.5, "pitch_deg": 1.5, "heave_velocity": 1.0}
"""RMS limits of deck motion for landing on a ship (NATO STANAG 4154)."""


def deck_motion(
    state: int, episodes: int = 32, seconds: float = 900.0, dt: float = 0.2, seed: int = 0
) -> dict:
    """RMS deck heave (m), heave velocity (m/s), roll and pitch (°) of sea state ``state``,
    averaged over ``episodes`` seas of ``seconds`` each."""
    vessel = make_platform(f"usv-sea-state-{state}", episodes, platform_deck_size("usv"))
    vessel.reset(np.arange(episodes), np.random.default_rng(seed))
    times = np.arange(0.0, seconds, dt)
    heights, roll, pitch = [], [], []
    for t in times:
        position, rpy = vessel.pose(np.full(episodes, t))
        heights.append(position[:, 2])
        roll.append(rpy[:, 0])
        pitch.append(rpy[:, 1])
    heights = np.array(heights)
    velocity = np.diff(heights, axis=0) / dt
    hs, tp = SEA_STATES[state]
    return {
        "sea_state": state,
        "hs": hs,
        "tp": tp,
        "heave": float(np.sqrt(np.mean(heights.var(axis=0)))),
        "heave_velocity": float(np.sqrt(np.mean(velocity.var(axis=0)))),
        "roll_deg": float(np.degrees(np.sqrt(np.mean(np.array(roll).var(axis=0))))),
        "pitch_deg": float(np.degrees(np.sqrt(np.mean(np.array(pitch).var(axis=0))))),
    }


def sea_state_table(rows: list[dict]) -> str:
    """The figures as a markdown table, each beside its STANAG 4154 limit."""
    limits = STANAG_4154_LIMITS

    def flagged(row, key, digits):
        over = key in limits and row[key] > limits[key]
        return f"{row[key]:.{digits}f}" + (" (over)" if over else "")

    lines = [
        "| sea state | Hs (m) | Tp (s) | RMS heave (m) | RMS heave velocity (m/s) |"
        " RMS roll (°) | RMS pitch (°) |",
        "|---|---|---|---|---|---|---|",
        f"| STANAG 4154 limit | | | | {limits['heave_velocity']:.1f} |"
        f" {limits['roll_deg']:.1f} | {limits['pitch_deg']:.1f} |",
    ]
    for row in rows:
        lines.append(
            f"| {row['sea_state']} | {row['hs']:.2f} | {row['tp'] or '–'} | {row['heave']:.3f} |"
            f" {flagged(row, 'heave_velocity', 3)} | {flagged(row, 'roll_deg', 2)} |"
            f" {flagged(row, 'pitch_deg', 2)} |"
        )
    return "\n".join(lines) + "\n"
