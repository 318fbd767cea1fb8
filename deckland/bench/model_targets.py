"""The acceptance tests of the shipped models, beside the thesis's figures.

``deckland bench-models`` runs each shipped model on its held-out tests (100 episodes
each, the same seeds for every model) and writes a markdown table: success rate, its
standard deviation across textures, mean steps to success, the number of triggers or
descents that ended off the target, the thesis's figure and our target.
"""

from __future__ import annotations

import json
from pathlib import Path

from deckland import checks, files
from deckland.agents.zoo import load_model
from deckland.bench.suites import FLOATING
from deckland.envs.tasks import TASKS
from deckland.evaluation import evaluate, wilson_interval

ONE_SIDED_95 = 1.645
"""z of a one-sided 95 % bound."""
TOO_FEW = "too few episodes to judge"

# name → (env id, [(test label, env kwargs)], thesis overall, target overall, target per test)
MODEL_TESTS = {
    "detection-multi": (
        TASKS["detection"].env_id,
        [("static pad, 21 test textures", {"textures": "test", "platform": "static"})],
        "0.91",
        0.95,
        None,
    ),
    "detection-marine": (
        TASKS["detection"].env_id,
        [(p, {"textures": "water-test", "platform": p}) for p in FLOATING],
        "0.88 (roll-pitch 0.98)",
        0.97,
        0.95,
    ),
    "descent-multi": (
        TASKS["descent"].env_id,
        [("static pad, 21 test textures", {"textures": "test", "platform": "static"})],
        "0.89",
        0.93,
        None,
    ),
    "descent-marine": (
        TASKS["descent"].env_id,
        [(p, {"textures": "water-test", "platform": p}) for p in FLOATING],
        "0.81 (roll-pitch 0.79)",
        0.92,
        0.90,
    ),
}


def episodes_to_judge(target: float) -> int:
    """The fewest episodes from which a success rate can be judged against ``target``:
    those at which even a run without a failure first shows the target met, its one-sided
    95 % Wilson lower bound reaching it (88 for 0.97, 52 for 0.95, 25 for 0.90)."""
    if not 0.0 < target < 1.0:
        raise ValueError(f"a target success rate must lie in (0, 1), got {target}")
    n = 1
    while wilson_interval(n, n, z=ONE_SIDED_95)[0] < target:
        n += 1
    return n


def _needed(tests: int, target: float, per_test_target: float | None) -> int:
    """Episodes per test needed to judge a model: its overall target pools every test's
    episodes, its per-test target has one test's alone."""
    needed = -(-episodes_to_judge(target) // tests)
    if per_test_target is not None:
        needed = max(needed, episodes_to_judge(per_test_target))
    return needed


def candidate_agent(name: str, candidates: str):
    """The model file ``candidates`` names for shipped model ``name`` (``{model}`` in it
    stands for the name, as in ``runs/{model}/run/model.safetensors``), played as the
    shipped model is: its symmetry averaging and trigger margin."""
    from deckland.agents.zoo import registry

    path = Path(candidates.replace("{model}", name))
    if not path.is_file():
        raise ValueError(
            f"--candidates: {str(path)!r} (for {name}) is not a model file; train it"
            f" (bash scripts/train_models.sh {name}) or fix the pattern"
        )
    entry = registry()[name]
    return load_model(
        str(path), symmetry=entry.get("symmetry", "none"), final_margin=entry.get("final_margin")
    )


def evaluate_models(
    names=None,
    episodes: int = 100,
    seed: int = 0,
    progress: bool = True,
    candidates: str | None = None,
):
    """Every test of every named model; returns one dict per model. ``met`` is None (no
    verdict) when ``episodes`` is below ``episodes_needed``, the count at which the
    targets can be judged (:func:`episodes_to_judge`). ``candidates``: evaluate those model
    files instead of the shipped ones (:func:`candidate_agent`)."""
    episodes = checks.positive_int("--episodes", episodes)
    seed = checks.seed("--seed", seed)
    rows = []
    for name in names or MODEL_TESTS:
        if name not in MODEL_TESTS:
            raise ValueError(f"no acceptance tests for {name!r}; valid: {', '.join(MODEL_TESTS)}")
        env_id, tests, thesis, target, per_test_target = MODEL_TESTS[name]
        agent = load_model(name) if candidates is None else candidate_agent(name, candidates)
        results = [
            (label, evaluate(agent, env_id, episodes, seed=seed, progress=progress, **kwargs))
            for label, kwargs in tests
        ]
        overall = sum(r["success_rate"] for _, r in results) / len(results)
        needed = _needed(len(tests), target, per_test_target)
        met = None
        if episodes >= needed:
            met = overall >= target and (
                per_test_target is None
                or all(r["success_rate"] >= per_test_target for _, r in results)
            )
        rows.append(
            {
                "model": name,
                "overall": overall,
                "thesis": thesis,
                "target": target,
                "per_test_target": per_test_target,
                "met": met,
                "episodes_needed": needed,
                "tests": {label: r for label, r in results},
            }
        )
    return rows


def markdown(rows, episodes: int, candidates: str | None = None) -> str:
    """The acceptance table: each test's figures, then each model's overall against its target."""
    what = "Shipped models" if candidates is None else f"`{candidates}`, played as shipped,"
    lines = [
        f"{what} on their held-out tests ({episodes} episodes per test, `deckland bench-models`).",
        "",
        "| model | test | success | std across textures | steps to success | ends off target |"
        " thesis | target | met |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        tests = row["tests"]
        for label, r in tests.items():
            steps = r["mean_steps_to_success"]
            lines.append(
                f"| {row['model']} | {label} | {r['success_rate']:.2f} |"
                f" {r['std_across_textures']:.2f} | {'–' if steps is None else f'{steps:.1f}'} |"
                f" {r['off_target_ends']} | | {row['per_test_target'] or ''} | |"
            )
        lines.append(
            f"| **{row['model']}** | **overall** | **{row['overall']:.2f}** | | | |"
            f" {row['thesis']} | ≥ {row['target']} | {_verdict(row)} |"
        )
    return "\n".join(lines) + "\n"


def _verdict(row: dict) -> str:
    if row["met"] is None:
        return f"{TOO_FEW} (needs {row['episodes_needed']} per test)"
    return "yes" if row["met"] else "no"


def write_report(rows, episodes: int, out: str | Path, candidates: str | None = None) -> Path:
    """Write ``models.json`` and ``models.md`` into ``out``."""
    out = checks.output_folder("--out", out)
    files.write_text(out / "models.json", json.dumps(rows, indent=2))
    return files.write_text(out / "models.md", markdown(rows, episodes, candidates))
