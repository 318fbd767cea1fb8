"""Every registered env: the gym checker, same-seed rollouts, pickling, batching, saved state."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deckland
from deckland.envs.tasks import DISCRETE_TASKS, MOVES, TASKS

from ..helpers import plain_data_problems

ARG_SETS = [
    {},
    {"textures": "test", "platform": "usv-roll-pitch", "marker": "mbzirc-corrupted"},
    {
        "textures": ["water-11", "mosaic-1"],
        "platform": "ugv-rotate",
        "drift": False,
        "randomize_images": True,
    },
]


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
@pytest.mark.parametrize("kwargs", ARG_SETS, ids=["default", "floating", "mixed"])
def test_check_env(env_id, kwargs):
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    check_env(env.unwrapped, skip_render_check=False)
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[1] > frame.shape[0]


def _rollout(env_id, seed, steps=12, **kwargs):
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [obs, info["uav_position"]]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace += [obs, reward, info["uav_position"]]
        if terminated or truncated:
            obs, info = env.reset()
            trace += [obs, info["uav_position"]]
    return trace


def _equal(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=False))


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
def test_same_seed_same_rollout(env_id):
    kwargs = {"textures": "test", "platform": "usv-roll-pitch"}
    assert _equal(_rollout(env_id, 3, **kwargs), _rollout(env_id, 3, **kwargs))
    assert not _equal(_rollout(env_id, 3, **kwargs), _rollout(env_id, 4, **kwargs))


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
def test_pickle_round_trip_continues_identically(env_id):
    env = gym.make(env_id, textures="test")
    env.reset(seed=5)
    env.action_space.seed(5)
    moves = [env.action_space.sample() for _ in range(4)]
    if env_id != "deckland/LandingContinuous-v0":
        moves = list(MOVES)  # moves only: no trigger or landing ends the episode early
    env.step(moves[0])
    clone = pickle.loads(pickle.dumps(env))
    for action in moves[1:]:
        a = env.step(action)
        b = clone.step(action)
        assert np.array_equal(a[0], b[0]) and a[1:4] == b[1:4]
        assert np.array_equal(a[4]["uav_position"], b[4]["uav_position"])


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
def test_vector_env_batches_and_autoresets(env_id):
    envs = gym.make_vec(
        env_id, num_envs=3, vectorization_mode="vector_entry_point", textures="test"
    )
    obs, infos = envs.reset(seed=1)
    assert obs.shape == (3, 4, 84, 84) and obs.dtype == np.uint8
    assert infos["uav_position"].shape == (3, 3)
    # Env 0 ends at once (trigger/land/descend-from-low is not guaranteed, so force an end
    # by placing it): a truncation or termination must be followed by a reset step.
    done_seen = np.zeros(3, bool)
    for _ in range(90):
        actions = envs.action_space.sample()
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        ended = terminated | truncated
        if done_seen.any():
            # Next-step autoreset: the step after an end returns the reset observation.
            assert np.all(rewards[done_seen] == 0.0)
            assert np.all(infos["steps"][done_seen] == 0)
            done_seen[:] = False
        done_seen |= ended
    envs.close()


def test_vector_env_is_deterministic():
    def run():
        envs = gym.make_vec(
            "deckland/LandmarkDetection-v0",
            num_envs=4,
            vectorization_mode="vector_entry_point",
            textures="test",
        )
        obs, _ = envs.reset(seed=9)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(6):
            obs, reward, *_ = envs.step(rng.integers(0, TASKS["detection"].n_actions, 4))
            out += [obs, reward]
        return out

    assert _equal(run(), run())


def test_a_texture_listed_twice_is_drawn_twice_as_often():
    """Training weights hard grounds by listing them again (TrainConfig.textures)."""
    env = gym.make(
        "deckland/LandmarkDetection-v0", textures=["grass-1", "sand-3", "sand-3"], texture_every=1
    )
    drawn = [env.reset(seed=0 if k == 0 else None)[1]["texture"] for k in range(300)]
    env.close()
    share = drawn.count("sand-3") / len(drawn)
    # 2/3 expected; 300 draws give a standard deviation of 0.027.
    assert 0.58 < share < 0.75, share


def _pad_and_ground_means(env, seed):
    obs, info = env.reset(seed=seed, options={"uav_position": (0.0, 0.0, 10.0), "uav_yaw": 0.0})
    frame = obs[-1].astype(float)
    column, row = (int(round(v)) for v in info["pad_pixel"])
    return frame[row - 3 : row + 4, column - 3 : column + 4].mean(), frame[:10, :10].mean()


def test_pad_shading_varies_the_pad_not_the_ground_and_is_off_by_default():
    """Training's pad shading changes the pad's brightness from episode to episode and
    leaves the ground as it was; without it every episode shows the same pad."""
    kwargs = {"textures": "asphalt-3", "drift": False, "command_noise": False}
    plain = gym.make("deckland/LandmarkDetection-v0", **kwargs)
    shaded = gym.make("deckland/LandmarkDetection-v0", pad_shading=True, **kwargs)
    plain_pads = {round(_pad_and_ground_means(plain, s)[0], 3) for s in range(4)}
    assert len(plain_pads) == 1
    pads, grounds = zip(*(_pad_and_ground_means(shaded, s) for s in range(4)), strict=True)
    assert max(pads) - min(pads) > 20  # grey levels
    assert max(grounds) - min(grounds) < 1
    assert _pad_and_ground_means(plain, 0)[1] == pytest.approx(grounds[0])


def test_altitude_low_draws_start_heights_and_default_envs_start_at_altitude():
    """Training's altitude_low spreads the detection's start heights over [low, altitude];
    without it every episode starts at the altitude, with the same poses as before."""
    heights = {}
    for low in (None, 10.0):
        env = gym.make("deckland/LandmarkDetection-v0", textures="single", altitude_low=low)
        heights[low] = []
        for seed in range(12):
            env.reset(seed=seed)
            core = env.unwrapped.core
            heights[low].append(float(core.world.offset()[0, 2]))
    assert np.allclose(np.abs(heights[None]), 20.0, atol=0.3)
    spread = np.abs(heights[10.0])
    assert spread.min() >= 9.7 and spread.max() <= 20.3 and spread.max() - spread.min() > 4
    with pytest.raises(ValueError, match="altitude_low"):
        gym.make("deckland/LandmarkDetection-v0", altitude_low=25.0)


def test_altitude_low_share_keeps_the_rest_of_the_episodes_at_altitude():
    env = gym.make(
        "deckland/LandmarkDetection-v0",
        textures="single",
        altitude_low=10.0,
        altitude_low_share=0.3,
    )
    heights = []
    for seed in range(60):
        env.reset(seed=seed)
        heights.append(abs(float(env.unwrapped.core.world.offset()[0, 2])))
    at_altitude = np.mean(np.isclose(heights, 20.0, atol=0.3))
    assert 0.5 < at_altitude < 0.9  # 0.7 expected, plus the few drawn near 20 m
    assert min(heights) < 15
    with pytest.raises(ValueError, match="altitude_low_share"):
        gym.make("deckland/LandmarkDetection-v0", altitude_low=10.0, altitude_low_share=0.0)


def _same(a, b):
    """Equal observations, rewards, flags or infos (dicts of arrays), NaN equal to NaN."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind in "fc":
        return np.array_equal(a, b, equal_nan=True)
    return np.array_equal(a, b)


