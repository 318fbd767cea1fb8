"""The benchmark runner: every agent meets the same cases, bad names are refused, and the
built-in agents run without torch."""

import subprocess
import sys
import textwrap

import pytest

from deckland.bench.runner import run_bench
from deckland.bench.suites import SUITES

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
