"""Issue 18, row 15: one rule for actions in the single and the vector env, the vector
env's order of calls, and its seed lists as gymnasium's vector API allows them."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import deckland
from deckland.envs.tasks import TASKS

DETECTION = TASKS["detection"].env_id
CONTINUOUS = TASKS["continuous"].env_id


def _single(env_id=DETECTION):
    env = gym.make(env_id, textures="single").unwrapped
    env.reset(seed=0)
    return env


def _vector(env_id=DETECTION, num_envs=3):
    envs = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", textures="single"
    )
    envs.reset(seed=0)
    return envs


@pytest.mark.parametrize(
    "single, batch",
    [
        (True, [True, 0, 1]),
        (np.True_, np.array([True, False, True])),
        (1.0, [1.0, 0.0, 2.0]),
        (3.9, np.array([3.9, 0.0, 1.0])),  # the vector env truncated this to 3
        ("1", ["1", "0", "2"]),
        (None, [None, 0, 1]),
        ([1], [[1], [0], [2]]),
    ],
)
def test_actions_must_be_integers_in_both_envs(single, batch):
    with pytest.raises(ValueError, match="must be (an integer|integers)|must have shape"):
        _single().step(single)
    with pytest.raises(ValueError, match="must be (an integer|integers)|must have shape"):
        _vector().step(batch)


def test_out_of_range_actions_name_the_valid_range_in_both_envs():
    for action in (5, -1, 2**70):
        with pytest.raises(ValueError, match="integer in 0-4.*4 trigger"):
            _single().step(action)
    with pytest.raises(ValueError, match="integer in 0-4.*4 trigger"):
        _vector().step([0, 5, 1])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        _vector().step([0, 1])


def test_integer_actions_of_any_integer_type_are_accepted_alike():
    for action in (2, np.int64(2), np.uint8(2), np.array(2)):
        _single().step(action)
    for actions in (
        [0, 1, 2],
        (0, 1, 2),
        np.array([0, 1, 2], np.int32),
        np.arange(3, dtype=np.uint8),
    ):
        _vector().step(actions)
    _vector().step(_vector().action_space.sample())


def test_continuous_actions_are_finite_numbers_in_the_box_in_both_envs():
    single, vector = _single(CONTINUOUS), _vector(CONTINUOUS, 2)
    single.step([0, 0, -1, 0])  # integers are numbers too
    vector.step(np.zeros((2, 4)))
    for bad, says in (
        ([0.0, 0.0, np.nan, 0.0], "out of range"),
        ([0.0, 1.5, 0.0, 0.0], "out of range"),  # refused, not clipped
        ([True, False, True, False], "must be numbers"),
        (["a", "b", "c", "d"], "must be numbers"),
        ([0.0, 0.0], r"must have shape|must be numbers \(shape"),
    ):
        with pytest.raises(ValueError, match=says):
            single.step(bad)
        with pytest.raises(ValueError, match=says):
            vector.step([bad, [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"shape \(2, 4\)"):
        vector.step([0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("env_id", list(deckland.ENV_IDS))
def test_step_or_render_before_reset_is_a_clear_error(env_id):
    """The vector env failed with ``'NoneType' object has no attribute 'water'``."""
    envs = gym.make_vec(
        env_id, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array"
    )
    with pytest.raises(ResetNeeded, match=r"call reset\(\) before step\(\)"):
        envs.step(envs.action_space.sample())
    with pytest.raises(ResetNeeded, match=r"call reset\(\) before render\(\)"):
        envs.render()
    single = gym.make(env_id).unwrapped
    with pytest.raises(ResetNeeded, match=r"call reset\(\) before step\(\)"):
        single.step(single.action_space.sample())
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())


def test_a_restored_vector_env_steps_without_a_reset():
    """Training resumes by ``set_state`` on a new env, with no reset in between."""
    state = _vector().get_state()
    envs = gym.make_vec(
        DETECTION, num_envs=3, vectorization_mode="vector_entry_point", textures="single"
    )
    envs.unwrapped.set_state(state)
    envs.step([0, 1, 2])


def test_vector_reset_takes_one_seed_per_env():
    """``reset(seed=[1, 2, 3])`` as gymnasium's vector API allows: env i starts the
    episode a single env starts with ``reset(seed=seeds[i])``; None leaves an env to the
    batch's generator; the same list gives the same run."""
    envs = gym.make_vec(
        DETECTION, num_envs=3, vectorization_mode="vector_entry_point", textures="test"
    )
    obs, infos = envs.reset(seed=[1, None, np.int64(3)])
    single = gym.make(DETECTION, textures="test")
    for i, seed in ((0, 1), (2, 3)):
        single_obs, info = single.reset(seed=seed)
        assert np.array_equal(obs[i], single_obs)
        assert np.allclose(infos["uav_position"][i], info["uav_position"])
        assert infos["texture"][i] == info["texture"]

    def run(seeds):
        envs.reset(seed=seeds)
        return [envs.step([4, 4, 4])[0] for _ in range(3)]  # trigger: autoresets follow

    first, again = run([1, 2, 3]), run([1, 2, 3])
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(run([1, 2, 4])[0][2], first[0][2])
    envs.reset(seed=[None, None, None])
    envs.reset(seed=(5, 6, 7))
    envs.reset(seed=7)  # one seed for the whole batch, as before


@pytest.mark.parametrize(
    "seed, says",
    [
        ([1, 2], "one seed \\(or None\\) per env: num_envs=3, got 2"),
        ([1, 2, 3, 4], "num_envs=3, got 4"),
        ([1, -2, 3], r"seed\[1\] must be >= 0"),
        ([1, 2.5, 3], r"seed\[1\] must be an integer"),
        ([1, True, 3], r"seed\[1\] must be an integer"),
        ("123", "seed must be an integer"),
        (-1, "seed must be >= 0"),
        (2.0, "seed must be an integer"),
    ],
)
def test_bad_vector_seeds(seed, says):
    envs = gym.make_vec(
        DETECTION, num_envs=3, vectorization_mode="vector_entry_point", textures="single"
    )
    with pytest.raises(ValueError, match=says):
        envs.reset(seed=seed)


def test_a_bad_reset_option_changes_no_env_and_no_generator():
    envs = _vector()
    before = envs.unwrapped.np_random.bit_generator.state
    obs = envs.unwrapped.core.obs.copy()
    for seed in (5, [1, 2, 3]):
        with pytest.raises(ValueError, match="unknown reset option"):
            envs.reset(seed=seed, options={"altitude": 3})
    assert envs.unwrapped.np_random.bit_generator.state == before
    assert np.array_equal(envs.unwrapped.core.obs, obs)
