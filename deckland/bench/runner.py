"""``deckland bench``: every agent on every test of its task, in parallel over the cores.

Each job (agent × test) builds its agent in its own process from the agent's name
(``deckland.agents.factory``), so any agent that can be named can be benchmarked.

With an output folder, each finished job is saved at once (``jobs/`` in it, one file per
job, written atomically), so SIGINT or SIGTERM, or even a kill, loses only the jobs that
were running; ``resume=True`` then runs only the jobs that are not saved yet.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from tqdm import tqdm

from deckland import checks, cluster, files
from deckland.agents.factory import agent_tasks, make_agent
from deckland.bench.suites import (
    SPLITS,
    SUITES,
    Test,
    protocol_hash,
    resolve_suites,
    split_suites,
)
from deckland.evaluation import evaluate

JOBS = "jobs"
"""The folder, inside a bench's output folder, of its finished jobs (one JSON file each)."""


class _Stop(BaseException):
    """SIGINT or SIGTERM reached the bench (a BaseException, so that an agent's own
    ``except Exception`` cannot swallow it)."""


def _job(agent_name: str, suite: str, test: Test, episodes: int | None, split: str) -> dict:
    """One agent on one test, in a worker process (``episodes``: the test's own when None)."""
    # One job per core, so one thread each, set before any agent (a policy of the user's
    # too) starts its work.
    try:
        import torch
    except ImportError:  # without the learn extra there is nothing to limit
        pass
    else:
        torch.set_num_threads(1)
    agent = make_agent(agent_name, test.env_id)
    seed = SPLITS[split]
    count = episodes or test.episodes
    result = evaluate(agent, test.env_id, count, seed=seed, progress=False, **test.kwargs)
    return {"agent": agent_name, "suite": suite, "test": test.name, "split": split, **result}