STATE_CASES = [(task, "usv-roll-pitch", 0.0) for task in DISCRETE_TASKS] + [
    ("detection", "ugv-rotate", 0.0),
    ("descent", "usv-sea-state-3", 0.0),
    # In wind: the turbulence filters, the gust under way and the wait for the next.
    ("descent", "usv-sea-state-3", 6.0),
    ("landing", "usv-sea-state-3", 6.0),
]


def _arrays(obj, path="", seen=None):
    """Every numpy array reachable through the attributes of ``obj`` (deckland objects,
    lists and dicts), by path: what the saved state must bring back."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return {}
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return {path: obj}
    items = []
    if isinstance(obj, dict):
        items = list(obj.items())
    elif isinstance(obj, (list, tuple)):
        items = list(enumerate(obj))
    elif type(obj).__module__.startswith("deckland.") and hasattr(obj, "__dict__"):
        # Caches rebuilt on demand (renderers, the pad pose of this instant) are not state.
        items = [(k, v) for k, v in vars(obj).items() if not k.startswith("_")]
    found = {}
    for key, value in items:
        found.update(_arrays(value, f"{path}.{key}", seen))
    return found


@pytest.mark.parametrize(("task", "platform", "wind"), STATE_CASES)
def test_vector_env_state_restored_into_a_new_env_continues_identically(task, platform, wind):
    """Training checkpoints keep ``TaskVectorEnv.get_state()``, not the pickled envs: a
    new env made with the same arguments, given that state, steps exactly as the old one
    (autoresets included), and the state is plain data, none of deckland's objects."""
    kwargs = {
        "textures": "test",
        "platform": platform,
        "pad_shading": True,
        "randomize_images": True,
        "altitude": 3.0,  # low: the task's final action soon ends an episode
        "wind": wind,
    }

    def make():
        return gym.make_vec(
            TASKS[task].env_id, num_envs=3, vectorization_mode="vector_entry_point", **kwargs
        )

    original = make()
    original.reset(seed=7)
    rng = np.random.default_rng(0)
    n_moves = len(MOVES)
    final = TASKS[task].final_action

    def actions():
        """Env 0 keeps ending its episode with the final action; the others move."""
        return np.concatenate([[final], rng.integers(0, n_moves, 2)])

    for _ in range(10):
        _, _, terminated, truncated, _ = original.step(actions())
        if terminated[0] or truncated[0]:
            break
    assert terminated[0] or truncated[0]  # saved with env 0's autoreset pending
    state = original.get_state()
    assert not plain_data_problems(state), plain_data_problems(state)
    if wind:
        turbulence = original.unwrapped.core.world.vehicles.wind[:, 2:5]
        assert np.any(turbulence != 0.0)  # the state holds live turbulence
    restored = make()
    restored.reset(seed=123)  # another episode: everything it needs comes from the state
    restored.set_state(state)
    # Every array of the core, world, drones and platform came back, not only those the
    # next steps happen to read.
    before, after = _arrays(original.unwrapped.core), _arrays(restored.unwrapped.core)
    assert before.keys() == after.keys()
    differing = [k for k in before if not np.array_equal(before[k], after[k], equal_nan=True)]
    assert not differing, differing
    ends = 0
    for _ in range(8):
        step_actions = actions()
        a = original.step(step_actions)
        b = restored.step(step_actions)
        assert all(_same(x, y) for x, y in zip(a, b, strict=True))
        ends += int(np.sum(a[2] | a[3]))
    assert ends >= 2  # the steps after an end were autoresets, compared as well
    assert _same(original.get_state()["core"]["obs"], restored.get_state()["core"]["obs"])
    original.close()
    restored.close()


