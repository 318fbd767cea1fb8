"""The task table (envs/tasks.py): each env's actions, limits and names agree with it."""

import gymnasium as gym
import pytest

import deckland
from deckland.envs.tasks import DISCRETE_TASKS, MOVES, TASKS, get_task, task_of_env

QUIET = {"textures": "single", "drift": False, "command_noise": False}


@pytest.mark.parametrize("name", ["detection", "descent", "landing"])
def test_the_task_table_names_each_envs_macro_actions_in_order(name):
    """The enum of TASKS and the env's own macro-action table must agree action by action,
    or an agent's ``TRIGGER`` would run another action."""
    task = deckland.TASKS[name]
    env = gym.make(task.env_id, **QUIET)
    core = env.unwrapped.core
    assert [a.name for a in core.actions] == [a.name.lower() for a in task.actions]
    assert env.action_space.n == task.n_actions
    assert core.max_steps == task.max_steps == env.spec.max_episode_steps


@pytest.mark.parametrize("name", DISCRETE_TASKS)
def test_every_discrete_task_numbers_its_moves_alike(name):
    """The hierarchy passes the sub-tasks' moves on as Landing-v0's, and the AR-tracker and
    the symmetry averaging use one move table: the four moves must be 0-3 in every task."""
    actions = TASKS[name].actions
    assert [(a.name, int(a)) for a in actions][:4] == [(m.name, int(m)) for m in MOVES]


def test_unknown_tasks_and_envs_name_the_valid_ones():
    with pytest.raises(ValueError, match="detection, descent, landing"):
        get_task("continuous", discrete=True)
    with pytest.raises(ValueError, match="deckland/Landing-v0"):
        task_of_env("deckland/Landing-v9")
    assert task_of_env("deckland/Landing-v0") is TASKS["landing"]
    assert set(deckland.ENV_IDS) == {t.env_id for t in TASKS.values()}
