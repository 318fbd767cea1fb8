"""The task rules: every reward and termination case of the three tasks, placed with
reset(options=)."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401
from deckland.envs.tasks import DescentAction, DetectionAction, LandingAction

QUIET = {"textures": "single", "drift": False, "command_noise": False}


def _env(env_id, **kwargs):
    return gym.make(env_id, **{**QUIET, **kwargs})


def _place(env, x, y, height, yaw=0.0):
    obs, info = env.reset(seed=0, options={"uav_position": [x, y, 0.01 + height], "uav_yaw": yaw})
    assert np.allclose(info["uav_position"], [x, y, 0.01 + height])
    return info


@pytest.mark.parametrize(
    "x, y, reward, success",
    [
        (0.5, -0.7, 1.0, True),  # inside the 1.5 m target zone
        (1.4, 1.4, 1.0, True),  # inside, near the corner
        (2.5, 0.0, -1.0, False),  # outside
        (0.0, -1.8, -1.0, False),  # outside
    ],
)
def test_detection_trigger(x, y, reward, success):
    env = _env("deckland/LandmarkDetection-v0")
    _place(env, x, y, 20.0)
    _, r, terminated, truncated, info = env.step(DetectionAction.TRIGGER)
    assert (r, terminated, truncated, info["success"]) == (reward, True, False, success)


def test_detection_move_costs_and_time_limit():
    env = _env("deckland/LandmarkDetection-v0")
    _place(env, 5.0, 5.0, 20.0)
    for step in range(1, 21):
        # forward, backward, ...
        _, r, terminated, truncated, info = env.step(DetectionAction(step % 2))
        assert r == pytest.approx(-0.01) and not terminated
        assert truncated == (step == 20)
    assert info["success"] is False


def test_detection_forward_moves_about_one_metre_along_heading():
    env = _env("deckland/LandmarkDetection-v0")
    info0 = _place(env, 3.0, 3.0, 20.0, yaw=np.pi / 2)
    _, _, _, _, info = env.step(DetectionAction.FORWARD)
    moved = info["uav_position"] - info0["uav_position"]
    assert abs(moved[1] - 1.0) < 0.2 and abs(moved[0]) < 0.05


@pytest.mark.parametrize(
    "x, y, reward, success",
    [
        (0.3, -0.4, 1.0, True),
        (1.2, 0.0, -1.0, False),
        (0.0, 0.9, -1.0, False),
    ],
)
def test_descent_reaching_the_end_height(x, y, reward, success):
    env = _env("deckland/VerticalDescent-v0")
    _place(env, x, y, 2.3)
    # Descend ≈ 1 m: to ≈ 1.3 m above deck.
    _, r, terminated, truncated, info = env.step(DescentAction.DESCEND)
    assert info["height_above_deck"] <= 1.5
    assert (r, terminated, truncated, info["success"]) == (reward, True, False, success)


def test_descent_high_up_continues_and_times_out():
    env = _env("deckland/VerticalDescent-v0")
    _place(env, 0.0, 0.0, 15.0)
    _, r, terminated, _, _ = env.step(DescentAction.DESCEND)
    assert r == pytest.approx(-0.01) and not terminated
    for step in range(2, 41):
        _, r, terminated, truncated, info = env.step(DescentAction(step % 2))
    assert truncated and not terminated and info["success"] is False


@pytest.mark.parametrize(
    "x, height, reward, done",
    [
        (1.2, 12.8, 1.0, True),  # reaches 12 m inside the 1.5 m end zone
        (2.0, 12.8, -1.0, True),  # reaches it outside
        (0.0, 15.0, -0.01, False),  # still above it
    ],
)
def test_descent_with_a_higher_end_ends_there(x, height, reward, done):
    """A centring stage: end_height and end_zone move the descent's end up and widen it."""
    env = _env("deckland/VerticalDescent-v0", end_height=12.0, end_zone=1.5)
    _place(env, x, 0.0, height)
    _, r, terminated, _, info = env.step(DescentAction.DESCEND)
    assert (r, terminated, info["success"]) == (pytest.approx(reward), done, reward > 0)


