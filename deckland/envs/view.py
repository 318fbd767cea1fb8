"""The picture a person looks at: the camera image enlarged beside a top view."""

from __future__ import annotations

import math

import cv2
import numpy as np

VIEW_SIZE = 336


def top_view(
    pad_xy,
    pad_yaw,
    pad_size,
    uav_xy,
    uav_yaw,
    height,
    trajectory,
    *,
    zone: float | None = None,
    fov_deg: float = 81.0,
    size: int = VIEW_SIZE,
    span: float = 24.0,
) -> np.ndarray:
    """A map of drone and pad centred on the pad: north-up, x to the right, ``span`` m wide."""
    img = np.full((size, size, 3), 245, np.uint8)
    scale = size / span

    def px(p):
        return (
            int(round(size / 2 + (p[0] - pad_xy[0]) * scale)),
            int(round(size / 2 - (p[1] - pad_xy[1]) * scale)),
        )

    for m in range(-int(span), int(span) + 1, 2):
        a = int(size / 2 + m * scale)
        cv2.line(img, (a, 0), (a, size), (225, 225, 225), 1)
        cv2.line(img, (0, a), (size, a), (225, 225, 225), 1)
    # Camera footprint on the ground: what the bottom camera can see from this height.
    half = max(height, 0.0) * math.tan(math.radians(fov_deg) / 2)
    corners = [
        (
            uav_xy[0] + dx * math.cos(uav_yaw) - dy * math.sin(uav_yaw),
            uav_xy[1] + dx * math.sin(uav_yaw) + dy * math.cos(uav_yaw),
        )
        for dx, dy in ((half, half), (half, -half), (-half, -half), (-half, half))
    ]
    cv2.polylines(
        img, [np.array([px(c) for c in corners], np.int32)], True, (200, 170, 120), 1, cv2.LINE_AA
    )
    if zone is not None:
        z = zone * scale
        c = px(pad_xy)
        cv2.rectangle(
            img,
            (int(c[0] - z), int(c[1] - z)),
            (int(c[0] + z), int(c[1] + z)),
            (80, 180, 80),
            1,
            cv2.LINE_AA,
        )
    square = [
        (
            pad_xy[0] + dx * math.cos(pad_yaw) - dy * math.sin(pad_yaw),
            pad_xy[1] + dx * math.sin(pad_yaw) + dy * math.cos(pad_yaw),
        )
        for dx, dy in ((1, 1), (1, -1), (-1, -1), (-1, 1))
        for dx, dy in [(dx * pad_size / 2, dy * pad_size / 2)]
    ]
    cv2.fillConvexPoly(img, np.array([px(c) for c in square], np.int32), (40, 40, 40), cv2.LINE_AA)
    if len(trajectory) > 1:
        cv2.polylines(
            img,
            [np.array([px(p) for p in trajectory], np.int32)],
            False,
            (200, 80, 30),
            1,
            cv2.LINE_AA,
        )
    nose = (uav_xy[0] + 0.9 * math.cos(uav_yaw), uav_xy[1] + 0.9 * math.sin(uav_yaw))
    left = (uav_xy[0] + 0.5 * math.cos(uav_yaw + 2.5), uav_xy[1] + 0.5 * math.sin(uav_yaw + 2.5))
    right = (uav_xy[0] + 0.5 * math.cos(uav_yaw - 2.5), uav_xy[1] + 0.5 * math.sin(uav_yaw - 2.5))
    cv2.fillConvexPoly(
        img, np.array([px(nose), px(left), px(right)], np.int32), (30, 30, 220), cv2.LINE_AA
    )
    return img


def task_view(core, i: int) -> np.ndarray:
    """RGB image: the last camera frame enlarged, the top view, and a status line."""
    world = core.world
    frame = core.obs[i, -1]
    camera = cv2.resize(frame, (VIEW_SIZE, VIEW_SIZE), interpolation=cv2.INTER_NEAREST)
    camera = cv2.cvtColor(camera, cv2.COLOR_GRAY2BGR)
    info = core.info(i)
    _, rotation = world.pad_pose(np.array([i]))
    pad_yaw = math.atan2(rotation[0, 1, 0], rotation[0, 0, 0])
    zone = getattr(core, "zone", None)
    trajectory = [p[:2] for p in core.trajectory[i]]
    top = top_view(
        info["pad_position"][:2],
        pad_yaw,
        world.deck_texture.marker_size,
        info["uav_position"][:2],
        info["uav_yaw"],
        info["height_above_deck"],
        trajectory,
        zone=zone,
        fov_deg=world.cameras["bottom"].hfov_deg,
    )
    view = np.concatenate([camera, np.full((VIEW_SIZE, 4, 3), 255, np.uint8), top], axis=1)
    status = (
        f"step {info['steps']}  h {info['height_above_deck']:.1f} m  "
        f"d ({info['offset'][0]:+.1f}, {info['offset'][1]:+.1f}) m  "
        f"r {core.last_reward[i]:+.2f}" + ("  SUCCESS" if info["success"] else "")
    )
    bar = np.full((24, view.shape[1], 3), 255, np.uint8)
    cv2.putText(bar, status, (6, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (20, 20, 20), 1, cv2.LINE_AA)
    cv2.putText(
        bar,
        info["texture"][-28:],
        (view.shape[1] - 200, 17),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        (90, 90, 90),
        1,
        cv2.LINE_AA,
    )
    return cv2.cvtColor(np.concatenate([view, bar], axis=0), cv2.COLOR_BGR2RGB)
