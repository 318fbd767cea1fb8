"""Photograph folders: a truncated, unreadable or tiny image is refused, naming the file."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from deckland.sim.textures import MIN_PHOTO_PIXELS, load_texture_folder


def _photo(size: int = 256) -> np.ndarray:
    """A textured colour image (a flat one compresses too well to cut in half usefully)."""
    rng = np.random.default_rng(0)
    return cv2.resize(rng.integers(0, 255, (32, 32, 3), dtype=np.uint8), (size, size))


@pytest.mark.parametrize("suffix", [".jpg", ".png"])
def test_a_truncated_image_is_refused_naming_the_file(tmp_path: Path, suffix):
    data = cv2.imencode(suffix, _photo())[1].tobytes()
    (tmp_path / f"grass-1{suffix}").write_bytes(data)
    assert len(load_texture_folder(tmp_path)) == 1  # whole, it loads
    cut = tmp_path / f"grass-2{suffix}"
    cut.write_bytes(data[: len(data) // 2])  # as a download cut off half way
    with pytest.raises(ValueError, match="truncated") as error:
        load_texture_folder(tmp_path)
    assert str(cut) in str(error.value) and "download it again, or remove it" in str(error.value)


def test_a_tiny_image_is_refused_naming_the_file(tmp_path: Path):
    tiny = tmp_path / "sand-1.png"
    cv2.imwrite(str(tiny), _photo(3))
    with pytest.raises(ValueError) as error:
        load_texture_folder(tmp_path)
    message = str(error.value)
    assert str(tiny) in message and "3 × 3 px" in message
    assert f"at least {MIN_PHOTO_PIXELS} px a side" in message and "use a larger one" in message
    cv2.imwrite(str(tiny), _photo(MIN_PHOTO_PIXELS))
    assert load_texture_folder(tmp_path)[0].image.shape[:2] == (64, 64)


def test_a_file_that_is_no_image_is_still_refused(tmp_path: Path):
    (tmp_path / "soil-1.jpg").write_bytes(b"\xff\xd8 not really a jpeg")
    with pytest.raises(ValueError, match="soil-1.jpg' is not a readable image"):
        load_texture_folder(tmp_path)


def test_an_empty_textures_name_is_refused_not_read_as_the_working_folder():
    from deckland.sim.textures import texture_names

    with pytest.raises(ValueError, match="textures is empty"):
        texture_names("")
