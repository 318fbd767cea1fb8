"""``deckland bench``: every agent on every test of its task, in parallel over the cores.

Each job (agent × test) builds its agent in its own process from the agent's name
(``deckland.agents.factory``), so any agent that can be named can be benchmarked.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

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


def _job(agent_name: str, suite: str, test: Test, episodes: int, split: str) -> dict:
    """One agent on one test, in a worker process."""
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
    result = evaluate(agent, test.env_id, episodes, seed=seed, progress=False, **test.kwargs)
    return {"agent": agent_name, "suite": suite, "test": test.name, "split": split, **result}


def run_bench(
    agents: list[str],
    suites: list[str],
    episodes: int = 100,
    workers: int | None = None,
    human: str | Path | None = None,
    progress: bool = True,
    split: str = "test",
) -> list[dict]:
    """Every agent × every test of its task in ``suites`` (names or groups) of ``split``;
    one result dict per pair, each with the protocol's hash."""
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
                if test.task in tasks:
                    jobs.append((agent, suite, test))
    if not jobs and not human:
        raise ValueError(
            f"none of the agents {agents} plays a test of the suites {suites}: a detection"
            " model plays the detection suites, the hierarchy the landing suite"
        )
    # Build each agent once here so that a bad name fails before the pool starts.
    for agent in {a for a, _, _ in jobs}:
        make_agent(agent, next(t.env_id for a, _, t in jobs if a == agent))
    results = []
    workers = workers or min(len(jobs) or 1, os.cpu_count() or 1)
    bar = tqdm(total=len(jobs), desc="bench", unit="test", disable=not progress)
    if workers <= 1:
        for job in jobs:
            results.append(_job(*job, episodes, split))
            bar.update()
    else:
        with ProcessPoolExecutor(workers) as pool:
            futures = [pool.submit(_job, *job, episodes, split) for job in jobs]
            for future in as_completed(futures):
                results.append(future.result())
                bar.update()
    bar.close()
    if human:
        from deckland.bench.human import load_sessions

        wanted = {(s, t.name) for s in suites for t in SUITES[s]}
        results += [
            {**r, "split": split} for r in load_sessions(human) if (r["suite"], r["test"]) in wanted
        ]
    order = {(a, s, t.name): k for k, (a, s, t) in enumerate(jobs)}
    results.sort(key=lambda r: order.get((r["agent"], r["suite"], r["test"]), 1 << 30))
    fingerprint = protocol_hash(split)
    return [{**r, "protocol": fingerprint} for r in results]
