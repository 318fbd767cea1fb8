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
    from deckland.sim.texture_sets import texture_names

    with pytest.raises(ValueError, match="textures is empty"):
        texture_names("")


def _scaled_folder(tmp_path: Path, scale: str, size: int = 200) -> Path:
    (tmp_path / "grass").mkdir()
    for name in ("grass/a.png", "grass/b.png", "sand-1.png"):
        cv2.imwrite(str(tmp_path / name), _photo(size))
    (tmp_path / "scale.toml").write_text(scale)
    return tmp_path


def _metres_across(texture) -> float:
    return texture.metres_per_texel * max(texture.image.shape[:2])


def test_a_scale_file_sets_the_ground_each_photograph_covers(tmp_path: Path):
    folder = _scaled_folder(
        tmp_path, 'metres = 4.0\n[files."grass/b.png"]\nmetres_per_pixel = 0.1\n'
    )
    (folder / "grass" / "scale.toml").write_text("metres = 25\n")
    covered = {t.name: _metres_across(t) for t in load_texture_folder(folder)}
    # The nearest folder default, a file's own entry above it, and the root's default.
    assert covered["grass/a"] == pytest.approx(25.0)
    assert covered["grass/b"] == pytest.approx(0.1 * 200)
    assert covered["sand/sand-1"] == pytest.approx(4.0)


def test_without_a_scale_file_each_photograph_covers_a_tile(tmp_path: Path):
    cv2.imwrite(str(tmp_path / "soil-1.png"), _photo(200))
    assert _metres_across(load_texture_folder(tmp_path)[0]) == pytest.approx(10.0)
    assert _metres_across(load_texture_folder(tmp_path, metres=30)[0]) == pytest.approx(30.0)


@pytest.mark.parametrize(
    "scale, problem",
    [
        ("metres = -2\n", "must be a positive, finite number"),
        ("metres = nan\n", "must be a positive, finite number"),
        ("metres = 'ten'\n", "is not a number"),
        ("metres = 5\nmetres_per_pixel = 0.1\n", "sets both metres and metres_per_pixel"),
        ("metre = 5\n", "unknown key 'metre'"),
        ('[files."grass/c.png"]\nmetres = 3\n', 'files."grass/c.png" names no image of the folder'),
        ('[files."grass/a.png".files]\nmetres = 3\n', "unknown key 'files'"),
        ("metres = [\n", "is not valid TOML"),
    ],
)
def test_a_scale_file_that_is_not_understood_is_refused_naming_it(tmp_path: Path, scale, problem):
    folder = _scaled_folder(tmp_path, scale)
    with pytest.raises(ValueError, match=problem) as error:
        load_texture_folder(folder)
    assert str(folder / "scale.toml") in str(error.value)


def test_a_textures_list_mixes_sets_names_and_photograph_folders(tmp_path: Path):
    from deckland.sim.texture_sets import get_texture, texture_names

    cv2.imwrite(str(tmp_path / "soil-1.png"), _photo(128))
    names = texture_names(["water-train", "grass-3", str(tmp_path)])
    assert names[:10] == [f"water-{i}" for i in range(1, 11)] and names[10] == "grass-3"
    assert get_texture(names[11]).name == "soil/soil-1"
    with pytest.raises(ValueError, match="unknown texture 'gras-3'"):
        texture_names(["train", "gras-3"])


def test_the_nearest_entry_for_a_file_wins_and_any_scale_file_beats_the_default(tmp_path: Path):
    folder = _scaled_folder(tmp_path, '[files."grass/a.png"]\nmetres = 40\n')
    (folder / "grass" / "scale.toml").write_text('[files."./a.png"]\nmetres = 7\n')
    covered = {t.name: _metres_across(t) for t in load_texture_folder(folder, metres=99)}
    assert covered["grass/a"] == pytest.approx(7.0)  # its own folder's entry, "./" and all
    assert covered["grass/b"] == pytest.approx(99.0)  # no entry, no folder default


def test_the_validation_waters_are_neither_training_nor_test_waters():
    from deckland.sim.texture_sets import get_texture, texture_names

    validation = texture_names("water-validation")
    assert len(validation) == len(set(validation)) == 10
    assert not set(validation) & set(texture_names("water-train") + texture_names("water-test"))
    # Each is its own procedural water, the same every time it is made.
    first = get_texture(validation[0]).image
    assert np.array_equal(first, get_texture(validation[0]).image)
    assert not np.array_equal(first, get_texture(validation[1]).image)