def test_descent_with_a_higher_end_starts_above_it():
    env = _env("deckland/VerticalDescent-v0", end_height=12.0)
    heights = [env.reset(seed=seed)[1]["height_above_deck"] for seed in range(40)]
    assert min(heights) >= 12.9 and max(heights) > 18.0


@pytest.mark.parametrize("platform", ["static", "usv-static", "usv-roll-pitch"])
def test_landing_touchdown_on_pad(platform):
    env = _env("deckland/Landing-v0", platform=platform)
    _, info = env.reset(seed=2, options={"uav_yaw": 0.0})
    pad = info["pad_position"]
    env.reset(seed=2, options={"uav_position": [pad[0], pad[1], pad[2] + 4.0]})
    _, r, terminated, truncated, info = env.step(LandingAction.LAND)
    assert (r, terminated, truncated, info["success"]) == (1.0, True, False, True)
    assert abs(info["height_above_deck"] - 0.1) < 0.05  # resting on its legs


def _over_the_pad(height, **kwargs):
    env = _env("deckland/Landing-v0", **kwargs)
    _, info = env.reset(seed=2)
    pad = info["pad_position"]
    env.reset(seed=2, options={"uav_position": [pad[0], pad[1], pad[2] + height]})
    return env


def test_a_gentle_touchdown_lands_and_a_hard_one_on_the_same_spot_does_not():
    """The land action meets the pad at its 0.5 m/s; a drone dropped (rotors off) from
    0.115 m above its resting height meets it at √(2 g h) ≈ 1.5 m/s: over the 1.0 m/s limit."""
    gentle = _over_the_pad(3.0)
    _, reward, terminated, _, info = gentle.step(LandingAction.LAND)
    assert info["impact_speed"] == pytest.approx(0.5, abs=0.1)
    assert (reward, terminated, info["success"]) == (1.0, True, True)
    assert info["touchdown_tilt"] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.abs(info["touchdown_offset"]) < 0.74)

    hard = _over_the_pad(0.1 + 0.115)
    hard.unwrapped.core.world.vehicles.motors[0] = False  # a cut-off: it drops
    _, reward, terminated, _, info = hard.step(LandingAction.LAND)
    assert info["impact_speed"] == pytest.approx(1.5, abs=0.15)
    assert (reward, terminated, info["success"]) == (-1.0, True, False)
    assert info["touchdown_on_pad"]  # on the marker: it failed by its speed alone


def test_the_touchdown_limits_are_settings():
    strict = _over_the_pad(3.0, max_impact_speed=0.3)
    _, reward, _, _, info = strict.step(LandingAction.LAND)
    assert (reward, info["success"]) == (-1.0, False)  # 0.5 m/s is too hard for 0.3
    with pytest.raises(ValueError, match="max_deck_tilt"):
        _env("deckland/Landing-v0", max_deck_tilt=0.0)
    with pytest.raises(ValueError, match="max_impact_speed"):
        _env("deckland/Landing-v0", max_impact_speed=float("nan"))


def test_a_steep_deck_turns_a_touchdown_into_a_failure():
    env = _over_the_pad(3.0, platform="usv-roll-pitch", max_deck_tilt=0.5)
    _, reward, terminated, _, info = env.step(LandingAction.LAND)
    assert terminated and info["touchdown_tilt"] > 0.5
    assert (reward, info["success"]) == (-1.0, False)


def test_the_touchdown_figures_are_in_info_only_after_a_touchdown():
    env = _over_the_pad(3.0)
    _, _, _, _, info = env.step(LandingAction.STOP)
    assert not {"impact_speed", "touchdown_tilt", "touchdown_offset"} & set(info)
    envs = gym.make_vec(
        "deckland/Landing-v0", num_envs=2, vectorization_mode="vector_entry_point", **QUIET
    )
    envs.reset(seed=0)
    _, _, _, _, infos = envs.step(np.array([LandingAction.STOP, LandingAction.STOP]))
    assert not infos["_impact_speed"].any() and np.all(infos["impact_speed"] == 0.0)


