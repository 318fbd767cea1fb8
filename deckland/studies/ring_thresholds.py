"""``deckland ring-thresholds``: the pad-ring detector's scores on the pad and off it.

The touchdown's camera check (``PadRingDetector``) calls a frame "pad" when its best ring
match scores above a threshold that rises with height. This study measures the scores
over the pad (the drone up to 0.9 m off its centre) and over bare ground beside it (4–10 m
away), on the training textures by default, so that the thresholds are set on
validation frames, never on test ones.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from deckland.classic.detector import PadRingDetector
from deckland.envs.tasks import TASKS


def ring_scores(
    textures: str = "train",
    platform: str = "static",
    height: float = 1.5,
    frames: int = 100,
    seed: int = 50_000,
) -> dict[str, np.ndarray]:
    """Best ring-match scores of ``frames`` frames over the pad and as many over bare
    ground, the camera ``height`` m above the deck."""
    env = gym.make(TASKS["descent"].env_id, textures=textures, platform=platform)
    detector = PadRingDetector()
    rng = np.random.default_rng(seed)
    scores: dict[str, list[float]] = {"pad": [], "ground": []}
    for k in range(frames):
        _, info = env.reset(seed=seed + k)
        pad = info["pad_position"]
        for where in scores:
            if where == "pad":
                dx, dy = rng.uniform(-0.9, 0.9, 2)
            else:
                angle, distance = rng.uniform(0, 2 * math.pi), rng.uniform(4.0, 10.0)
                dx, dy = distance * math.cos(angle), distance * math.sin(angle)
            position = [pad[0] + dx, pad[1] + dy, pad[2] + height]
            obs, info = env.reset(seed=seed + k, options={"uav_position": position})
            detector.offset(obs[-1], float(info["height_above_deck"]))
            scores[where].append(detector.score)
    return {where: np.array(values) for where, values in scores.items()}


def threshold_table(rows: list[dict]) -> str:
    """Per height: the lowest score on the pad, the highest off it, and the threshold the
    detector uses there."""
    lines = [
        "| height (m) | textures | platform | frames | lowest on the pad | highest off it |"
        " threshold used | on the pad missed | off it taken |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        pad, ground, threshold = row["pad"], row["ground"], row["threshold"]
        lines.append(
            f"| {row['height']:g} | {row['textures']} | {row['platform']} | {len(pad)} |"
            f" {pad.min():.2f} | {ground.max():.2f} | {threshold:.2f} |"
            f" {int(np.sum(pad < threshold))} | {int(np.sum(ground >= threshold))} |"
        )
    return "\n".join(lines) + "\n"


def threshold_study(textures: str = "train", frames: int = 100) -> list[dict]:
    """The scores at 1.5 m and 3 m, on a fixed deck and a rolling one."""
    detector = PadRingDetector()
    rows = []
    for height in (1.5, 3.0):
        for platform in ("static", "usv-roll-pitch"):
            land = "water-" + textures if platform.startswith("usv") else textures
            scores = ring_scores(land, platform, height, frames)
            rows.append(
                {
                    "height": height,
                    "textures": land,
                    "platform": platform,
                    "threshold": detector.threshold_at(height),
                    **scores,
                }
            )
    return rows
