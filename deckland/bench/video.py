"""Writing frames (RGB uint8) as an mp4 or gif."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np


def write_video(path: str | Path, frames: list[np.ndarray], fps: float = 4.0) -> Path:
    """Write RGB frames to ``path``; the suffix chooses the format (.mp4 or .gif)."""
    path = Path(path)
    if not frames:
        raise ValueError("no frames to write")
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValueError(f"video file {str(path)!r} must end in .mp4 or .gif")
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(
            path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
        )
        return path
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise RuntimeError(f"OpenCV could not open an mp4 writer for {str(path)!r}; use .gif")
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    return path