def test_landing_off_the_pad_fails():
    env = _env("deckland/Landing-v0", platform="usv-static")
    _, info = env.reset(seed=1)
    pad = info["pad_position"]
    env.reset(seed=1, options={"uav_position": [pad[0] + 3.0, pad[1], 3.0]})
    _, r, terminated, _, info = env.step(LandingAction.LAND)
    assert (r, terminated, info["success"]) == (-1.0, True, False)
    assert info["uav_position"][2] < 0.2  # in the water beside the vessel


def test_landing_timeout():
    env = _env("deckland/Landing-v0")
    _place(env, 4.0, 4.0, 20.0)
    for _step in range(1, 81):
        _, r, terminated, truncated, info = env.step(LandingAction.STOP)  # hover in place
        assert not terminated
    assert truncated and info["success"] is False


def test_info_keys_always_present():
    env = _env("deckland/Landing-v0")
    _, info = env.reset(seed=0)
    keys = {
        "uav_position",
        "uav_yaw",
        "pad_position",
        "offset",
        "height_above_deck",
        "texture",
        "success",
    }
    assert keys <= set(info)
    _, _, _, _, info = env.step(LandingAction.FORWARD)
    assert keys <= set(info)
    assert np.allclose(info["offset"], info["pad_position"] - info["uav_position"])


def test_continuous_landing_descends_onto_the_pad():
    env = _env("deckland/LandingContinuous-v0")
    _place(env, 0.1, -0.1, 1.2)
    assert env.action_space.shape == (4,)
    for _ in range(10):
        _, r, terminated, _, info = env.step(np.array([0.0, 0.0, -1.0, 0.0], np.float32))
        if terminated:
            break
    assert (r, terminated, info["success"]) == (1.0, True, True)
    with pytest.raises(ValueError, match="in \\[-1, 1\\]"):
        env.unwrapped.step(np.array([0.0, 3.0], np.float32))


@pytest.mark.parametrize("along, landed", [(-0.65, True), (1.0, False)])
def test_a_touchdown_is_judged_where_it_came_down_not_where_the_deck_has_moved_by_the_end(
    along, landed
):
    """A drone that touches down on the trailing edge of a driving robot's pad lands,
    though the rest of its 4 s step leaves it (resting, the robot driving on) beside the
    pad; one that touches down just ahead of the pad fails, though the pad then drives
    under it."""
    env = _env("deckland/LandingContinuous-v0", platform="ugv-straight")
    _, info = env.reset(seed=2)
    world = env.unwrapped.core.world
    heading = world.platform.heading[0]
    start = info["pad_position"][:2] + along * np.array([np.cos(heading), np.sin(heading)])
    env.reset(seed=2, options={"uav_position": [*start, info["pad_position"][2] + 0.3]})
    _, reward, terminated, _, info = env.step(np.array([0.0, 0.0, -1.0, 0.0], np.float32))
    assert info["touchdown_on_pad"] == landed
    assert world.on_pad(world.uav_position)[0] != landed  # where the old rule judged it
    assert (reward, terminated, info["success"]) == ((1.0 if landed else -1.0), True, landed)


def test_continuous_full_descent_is_a_held_set_point_not_the_land_action():
    """A full-down set-point (-1: 0.5 m/s) is held for its 2 s like any other; it used to
    be taken for Landing-v0's land (the same speed) and came down from 20 m in one step,
    drifting sideways all the way."""
    env = _env("deckland/LandingContinuous-v0")
    _place(env, 0.0, 0.0, 20.0)
    _, _, terminated, _, info = env.step(np.array([0.5, 0.0, -1.0, 0.0], np.float32))
    assert not terminated
    assert 18.5 < info["height_above_deck"] < 19.5  # about 1 m: 2 s at 0.5 m/s
