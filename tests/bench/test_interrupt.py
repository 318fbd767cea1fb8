"""An interrupted bench keeps its finished tests, and ``resume=True`` finishes it with the
results of an unbroken run; a folder of another bench's tests is refused."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from deckland import files
from deckland.bench import runner
from deckland.bench.runner import JOBS, run_bench, saved_jobs

AGENTS, SUITES = ["random"], ["detection"]


@pytest.fixture(scope="module")
def unbroken():
    """The six detection tests of the random agent, 2 episodes each, run in one go."""
    return run_bench(AGENTS, SUITES, episodes=2, workers=1, progress=False)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_mid_bench_saves_the_finished_tests_and_resume_matches_an_unbroken_run(
    tmp_path, monkeypatch, unbroken, signum
):
    job, calls = runner._job, []

    def signalled_at_the_third_job(*args):
        calls.append(args)
        if len(calls) == 3:
            os.kill(os.getpid(), signum)  # as a Ctrl-C (or a kill) while job 3 runs
        return job(*args)

    monkeypatch.setattr(runner, "_job", signalled_at_the_third_job)
    with pytest.raises(files.Interrupted) as stopped:
        run_bench(AGENTS, SUITES, episodes=2, workers=1, progress=False, out=tmp_path)
    name = signal.Signals(signum).name
    assert str(stopped.value) == (
        f"{name}: 2 of 6 tests saved in {tmp_path}; run again with --resume to finish"
    )
    assert len(saved_jobs(tmp_path)) == 2
    monkeypatch.setattr(runner, "_job", job)
    resumed = run_bench(
        AGENTS, SUITES, episodes=2, workers=1, progress=False, out=tmp_path, resume=True
    )
    assert resumed == unbroken
    assert len(calls) == 3  # the resumed run did not redo the two saved tests


def saved_jobs_on_disk(folder):
    """The finished job files (an atomic write in progress is not one yet)."""
    return [p for p in (folder / JOBS).glob("*.json") if not files.is_temporary(p)]


def test_sigint_to_a_bench_over_a_pool_stops_its_workers_and_keeps_what_finished(
    tmp_path, unbroken
):
    script = textwrap.dedent(
        f"""
        import sys
        from deckland import files
        from deckland.bench.runner import run_bench

        try:
            run_bench({AGENTS}, {SUITES}, episodes=2, workers=2, progress=False,
                      out={str(tmp_path)!r})
        except files.Interrupted as error:
            print(error)
            sys.exit(130)
        print("finished")
        """
    )
    bench = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 300
    while not saved_jobs_on_disk(tmp_path) and bench.poll() is None:
        assert time.monotonic() < deadline, "no test finished in 5 minutes"
        time.sleep(0.02)
    bench.send_signal(signal.SIGINT)
    signalled = time.monotonic()
    stdout, stderr = bench.communicate(timeout=120)
    assert bench.returncode == 130, (stdout, stderr[-3000:])
    # The running jobs were stopped, not waited for, and nothing but one line was printed.
    assert time.monotonic() - signalled < 20
    saved = len(saved_jobs(tmp_path))
    assert 1 <= saved < 6
    assert stdout.strip().splitlines() == [
        f"SIGINT: {saved} of 6 tests saved in {tmp_path}; run again with --resume to finish"
    ]
    assert "Traceback" not in stderr, stderr[-3000:]
    resumed = run_bench(
        AGENTS, SUITES, episodes=2, workers=1, progress=False, out=tmp_path, resume=True
    )
    assert resumed == unbroken


def test_resume_refuses_the_tests_of_another_bench_and_a_rerun_does_not_overwrite_them(
    tmp_path, monkeypatch
):
    first = run_bench(AGENTS, ["landing"], episodes=1, workers=1, progress=False, out=tmp_path)
    with pytest.raises(ValueError, match="holds 2 finished tests.*--resume.*--force"):
        run_bench(AGENTS, ["landing"], episodes=1, workers=1, progress=False, out=tmp_path)
    with pytest.raises(
        ValueError, match="1 episodes for .static pad.*2 episodes: resume with the same"
    ):
        run_bench(
            AGENTS, ["landing"], episodes=2, workers=1, progress=False, out=tmp_path, resume=True
        )
    with pytest.raises(ValueError, match="protocol"):
        run_bench(
            AGENTS,
            ["landing"],
            episodes=1,
            workers=1,
            progress=False,
            split="validation",
            out=tmp_path,
            resume=True,
        )
    record = next((tmp_path / JOBS).glob("*.json"))
    row = json.loads(record.read_text())
    record.write_text(json.dumps({**row, "protocol": "0123456789ab"}))
    with pytest.raises(ValueError, match="protocol 0123456789ab"):
        run_bench(
            AGENTS, ["landing"], episodes=1, workers=1, progress=False, out=tmp_path, resume=True
        )
    record.write_text(json.dumps(row))
    # A complete bench resumed runs nothing and gives its results again.
    monkeypatch.setattr(runner, "_job", lambda *args: pytest.fail("a saved job ran again"))
    again = run_bench(
        AGENTS, ["landing"], episodes=1, workers=1, progress=False, out=tmp_path, resume=True
    )
    assert again == first


def test_force_starts_over(tmp_path):
    run_bench(AGENTS, ["landing"], episodes=1, workers=1, progress=False, out=tmp_path)
    results = run_bench(
        AGENTS, ["landing"], episodes=2, workers=1, progress=False, out=tmp_path, force=True
    )
    assert {r["episodes"] for r in saved_jobs(tmp_path)} == {2}
    assert {r["episodes"] for r in results} == {2}


def test_bench_checks_its_output_folder_and_options_before_any_job(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "_job", lambda *args: pytest.fail("a job ran"))
    monkeypatch.setattr(runner, "make_agent", lambda *args: pytest.fail("an agent was built"))
    taken = tmp_path / "report.md"
    taken.write_text("a file")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        run_bench(AGENTS, SUITES, episodes=1, progress=False, out=taken)
    with pytest.raises(ValueError, match="cannot be made"):
        run_bench(AGENTS, SUITES, episodes=1, progress=False, out=taken / "bench")
    with pytest.raises(ValueError, match="--episodes must be >= 1, got 0"):
        run_bench(AGENTS, SUITES, episodes=0, progress=False, out=tmp_path)
    with pytest.raises(ValueError, match="--workers must be >= 1"):
        run_bench(AGENTS, SUITES, episodes=1, workers=0, progress=False, out=tmp_path)
    with pytest.raises(ValueError, match="resume needs the output folder"):
        run_bench(AGENTS, SUITES, episodes=1, progress=False, resume=True)
