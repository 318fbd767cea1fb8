"""Writing frames (RGB uint8) as an mp4 or gif.

An mp4 is H.264 (what browsers play) when imageio and imageio-ffmpeg are installed (the
``video`` extra) and their ffmpeg has an H.264 encoder, else OpenCV's MPEG-4 (``mp4v``).
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from deckland import checks, files
from deckland.envs.base import agent_view, check_control

VIDEO_SUFFIXES = (".mp4", ".gif")
H264_ENCODERS = ("libx264", "libopenh264")
"""ffmpeg's H.264 encoders, the first it has is used."""
GIF_LONGEST_FRAME_MS = 655_350
"""A gif stores each frame's delay in hundredths of a second, in 16 bits."""


@dataclass(frozen=True)
class Video:
    """A written video: its path and the codec it was encoded with (``h264``, ``mp4v`` or
    ``gif``). It stands for its path where a path is expected (``str``, ``os.fspath``)."""

    path: Path
    codec: str

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return str(self.path)


def check_video_path(path: str | Path, name: str = "video") -> Path:
    """``path`` as a writable .mp4 or .gif file, checked before any frame is filmed."""
    return checks.output_file(name, path, VIDEO_SUFFIXES)


def check_fps(fps, suffix: str = ".mp4", name: str = "fps") -> float:
    """``fps`` as a finite number > 0 (and, for a gif, one whose frame delay a gif can store)."""
    fps = checks.positive_number(name, fps)
    if suffix == ".gif" and 1000.0 / fps > GIF_LONGEST_FRAME_MS:
        raise ValueError(
            f"{name} must be >= {1000.0 / GIF_LONGEST_FRAME_MS:.4f} for a gif (a gif frame lasts"
            f" at most {GIF_LONGEST_FRAME_MS / 1000:g} s), got {fps:g}"
        )
    return fps


@lru_cache(maxsize=1)
def h264_encoder() -> str | None:
    """The H.264 encoder of imageio-ffmpeg's ffmpeg, or None without imageio, imageio-ffmpeg
    or such an encoder."""
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        listed = subprocess.run(
            [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-encoders"],
            capture_output=True,
            text=True,
            timeout=60,
        ).stdout
    except (OSError, RuntimeError, subprocess.SubprocessError):
        return None  # no ffmpeg binary found or runnable
    encoders = {line.split()[1] for line in listed.splitlines() if len(line.split()) > 1}
    return next((e for e in H264_ENCODERS if e in encoders), None)


def _even(frame: np.ndarray) -> np.ndarray:
    """``frame`` padded (edge pixels repeated) to even sides, as H.264's 4:2:0 needs."""
    h, w = frame.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return frame
    return np.pad(frame, ((0, h % 2), (0, w % 2)) + ((0, 0),) * (frame.ndim - 2), mode="edge")


def _write_h264(path: Path, frames: list[np.ndarray], fps: float, encoder: str) -> None:
    import imageio.v2 as imageio

    writer = imageio.get_writer(
        path,
        format="FFMPEG",
        fps=fps,
        codec=encoder,
        pixelformat="yuv420p",
        quality=None,
        macro_block_size=1,
        ffmpeg_log_level="error",
        # faststart puts the index first, so a browser starts playing before the end loads.
        output_params=["-crf", "20", "-movflags", "+faststart"],
    )
    try:
        for frame in frames:
            writer.append_data(_even(np.ascontiguousarray(frame)))
    finally:
        writer.close()


def _write_mp4v(path: Path, frames: list[np.ndarray], fps: float) -> None:
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise ValueError(f"OpenCV could not open an mp4 writer for {str(path)!r}; use .gif")
    try:
        for frame in frames:
            writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()


def write_video(path: str | Path, frames: list[np.ndarray], fps: float = 4.0) -> Video:
    """Write RGB frames to ``path``, atomically; the suffix chooses the format (.mp4 or
    .gif). Returns the :class:`Video` written: its path and its codec."""
    path = check_video_path(path)
    suffix = path.suffix.lower()
    fps = check_fps(fps, suffix)
    if not frames:
        raise ValueError("no frames to write")
    with files.atomic_path(path) as staged:
        if suffix == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in frames]
            images[0].save(
                staged,
                save_all=True,
                append_images=images[1:],
                duration=round(1000 / fps),
                loop=0,
            )
            codec = "gif"
        elif (encoder := h264_encoder()) is not None:
            _write_h264(staged, frames, fps, encoder)
            codec = "h264"
        else:
            _write_mp4v(staged, frames, fps)
            codec = "mp4v"
    return Video(path, codec)


def film_episode(env, agent, seed: int):
    """Play one episode of ``env`` (made with ``render_mode="rgb_array"``) with ``agent``.

    Returns the rendered views (with ``frame_hz``, the frames taken during each move too),
    the ``info`` after reset and after every step, and the episode's return. Agents with
    an ``observe(readings)`` method (the hierarchy reads the range finder) get the drone's
    sensor readings (``agent_view``), as in evaluation.
    """
    check_control(agent, env, env.spec.id if env.spec is not None else type(env).__name__)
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
