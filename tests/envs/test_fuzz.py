"""Fuzz (issue 18): random combinations of env arguments, seeds, reset options and actions,
valid and not, a few hundred per env, from a seeded generator.

Every call ends in a clean result or a ``ValueError``/``TypeError`` with a message, never
a hang (the test's time limit) or another exception type. A failure prints the case, so
that it can be replayed by hand.
"""

from __future__ import annotations

import time
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

import deckland
from deckland.envs.tasks import ENV_IDS

CASES = 300
"""Cases per env: a few seconds per env on a 2-core machine once textures are cached."""
SEED = 18
NAN, INF = float("nan"), float("inf")

# Valid values come first in each pool and are drawn more often (see _draw).
ARGUMENTS = {
    "textures": (
        ["single", ["grass-1", "water-12"], ("sand-3",), "water-test", "test", "mosaic"],
        ["lava-3", [], ["grass-1", 5], [1], 3, None, "", "/no/such/folder", b"single", {}],
    ),
    "texture_every": ([1, 2, 50, np.int64(3)], [0, -3, 2.5, True, "2", NAN]),
    "platform": (
        ["static", "ugv-straight", "ugv-rotate", "usv-roll-pitch", "usv-sea-state-3"],
        ["raft", 3, None, ["static"]],
    ),
    "marker": (["mbzirc", "mbzirc-corrupted", "aruco", "apriltag"], ["qr", None, 1]),
    "marker_size": ([None, 0.3, 1.485, np.float32(1.0)], [0, -1, NAN, INF, 1e6, "1", True]),
    "altitude": ([20.0, 3, 45, 10.5], [1.5, 46, NAN, -INF, "20", True, None, [20]]),
    "altitude_low": ([None, 5.0, 2.0], [1.0, 50.0, NAN, "5"]),
    "altitude_low_share": ([1.0, 0.5, 0.01], [0, 2, NAN, -1, "1"]),
    "drift": ([True, False, np.True_], ["yes", 1, None]),
    "command_noise": ([True, False], [0, "no"]),
    "randomize_images": ([False, True], ["true", 2]),
    "pad_shading": ([False, True], [None, 1.0]),
    "camera": (["qlab"], ["ardrone", "gopro", 7, None]),
    "settle_seconds": ([2.0, 0, 0.5, 10], [-1, NAN, 1e9, INF, "2"]),
    "physics_hz": ([100.0, 250, 1000], [50, 0, -100, 1e9, NAN, "100"]),
    "frame_hz": ([None, 2.0, 10, 0.5], [0, -1, NAN, INF, 1e6, "2", True]),
    "start_box": ([None, 0, 3.0, 60], [61, -1, NAN, True, "3"]),
    # Not 1 or "human": gym.make itself reads a render mode as text, and wraps "human".
    "render_mode": ([None, "rgb_array"], ["depth", "ansi"]),
    "range_finder": ([None], [6.0, "sonar"]),
    "wind": ([0.0, 3, 6.0, 10.0], [-1, NAN, INF, "3", True, 25]),
    "aerodynamics": ([False, True], [1, "yes"]),
    "camera_tier": ([None, "off", "real"], ["fake", 3]),
}
LANDING_ARGUMENTS = {
    "max_impact_speed": ([1.0, 0.5, 10], [0, -1, NAN, 100, True]),
    "max_deck_tilt": ([15.0, 90], [0, NAN, 91, "15"]),
}
SEEDS = ([0, 7, None, np.int64(5), 2**31], [-1, 2.5, "3", True, [1, 2]])
OPTIONS = (
    [
        None,
        {},
        {"texture": "grass-3"},
        {"uav_position": [0.0, 0.0, 10.0]},
        {"uav_yaw": 0.5},
        {"uav_position": np.array([0.3, -0.2, 0.2]), "uav_yaw": np.float32(-3.0)},
        {"uav_position": (50, -50, 50), "uav_yaw": 1e6, "texture": "water-11"},
    ],
    [
        {"uav_position": [100.0, 0, 10]},
        {"uav_position": [0, 0]},
        {"uav_position": "high"},
        {"uav_yaw": NAN},
        {"uav_yaw": "north"},
        {"texture": 3},
        {"bad": 1},
        {1: 2},
        "options",
        [("texture", "grass-1")],
    ],
)
NUM_ENVS = ([1, 2, 3], [0, -1, 2.5, "2", True, 10**7])
MAX_EPISODE_STEPS = ([None, 3, 40], [0, -2, 1.5, NAN])
BAD_ACTIONS = [-1, 7, 99, 2**70, 1.0, 3.9, NAN, True, np.True_, None, "1", [0], [[0]], object()]
BAD_SETPOINTS = [
    [0.0, 0.0, 2.0, 0.0],
    [NAN, 0, 0, 0],
    [INF, 0, 0, 0],
    [0.0, 0.0],
    [True, False, True, False],
    "0000",
    None,
    [[0, 0, 0, 0]],
    1.0,
]
ALLOWED = (ValueError, TypeError)
COUNTS: Counter = Counter()
"""Calls that went through and that were refused, by kind, in the running test."""


def _draw(rng: np.random.Generator, pools, valid_share: float = 0.8):
    valid, invalid = pools
    pool = valid if (rng.random() < valid_share or not invalid) and valid else invalid
    return pool[int(rng.integers(len(pool)))]


def _call(case: list, kind: str, what: str, fn, *args, **kwargs):
    """``fn(*args, **kwargs)``: (True, result), or (False, error) for a refusal with a
    message; any other exception fails the test with the case so far."""
    case.append(what)
    try:
        result = fn(*args, **kwargs)
    except ALLOWED as error:
        if not str(error).strip():
            pytest.fail(f"{type(error).__name__} without a message; case: {case}")
        COUNTS[f"{kind} refused"] += 1
        return False, error
    except Exception as error:  # noqa: BLE001 - the very thing this test looks for
        pytest.fail(f"{type(error).__name__}: {error}\ncase: {case}")
    COUNTS[f"{kind} ok"] += 1
    return True, result


