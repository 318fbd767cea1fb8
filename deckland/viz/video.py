"""Writing frames (RGB uint8) as an mp4 or gif."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from deckland.envs.base import agent_view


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


def film_episode(env, agent, seed: int):
    """Play one episode of ``env`` (made with ``render_mode="rgb_array"``) with ``agent``.

    Returns the rendered views (with ``frame_hz``, the frames taken during each move too),
    the ``info`` after reset and after every step, and the episode's return. Agents with
    an ``observe(readings)`` method (the hierarchy reads the range finder) get the drone's
    sensor readings (``agent_view``), as in evaluation.
    """
    obs, info = env.reset(seed=seed)
    agent.reset()
    observe = getattr(agent, "observe", None)
    if observe:
        observe(agent_view(info, agent))
    core = env.unwrapped.core
    views, infos, total = [env.render()], [info], 0.0
    while True:
        before = len(core.frames[0])
        obs, reward, terminated, truncated, info = env.step(agent.act(obs))
        if observe:
            observe(agent_view(info, agent))
        total += reward
        infos.append(info)
        # Show each frame taken during the move in place of the newest observation.
        for frame in core.frames[0][before:-1] if core.frame_hz else []:
            saved = core.obs[0, -1].copy()
            core.obs[0, -1] = frame
            views.append(env.render())
            core.obs[0, -1] = saved
        views.append(env.render())
        if terminated or truncated:
            return views, infos, total
