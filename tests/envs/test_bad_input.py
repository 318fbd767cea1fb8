"""Bad input gets a ValueError that names the bad value and what is valid."""

from pathlib import Path

import gymnasium as gym
import pytest

import deckland  # noqa: F401
from deckland.sim.textures import load_texture_folder

DETECTION = "deckland/LandmarkDetection-v0"


@pytest.mark.parametrize(
    "kwargs, bad, valid",
    [
        ({"platform": "raft"}, "raft", "usv-roll-pitch"),
        ({"textures": "lava-3"}, "lava-3", "grass"),
        ({"textures": ["grass-1", "mud-2"]}, "mud-2", "asphalt"),
        ({"marker": "qr"}, "qr", "mbzirc"),
        ({"camera": "gopro"}, "gopro", "qlab"),
        ({"altitude": float("nan")}, "nan", "finite"),
        ({"altitude": 90.0}, "90", "(1.5, 45]"),
    ],
)
def test_bad_env_arguments(kwargs, bad, valid):
    with pytest.raises(ValueError) as error:
        gym.make(DETECTION, **kwargs)
    assert bad in str(error.value) and valid in str(error.value)


def test_empty_texture_folder(tmp_path: Path):
    (tmp_path / "notes.txt").write_text("no photographs here")
    with pytest.raises(ValueError, match="holds no images"):
        gym.make(DETECTION, textures=str(tmp_path))


def test_non_image_in_texture_folder(tmp_path: Path):
    (tmp_path / "grass-1.png").write_bytes(b"this is not a png")
    with pytest.raises(ValueError, match="not a readable image"):
        load_texture_folder(tmp_path)


def test_missing_texture_folder(tmp_path: Path):
    with pytest.raises(ValueError, match="does not exist"):
        gym.make(DETECTION, textures=str(tmp_path / "absent"))


@pytest.mark.parametrize(
    "options, bad, valid",
    [
        ({"uav_position": [0, 0, 90]}, "90", "0.2 <= z <= 50"),
        ({"uav_position": [70, 0, 10]}, "70", "|x|"),
        ({"uav_position": [0, 0]}, "[0, 0]", "3 finite"),
        ({"uav_position": [0, float("nan"), 10]}, "nan", "3 finite"),
        ({"uav_yaw": "north"}, "north", "radians"),
        ({"texture": "marble-1"}, "marble-1", "asphalt"),
        ({"altitude": 3}, "altitude", "uav_position"),
    ],
)
def test_bad_reset_options(options, bad, valid):
    env = gym.make(DETECTION, textures="single")
    with pytest.raises(ValueError) as error:
        env.reset(seed=0, options=options)
    assert bad in str(error.value) and valid in str(error.value)


def test_bad_action():
    env = gym.make(DETECTION, textures="single")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="trigger"):
        env.unwrapped.step(9)