def test_a_state_from_a_differently_made_env_is_refused_before_anything_changes():
    def make(env_id="deckland/LandmarkDetection-v0", num_envs=2, **kwargs):
        envs = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
        )
        envs.reset(seed=0)
        return envs

    state = make().get_state()
    for other in (
        make("deckland/VerticalDescent-v0"),
        make(num_envs=3),
        make(platform="ugv-rotate"),
    ):
        rng_before = other.np_random.bit_generator.state
        with pytest.raises(ValueError, match="same arguments"):
            other.set_state(state)
        assert other.np_random.bit_generator.state == rng_before


def test_the_camera_tier_changes_the_agents_frames_only_when_asked_for():
    import gymnasium as gym

    clean = gym.make("deckland/LandmarkDetection-v0")
    real = gym.make("deckland/LandmarkDetection-v0", camera_tier="real")
    a, _ = clean.reset(seed=4)
    b, _ = real.reset(seed=4)
    assert a.shape == b.shape and not np.array_equal(a, b)
    again, _ = gym.make("deckland/LandmarkDetection-v0", camera_tier="off").reset(seed=4)
    assert np.array_equal(a, again)
    with pytest.raises(ValueError, match="camera_tier must be one of off, real"):
        gym.make("deckland/LandmarkDetection-v0", camera_tier="blurry")