def _env_arguments(rng, env_id: str) -> dict:
    """Valid values for a few arguments; in two cases of five, one of them bad, so that
    each refusal has one cause and most cases reach the episodes."""
    arguments = dict(ARGUMENTS)
    if ENV_IDS[env_id].name in ("landing", "continuous"):
        arguments.update(LANDING_ARGUMENTS)
    names = [name for name, (valid, _) in arguments.items() if valid and rng.random() < 0.3]
    kwargs = {name: _draw(rng, arguments[name], valid_share=1.0) for name in names}
    if rng.random() < 0.4:
        name = list(arguments)[int(rng.integers(len(arguments)))]
        kwargs[name] = _draw(rng, arguments[name], valid_share=0.0)
    if "textures" not in kwargs:
        kwargs["textures"] = "single"  # a default env draws 70 training grounds: slow
    return kwargs


def _actions(rng, env, batch: int | None):
    """A valid action (a batch of them), or often enough one of the bad ones."""
    space = env.single_action_space if batch else env.action_space
    continuous = isinstance(space, gym.spaces.Box)
    if rng.random() < 0.7:
        if batch:
            return env.action_space.sample()
        return space.sample()
    bad = BAD_SETPOINTS if continuous else BAD_ACTIONS
    action = bad[int(rng.integers(len(bad)))]
    if batch is None:
        return action
    good = [space.sample() for _ in range(batch)]
    if rng.random() < 0.5:
        good[int(rng.integers(batch))] = action  # one bad action among good ones
        return good if rng.random() < 0.5 else np.asarray(good, dtype=object)
    return good[:-1]  # one action short


def _check_step(case, result, env, batch: int | None) -> bool:
    obs, reward, terminated, truncated, info = result
    space = env.observation_space
    assert obs.shape == space.shape and obs.dtype == np.uint8, case
    assert np.all(np.isfinite(reward)), case
    if batch:
        assert terminated.dtype == bool and truncated.dtype == bool, case
        return False  # next-step autoreset: the vector env goes on by itself
    assert isinstance(terminated, bool) and isinstance(truncated, bool), case
    assert isinstance(info, dict) and "success" in info, case
    return terminated or truncated


def _fuzz_case(rng, env_id: str, case: list) -> None:
    kwargs = _env_arguments(rng, env_id)
    vector = rng.random() < 0.3
    if vector:
        num_envs = _draw(rng, NUM_ENVS)
        steps = _draw(rng, MAX_EPISODE_STEPS)
        vector_class = ENV_IDS[env_id].env_class.replace("Env", "VectorEnv")
        cls = getattr(deckland.envs, vector_class)
        made, env = _call(
            case,
            "vector",
            f"{vector_class}(num_envs={num_envs!r}, max_episode_steps={steps!r}, **{kwargs!r})",
            cls,
            num_envs=num_envs,
            max_episode_steps=steps,
            **kwargs,
        )
    else:
        made, env = _call(
            case, "make", f"gym.make({env_id!r}, **{kwargs!r})", gym.make, env_id, **kwargs
        )
    if not made:
        return
    batch = env.num_envs if vector else None
    seed = _draw(rng, SEEDS)
    if vector and rng.random() < 0.3:
        seed = [_draw(rng, SEEDS, 0.9) for _ in range(batch + int(rng.integers(-1, 2)))]
    options = _draw(rng, OPTIONS, valid_share=0.7)
    reset, _ = _call(
        case,
        "reset",
        f"reset(seed={seed!r}, options={options!r})",
        env.reset,
        seed=seed,
        options=options,
    )
    if not reset:
        # No episode yet: a step must say so, in gymnasium's own way.
        try:
            env.step(env.action_space.sample())
        except gym.error.ResetNeeded as error:
            assert "reset" in str(error), case
        else:
            pytest.fail(f"a step before any reset went through; case: {case}")
        return
    for _ in range(int(rng.integers(1, 9))):
        action = _actions(rng, env, batch)
        stepped, result = _call(case, "step", f"step({action!r})", env.step, action)
        if stepped and _check_step(case, result, env, batch):
            _call(case, "reset", "reset()", env.reset)
        if kwargs.get("render_mode") == "rgb_array" and rng.random() < 0.2:
            _call(case, "render", "render()", env.render)
    env.close()


@pytest.mark.timeout(90)
@pytest.mark.filterwarnings("ignore:.*render_mode.*:UserWarning")  # gym.make's, as meant
@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_fuzz_env_arguments_and_actions(env_id):
    rng = np.random.default_rng([SEED, list(ENV_IDS).index(env_id)])
    COUNTS.clear()
    started = time.perf_counter()
    slowest = (0.0, None)
    for k in range(CASES):
        case = [f"case {k}"]
        began = time.perf_counter()
        _fuzz_case(rng, env_id, case)
        slowest = max(slowest, (time.perf_counter() - began, case), key=lambda s: s[0])
    # A case that takes seconds is a near-hang: a bound that should have refused it.
    assert slowest[0] < 10.0, slowest
    assert time.perf_counter() - started < 80.0
    # Both sides of every kind of call were reached: the fuzz reaches the episodes.
    print(env_id, dict(sorted(COUNTS.items())))
    for kind in ("make", "vector", "reset", "step"):
        assert COUNTS[f"{kind} ok"] and COUNTS[f"{kind} refused"], (kind, COUNTS)
    assert COUNTS["step ok"] >= CASES // 2, COUNTS
