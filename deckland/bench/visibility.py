"""How well the landing pad stands out from a ground texture in the search camera's image.

From 20 m the 1.485 m pad covers about 3.6 × 3.6 pixels of the 84 × 84 bottom camera: at
that size its black ring and cross blur into one grey blob, and what remains to find it
by is how much that blob's brightness differs from the ground around it. The figure here
is that difference divided by the spread of pad-sized patches of the same ground
elsewhere in the image — a signal-to-noise ratio. Measured with the land detection net
(detection-multi, 280 validation episodes on the training textures): on the 14 training
textures below 1.5 it succeeds 0.41 of the time, on the 52 above 0.96; on the five test
textures below 1.5 (sand-12 at 0.2) 0.46, on the other 16 0.97. Use it to check a
texture set before training on it, or to read a benchmark's per-texture figures:
``deckland pad-visibility --textures test``.
"""

from __future__ import annotations

import math

import cv2
import gymnasium as gym
import numpy as np

import deckland  # noqa: F401  (registers the envs)
from deckland.sim.markers import PAD_SIZE
from deckland.sim.textures import texture_names

LOW_VISIBILITY = 1.5
"""Below this the land detection net mostly fails (see the module)."""


def pad_pixels_across(altitude: float, hfov_deg: float, width: int) -> float:
    """Side of the pad in pixels when the level camera looks straight down from
    ``altitude`` m."""
    footprint = 2.0 * altitude * math.tan(math.radians(hfov_deg) / 2.0)
    return PAD_SIZE / footprint * width


def pad_visibility(texture: str, altitude: float = 20.0, views: int = 6, seed: int = 0) -> float:
    """The pad's contrast with its surroundings over the ground's own spread at the pad's
    scale, averaged over ``views`` level views with the pad near the image centre."""
    env = gym.make("deckland/LandmarkDetection-v0", textures=[texture], altitude=altitude)
    camera = env.unwrapped.core.world.cameras["bottom"]
    side = max(2, round(pad_pixels_across(altitude, camera.hfov_deg, camera.width)))
    rng = np.random.default_rng(seed)
    ratios = []
    for k in range(views):
        dx, dy = rng.uniform(-0.5, 0.5, 2)
        image, info = env.reset(
            seed=seed + k,
            options={
                "uav_position": (dx, dy, altitude),
                "uav_yaw": float(rng.uniform(-math.pi, math.pi)),
                "texture": texture,
            },
        )
        frame = image[-1].astype(np.float64)
        column, row = (int(round(v)) for v in info["pad_pixel"])
        top, left = row - side // 2, column - side // 2
        pad = frame[top : top + side, left : left + side].mean()
        # The ground just around the pad: a band one pad-side wide.
        around = frame[top - side : top + 2 * side, left - side : left + 2 * side].copy()
        around[side : 2 * side, side : 2 * side] = np.nan
        local = np.nanmean(around)
        # The ground's spread at the pad's scale: pad-sized box means away from the pad.
        boxes = cv2.blur(frame, (side, side))
        away = np.ones(frame.shape, bool)
        away[top - 2 * side : top + 3 * side, left - 2 * side : left + 3 * side] = False
        spread = boxes[away].std()
        ratios.append(abs(pad - local) / max(spread, 1e-6))
    env.close()
    return float(np.mean(ratios))


def visibility_table(textures="test", altitude: float = 20.0) -> dict[str, float]:
    """:func:`pad_visibility` of every texture of an env ``textures`` argument."""
    return {name: pad_visibility(name, altitude) for name in texture_names(textures)}
