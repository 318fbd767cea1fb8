"""The benchmark runner: every agent meets the same cases, bad names are refused, and the
built-in agents run without torch."""

import subprocess
import sys
import textwrap

import pytest

from deckland.bench.runner import run_bench
from deckland.bench.suites import SUITES
from deckland.envs.tasks import TASKS

from ..helpers import NO_TORCH


def test_every_agent_meets_the_same_cases_and_reruns_give_the_same_numbers():
    first = run_bench(["random", "expert"], ["detection"], episodes=3, workers=1, progress=False)
    again = run_bench(["random", "expert"], ["detection"], episodes=3, workers=1, progress=False)
    assert first == again
    by_agent = {}
    for r in first:
        by_agent.setdefault(r["agent"], {})[r["test"]] = r
    assert set(by_agent["random"]) == {t.name for t in SUITES["detection"]}
    for test, r in by_agent["random"].items():
        # The same seeds give the same textures (and start poses) to both agents.
        assert r["per_texture"].keys() == by_agent["expert"][test]["per_texture"].keys()
    # The privileged expert solves every case; random triggering does not.
    assert all(r["success_rate"] == 1.0 for r in by_agent["expert"].values())
    assert by_agent["random"]["uniform textures"]["success_rate"] < 1.0


def test_unknown_suite_or_agent_is_refused():
    with pytest.raises(ValueError, match="unknown suite"):
        run_bench(["random"], ["detections"], episodes=1, progress=False)
    with pytest.raises(ValueError, match="unknown agent"):
        run_bench(["randum"], ["detection"], episodes=1, progress=False)


def test_random_agent_and_a_bench_run_need_no_torch():
    """Without the 'learn' extra: ``make_agent("random", ...)`` and a bench run of the random
    agent work, and nothing on their way imports torch."""
    script = NO_TORCH + textwrap.dedent(
        """
        from deckland.agents.factory import make_agent
        from deckland.bench.runner import run_bench

        agent = make_agent("random", "deckland/LandmarkDetection-v0")
        results = run_bench(["random"], ["detection"], episodes=2, workers=1, progress=False)
        assert results and all(r["episodes"] == 2 for r in results), results
        assert "torch" not in sys.modules
        print("ran", len(results), "tests")
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ran 6 tests" in done.stdout


def test_a_continuous_agent_flies_the_landing_tests_with_set_points(tmp_path):
    """An agent of ``LandingContinuous-v0`` (here an SB3 PPO model) is run on the landing
    suite's tests, on the continuous env with the tests' own arguments and seeds; a
    discrete agent beside it flies the same tests on ``Landing-v0``."""
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
    import gymnasium as gym

    from deckland.envs.continuous import DEFAULT_CONTROL

    env = gym.make(TASKS["continuous"].env_id, textures="single")
    sb3.PPO("CnnPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu").save(
        tmp_path / "ppo"
    )
    agent = f"sb3:{tmp_path / 'ppo.zip'}"
    results = run_bench([agent, "random"], ["landing"], episodes=1, workers=1, progress=False)
    by_agent = {(r["agent"], r["test"]): r for r in results}
    for test in SUITES["landing"]:
        flown = by_agent[(agent, test.name)]
        assert flown["env"] == TASKS["continuous"].env_id
        # The test's arguments, and the env's own step that the model learnt on.
        same = {**by_agent[("random", test.name)]["env_kwargs"], **DEFAULT_CONTROL}
        assert flown["env_kwargs"] == same
        assert by_agent[("random", test.name)]["env"] == TASKS["landing"].env_id
    # It plays no detection or descent test: their actions are not set-points.
    with pytest.raises(ValueError, match="none of the agents"):
        run_bench([agent], ["detection", "descent"], episodes=1, workers=1, progress=False)


def test_an_agent_on_the_short_step_is_benched_on_envs_made_with_it():
    """``hierarchy-marine-following`` flies the continuous landing's 0.5-s steps: the bench
    makes each landing test's env with them (or the agent would refuse the env), and
    records them with the test's arguments."""
    results = run_bench(
        ["hierarchy-marine-following"], ["landing"], episodes=1, workers=1, progress=False
    )
    assert [r["test"] for r in results] == [t.name for t in SUITES["landing"]]
    for result, test in zip(results, SUITES["landing"], strict=True):
        assert result["env"] == TASKS["continuous"].env_id
        assert result["env_kwargs"] == {**test.kwargs, "hold_seconds": 0.5, "settle_seconds": 0.0}