def _worker_start() -> None:
    """Workers leave SIGINT to the parent, which stops them itself."""
    # A Ctrl-C reaches the whole process group; a worker that took it would hand its job
    # back as a KeyboardInterrupt and pick up the next one.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def _stop_on_signals():
    """SIGINT and SIGTERM raise :class:`_Stop` in the main thread while the bench runs."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set from the main thread
        return

    def stop(signum, frame):
        raise _Stop(signal.Signals(signum).name)

    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _key(agent: str, suite: str, test: str, split: str) -> tuple[str, str, str, str]:
    return agent, suite, test, split


def _record_path(folder: Path, key: tuple) -> Path:
    # Agent names can be paths (a model file, sb3:PATH.zip), so the file is named by a hash.
    digest = hashlib.sha256(json.dumps(list(key)).encode()).hexdigest()[:16]
    return folder / f"{digest}.json"


def saved_jobs(out: str | Path) -> list[dict]:
    """The finished jobs saved in bench folder ``out`` (result dicts), in no set order."""
    folder = Path(out) / JOBS
    if not folder.is_dir():
        return []
    records = []
    for path in sorted(folder.glob("*.json")):
        if files.is_temporary(path):
            continue
        try:
            records.append(json.loads(path.read_text()))
        except (OSError, json.JSONDecodeError) as error:
            raise ValueError(
                f"{path} is not a saved bench job ({error}); delete it, and that job runs again"
            ) from None
    return records


def _previous_results(
    out: Path, fingerprint: str, split: str, episodes: dict[tuple, int], resume: bool, force: bool
) -> dict[tuple, dict]:
    """The saved jobs of ``out`` that this bench may reuse, by key; refuses a folder that
    holds another bench's jobs, or any jobs without ``resume`` or ``force``. ``episodes``
    is each of this bench's jobs' episode count, by key."""
    records = saved_jobs(out)
    if not records:
        return {}
    if force:
        shutil.rmtree(out / JOBS)  # a fresh start: the old bench's jobs go, nothing else
        return {}
    if not resume:
        raise ValueError(
            f"{out} holds {len(records)} finished tests of an earlier bench; run again with"
            " --resume to keep them, or --force to start over"
        )
    for r in records:
        key = _key(r.get("agent"), r.get("suite"), r.get("test"), r.get("split"))
        wanted = episodes.get(key, r.get("episodes"))
        if (r.get("protocol"), r.get("split"), r.get("episodes")) != (fingerprint, split, wanted):
            raise ValueError(
                f"{out} holds tests of another bench (protocol {r.get('protocol')},"
                f" {r.get('split')} split, {r.get('episodes')} episodes for {r.get('test')!r})"
                f" and this one is protocol {fingerprint}, {split} split, {wanted} episodes:"
                " resume with the same --episodes and --split, or choose another --out, or"
                " --force to start over"
            )
    return {_key(r["agent"], r["suite"], r["test"], r["split"]): r for r in records}


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's running jobs now rather than wait for them."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14 and later
    if terminate is not None:
        terminate()
        return
    # Before 3.14 the executor offers no way to stop a running job but its processes, which
    # shutdown() forgets: take them first.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join()


def run_bench(
    agents: list[str],
    suites: list[str],
    episodes: int | None = None,
    workers: int | None = None,
    human: str | Path | None = None,
    progress: bool = True,
    split: str = "test",
    out: str | Path | None = None,
    resume: bool = False,
    force: bool = False,
    ray: str | None = None,
) -> list[dict]:
    """Every agent × every test of its task in ``suites`` (names or groups) of ``split``;
    one result dict per pair, each with the protocol's hash. Each test runs the episodes
    the protocol gives it, or ``episodes`` when given.

    With ``out``, each finished job is saved in ``out/jobs`` as it completes. A folder
    that holds saved jobs is refused unless ``resume`` (run only the jobs not saved yet:
    the results are those of an unbroken run) or ``force`` (delete them and start over).
    SIGINT or SIGTERM stops the workers and raises :class:`deckland.files.Interrupted`,
    whose message says how many tests were saved and how to finish.

    With ``ray`` (``local``, or a cluster's address) the jobs go to Ray tasks, one core
    each, instead of the local process pool; the results are the same.
    """
    if episodes is not None:
        episodes = checks.positive_int("--episodes", episodes)
    if workers is not None:
        workers = checks.positive_int("--workers", workers)
    if out is not None:
        out = checks.output_folder("--out", out)
    elif resume:
        raise ValueError("resume needs the output folder (out) that holds the saved tests")
    if resume and force:
        raise ValueError("--resume keeps the saved tests and --force deletes them: give one")
    if ray is not None and workers is not None:
        raise ValueError("--workers sets the local pool and --ray sends the jobs to Ray: give one")
    available = split_suites(split)
    suites = [s for s in resolve_suites(suites) if s in available]
    if human and split != "test":
        raise ValueError("human sessions fly the test split's cases; leave out --human")
    jobs = []
    for agent in agents:
        if agent == "human":
            continue
        tasks = agent_tasks(agent)
        for suite in suites:
            for test in available[suite]:
                flown = test.flown_by(tasks)
                if flown is not None:
                    jobs.append((agent, suite, flown))
    if not jobs and not human:
        raise ValueError(
            f"none of the agents {agents} plays a test of the suites {suites}: a detection"
            " model plays the detection suites, the hierarchy the landing suite"
        )
    # Build each agent once here so that a bad name fails before the pool starts, and fly
    # each test on the step the agent flies.
    built = {key: make_agent(*key) for key in dict.fromkeys((a, t.env_id) for a, _, t in jobs)}
    jobs = [(a, s, t.with_control(built[a, t.env_id])) for a, s, t in jobs]
    fingerprint = protocol_hash(split)
    previous = (
        {}
        if out is None
        else _previous_results(
            out,
            fingerprint,
            split,
            {_key(a, s, t.name, split): episodes or t.episodes for a, s, t in jobs},
            resume,
            force,
        )
    )
    done = {}
    for agent, suite, test in jobs:
        key = _key(agent, suite, test.name, split)
        if key in previous:
            done[key] = previous[key]
    todo = [job for job in jobs if _key(job[0], job[1], job[2].name, split) not in done]

    def finished(result: dict) -> None:
        # Through JSON and back, so that a resumed run's results equal an unbroken run's.
        row = json.loads(json.dumps({**result, "protocol": fingerprint}))
        key = _key(row["agent"], row["suite"], row["test"], row["split"])
        if out is not None:
            files.write_text(_record_path(out / JOBS, key), json.dumps(row, indent=2))
        done[key] = row
        bar.update()

    workers = workers or min(len(todo) or 1, os.cpu_count() or 1)
    bar = tqdm(total=len(jobs), initial=len(done), desc="bench", unit="test", disable=not progress)
    try:
        with _stop_on_signals():
            if ray is not None:
                _run_ray(todo, episodes, split, ray, finished)
            elif workers <= 1:
                for job in todo:
                    finished(_job(*job, episodes, split))
            else:
                _run_pool(todo, episodes, split, workers, finished)
    except _Stop as stop:
        if out is None:
            kept = "finished, not saved: give an output folder to keep them"
        else:
            kept = f"saved in {out}; run again with --resume to finish"
        message = f"{stop.args[0]}: {len(done)} of {len(jobs)} tests {kept}"
        raise files.Interrupted(message) from None
    finally:
        bar.close()
    results = [done[_key(a, s, t.name, split)] for a, s, t in jobs]
    if human:
        from deckland.bench.human import load_sessions

        wanted = {(s, t.name) for s in suites for t in SUITES[s]}
        results += [
            {**r, "split": split, "protocol": fingerprint}
            for r in load_sessions(human)
            if (r["suite"], r["test"]) in wanted
        ]
    return results


def _run_ray(todo: list, episodes: int | None, split: str, address: str, finished) -> None:
    """The jobs as Ray tasks of one core each, ``finished`` called as each ends; on
    :class:`_Stop` the running and waiting ones are cancelled."""
    if not todo:
        return
    with cluster.session(address) as ray:
        # max_retries=0: a job that fails fails the bench, as in the local pool.
        remote_job = ray.remote(num_cpus=1, max_retries=0)(_job)
        pending = [remote_job.remote(*job, episodes, split) for job in todo]
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    finished(ray.get(ref))
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise


def _run_pool(todo: list, episodes: int | None, split: str, workers: int, finished) -> None:
    """The jobs over a pool of ``workers`` processes, ``finished`` called as each ends; on
    :class:`_Stop` the running jobs are stopped and the waiting ones cancelled."""
    pool = ProcessPoolExecutor(workers, initializer=_worker_start)
    try:
        pending = {pool.submit(_job, *job, episodes, split) for job in todo}
        while pending:
            completed, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in completed:
                finished(future.result())
    except BaseException:
        _terminate_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
