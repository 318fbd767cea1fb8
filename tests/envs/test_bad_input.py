"""Bad input gets a ValueError that names the bad value and what is valid."""

from pathlib import Path

import gymnasium as gym
import numpy as np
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


@pytest.mark.parametrize("name", ["frame_hz", "range_hz"])
@pytest.mark.parametrize("rate", [-1, 0, 0.0, float("nan"), float("inf"), "2", True])
def test_frame_and_range_rates_must_be_positive_numbers(name, rate):
    """Issue 18, row 4: ``frame_hz=-1`` made every move loop for ever; 0 and NaN did too
    (or were taken as "no frames"). None alone means one per macro-step. The range
    finder's history rate (issue 16) follows the same rule."""
    with pytest.raises(ValueError, match=name) as error:
        gym.make(DETECTION, textures="single", **{name: rate})
    if isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate <= 0:
        assert f"{name} must be > 0" in str(error.value)
    env = gym.make(DETECTION, textures="single", **{name: None})
    env.reset(seed=0)
    assert len(env.unwrapped.core.frames[0]) == 1


def test_frame_hz_above_the_physics_rate_is_refused():
    with pytest.raises(ValueError, match="frame_hz=500.*physics_hz=100"):
        gym.make(DETECTION, textures="single", frame_hz=500)


NAN = float("nan")


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"textures": ""}, "names no texture set"),  # it read every image under the cwd
        ({"altitude": "20"}, "altitude must be a number"),
        ({"altitude": True}, "altitude must be a number"),
        ({"altitude_low": NAN}, "altitude_low"),
        ({"altitude_low": 1.0}, "altitude_low"),
        ({"altitude_low_share": NAN}, "altitude_low_share"),
        ({"altitude_low_share": -0.5}, "altitude_low_share"),
        ({"start_box": True}, "start_box"),
        ({"start_box": NAN}, "start_box"),
        ({"start_box": -1}, "start_box"),
        ({"texture_every": 0}, "texture_every must be >= 1"),
        ({"texture_every": 2.5}, "texture_every must be an integer"),
        ({"texture_every": True}, "texture_every must be an integer"),
        ({"settle_seconds": -1}, "settle_seconds"),
        ({"settle_seconds": 1e9}, "settle_seconds"),  # a macro-step of 30 years
        ({"physics_hz": 1e9}, "physics_hz"),
        ({"physics_hz": 50}, "physics_hz"),
        ({"marker_size": NAN}, "marker_size"),
        ({"marker_size": -0.3}, "marker_size"),
        ({"marker_size": 1e6}, "marker_size"),
        ({"platform": 3}, "platform must be a name"),
        ({"marker": None}, "marker must be a name"),
        ({"camera": ["qlab"]}, "camera must be a name"),
        ({"drift": "no"}, "drift must be True or False"),
        ({"randomize_images": 1}, "randomize_images must be True or False"),
        ({"range_finder": 6.0}, "range_finder must be a RangeFinder"),
        ({"barometer": "baro"}, "barometer must be a Barometer"),
    ],
)
def test_bad_env_arguments_name_the_argument(kwargs, says):
    """NaN, negative, out-of-range and wrongly typed constructor arguments are refused at
    construction, each with a message naming the argument (not a hang or a later crash)."""
    with pytest.raises(ValueError, match=says):
        gym.make(DETECTION, **{"textures": "single", **kwargs})


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"end_height": 1.0}, r"end_height=1.0 must be >= 1.5 m, the task's own end"),
        (
            {"end_height": 19.5},
            r"end_height=19.5 must be <= altitude - 1 = 19 m, .* raise altitude",
        ),
        ({"end_height": NAN}, "end_height"),
        ({"end_height": "12"}, "end_height must be a number"),
        ({"end_zone": 0.0}, r"end_zone=0.0 must be a half-side in \(0, 10\] m"),
        ({"end_zone": NAN}, "end_zone"),
    ],
)
def test_bad_descent_end(kwargs, says):
    with pytest.raises(ValueError, match=says):
        gym.make("deckland/VerticalDescent-v0", textures="single", **kwargs)


@pytest.mark.parametrize(
    "kwargs, says",
    [({"max_impact_speed": NAN}, "max_impact_speed"), ({"max_deck_tilt": True}, "max_deck_tilt")],
)
def test_bad_touchdown_limits(kwargs, says):
    with pytest.raises(ValueError, match=says):
        gym.make("deckland/Landing-v0", textures="single", **kwargs)


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"num_envs": 0}, "num_envs must be >= 1"),
        ({"num_envs": 2.5}, "num_envs must be an integer"),
        ({"num_envs": "4"}, "num_envs must be an integer"),
        ({"num_envs": 10**7}, "num_envs=10000000 must be at most"),
        ({"num_envs": 2, "max_episode_steps": 0}, "max_episode_steps must be >= 1"),
        ({"num_envs": 2, "max_episode_steps": NAN}, "max_episode_steps must be an integer"),
        ({"num_envs": 2, "render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_vector_env_arguments(kwargs, says):
    from deckland.envs import LandmarkDetectionVectorEnv

    with pytest.raises(ValueError, match=says):
        LandmarkDetectionVectorEnv(textures="single", **kwargs)


@pytest.mark.parametrize(
    "options, says",
    [
        ([("texture", "grass-1")], "reset options must be a dict"),
        ({"uav_position": ["a", "b", "c"]}, "3 finite numbers"),
        ({"uav_position": [[0, 0], 5, 5]}, "3 finite numbers"),
        ({"uav_yaw": True}, "radians"),
        ({3: 1, "a": 2}, "unknown reset option"),
    ],
)
def test_bad_reset_options_of_any_type(options, says):
    env = gym.make(DETECTION, textures="single")
    with pytest.raises(ValueError, match=says):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("seed", [-1, 2.5, "3", True])
def test_bad_seeds(seed):
    """A seed is an integer >= 0; gymnasium's own check raised its ``Error`` type."""
    env = gym.make(DETECTION, textures="single")
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    # A numpy integer is a seed like any other (gymnasium's check refused it).
    assert np.array_equal(env.reset(seed=np.int64(3))[0], env.reset(seed=3)[0])


def test_frames_during_moves_end_each_step_with_its_own_frame():
    """A frame rate that does not divide a move still ends each piece of the step with a
    frame, as the videos assume (their last frame is the step's)."""
    env = gym.make(DETECTION, textures="single", frame_hz=3.0)
    env.reset(seed=0)
    env.step(0)
    core = env.unwrapped.core
    assert np.allclose(core.trajectory[0][-1], core.world.uav_position[0])
    assert len(core.frames[0]) == 1 + 2 * 6  # a move of 2 s and a settle of 2 s, at 3 Hz
