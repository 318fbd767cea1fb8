"""How well the landing pad stands out from a ground texture in the search camera's image.

From 20 m the 1.485 m pad covers about 3.6 × 3.6 pixels of the 84 × 84 bottom camera: at
that size its black ring and cross blur into one grey blob, and what remains to find it
by is how much that blob's brightness differs from the ground around it. The figure here
is that difference divided by the spread of pad-sized patches of the same ground
elsewhere in the image — a signal-to-noise ratio. The land detection nets fail far more
often on grounds below :data:`LOW_VISIBILITY` (the figures are in the docs: shipped
models). Use it to check a texture set before training on it, or to read a benchmark's
per-texture figures: ``deckland pad-visibility --textures test``.

A low figure does not make the pad invisible: what the blur keeps of its ring and cross
is a few-pixel pattern that smooth grounds lack. :func:`pad_findability` — a matched
filter that knows the pad's look on that ground, one frame at a time — tells whether a
net's misses on a ground are a limit of what the camera sees or of what it learnt.
"""

from __future__ import annotations

import math

import cv2
import gymnasium as gym
import numpy as np

from deckland.envs.detection import DETECTION_ZONE
from deckland.envs.tasks import TASKS
from deckland.sim.markers import PAD_SIZE
from deckland.sim.texture_sets import texture_names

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
    env = gym.make(TASKS["detection"].env_id, textures=[texture], altitude=altitude)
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


def _highpass(frame: np.ndarray) -> np.ndarray:
    """The frame less its smooth part (σ 2.5 px): the dunes and shading of the ground go,
    the pad's few-pixel pattern stays."""
    frame = frame.astype(np.float32)
    return frame - cv2.GaussianBlur(frame, (0, 0), 2.5)


def pad_findability(
    texture: str,
    altitude: float = 20.0,
    template_views: int = 60,
    views: int = 100,
    seed: int = 0,
) -> float:
    """How often a matched filter that knows the pad's look on this very ground finds it.

    The template is the mean high-passed patch around the pad over ``template_views``
    frames of the task's own start poses (random yaws, so the cross averages out); on
    ``views`` other frames the (unnormalised: a faint patch that merely has the pad's shape
    should not win) cross-correlation's peak counts as found when it lies within 1.5 m of
    the pad — the trigger zone's half-side as a radius, a little stricter than the zone.
    One frame, no motion, no learning: an upper reference for what a single frame shows,
    and so for the detection task's success on that ground (the net sees four frames, but
    from the same spot).
    """
    env = gym.make(TASKS["detection"].env_id, textures=[texture], altitude=altitude)
    camera = env.unwrapped.core.world.cameras["bottom"]
    pad_pixels = pad_pixels_across(altitude, camera.hfov_deg, camera.width)
    pixels_per_metre = pad_pixels / PAD_SIZE
    half = max(2, math.ceil(pad_pixels))

    def frames(count: int, first_seed: int):
        for k in range(count):
            image, info = env.reset(seed=first_seed + k, options={"texture": texture})
            yield _highpass(image[-1]), np.asarray(info["pad_pixel"], float)

    patches = []
    for frame, (column, row) in frames(template_views, seed):
        c, r = int(round(column)), int(round(row))
        if half <= c < frame.shape[1] - half and half <= r < frame.shape[0] - half:
            patches.append(frame[r - half : r + half + 1, c - half : c + half + 1])
    if not patches:
        raise ValueError(f"the pad never lay inside the image on {texture!r}")
    template = np.mean(patches, axis=0).astype(np.float32)
    found = 0
    for frame, pad in frames(views, seed + 100_000):
        score = cv2.matchTemplate(frame, template, cv2.TM_CCOEFF)
        row, column = np.unravel_index(int(np.argmax(score)), score.shape)
        distance = np.hypot(column + half - pad[0], row + half - pad[1]) / pixels_per_metre
        found += distance <= DETECTION_ZONE
    env.close()
    return found / views


def visibility_table(textures="test", altitude: float = 20.0) -> dict[str, dict[str, float]]:
    """Per texture of an env ``textures`` argument: :func:`pad_visibility` and
    :func:`pad_findability`."""
    return {
        name: {
            "visibility": pad_visibility(name, altitude),
            "found": pad_findability(name, altitude),
        }
        for name in texture_names(textures)
    }
