"""Videos: fps and the path are checked before any frame is written, an mp4 is H.264
where the encoder has it (else OpenCV's mp4v), the codec is told, and gifs still work."""

import math

import cv2
import numpy as np
import pytest
from PIL import Image

from deckland.viz import video
from deckland.viz.video import Video, write_video


def _frames(count: int = 6, h: int = 45, w: int = 61) -> list[np.ndarray]:
    """Odd-sized frames, which H.264's 4:2:0 sampling cannot take as they are."""
    return [np.full((h, w, 3), 30 * k, np.uint8) for k in range(count)]


def _fourcc(path) -> tuple[str, int]:
    capture = cv2.VideoCapture(str(path))
    try:
        assert capture.isOpened()
        code = int(capture.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode().lower()
        frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    finally:
        capture.release()
    return code, frames


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
@pytest.mark.parametrize(
    "fps, says",
    [(0, "fps must be > 0, got 0"), (-5, "fps must be > 0, got -5"), (math.nan, "finite")],
)
def test_a_bad_fps_is_refused_before_any_file_is_written(tmp_path, suffix, fps, says):
    path = tmp_path / f"clip{suffix}"
    with pytest.raises(ValueError, match=says):
        write_video(path, _frames(), fps=fps)
    assert list(tmp_path.iterdir()) == []


def test_a_gif_cannot_hold_frames_longer_than_655_s(tmp_path):
    with pytest.raises(ValueError, match="for a gif"):
        write_video(tmp_path / "slow.gif", _frames(), fps=1e-4)


def test_an_unwritable_or_misnamed_path_is_refused_before_writing(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("a file")
    with pytest.raises(ValueError, match="cannot be made"):
        write_video(taken / "clip.mp4", _frames())
    with pytest.raises(ValueError, match=r"must end in \.mp4 or \.gif"):
        write_video(tmp_path / "clip.avi", _frames())
    (tmp_path / "folder.mp4").mkdir()
    with pytest.raises(ValueError, match="is a folder"):
        write_video(tmp_path / "folder.mp4", _frames())
    # The check the CLI runs before it films an episode.
    with pytest.raises(ValueError, match="cannot be made"):
        video.check_video_path(taken / "clip.mp4")


def test_an_mp4_is_h264_with_imageio_ffmpeg(tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason="H.264 needs the video extra")
    if video.h264_encoder() is None:
        pytest.skip("this ffmpeg has no H.264 encoder")
    written = write_video(tmp_path / "clip.mp4", _frames(), fps=5)
    assert written == Video(tmp_path / "clip.mp4", "h264")
    assert str(written) == str(tmp_path / "clip.mp4")  # it stands for its path
    assert _fourcc(written) in {("h264", 6), ("avc1", 6)}
    assert list(tmp_path.iterdir()) == [tmp_path / "clip.mp4"]  # no temporary file left


def test_without_h264_an_mp4_falls_back_to_mp4v_and_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr(video, "h264_encoder", lambda: None)
    written = write_video(tmp_path / "clip.mp4", _frames(h=48, w=64), fps=5)
    assert written.codec == "mp4v"
    assert _fourcc(written) == ("fmp4", 6)


def test_without_imageio_there_is_no_h264_encoder(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_imageio(name, *args, **kwargs):
        if name.split(".")[0] in ("imageio", "imageio_ffmpeg"):
            raise ImportError(f"blocked in this test: {name}")
        return real_import(name, *args, **kwargs)

    video.h264_encoder.cache_clear()
    monkeypatch.setattr(builtins, "__import__", no_imageio)
    try:
        assert video.h264_encoder() is None
    finally:
        video.h264_encoder.cache_clear()


def test_a_gif_still_works_and_says_so(tmp_path):
    written = write_video(tmp_path / "clip.gif", _frames(), fps=4)
    assert written.codec == "gif"
    with Image.open(written) as gif:
        assert gif.n_frames == 6 and gif.info["duration"] == 250
