"""What the recipes' runs measured (``scripts/train_models.sh``): each network's minutes,
rates and validation curve, as one markdown table and one plot.

A recipe's run lives in ``runs/<model>/``: ``trunk.safetensors`` with its ``trunk.json``
(from ``deckland pretrain-trunk``), and the training run in ``run/`` (``config.json``,
``summary.json``, ``scalars.csv``).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from deckland.bench.model_targets import MODEL_TESTS
from deckland.training.log import SCALARS

RECIPE_MODELS = (
    "detection-multi",
    "descent-multi",
    "detection-marine",
    "descent-marine",
    "centring-marine",
    "detection-single",
    "descent-single",
)
"""The networks ``scripts/train_models.sh`` trains, in its order."""


EVALUATION_MEASURES = {"eval_success_rate": "success", "success_rate": "success",
                       "eval_wall_clock_s": "seconds", "wall_clock_s": "seconds"}  # fmt: skip
"""The scalars of an evaluation, in pre-training (``pretrain/eval_…``) and after
(``eval/…``)."""


def validation_target(model: str) -> float | None:
    """The overall success a shipped model must reach on its acceptance tests (the test
    textures, and the floating decks for the marine ones), asked here of the run's own
    validation (training textures, unseen starts; a fixed deck for the marine ones); None
    for the networks that are not shipped."""
    entry = MODEL_TESTS.get(model)
    return None if entry is None else entry[3]


def evaluations(run: Path, prefill: int = 0) -> list[tuple[int, float, float | None]]:
    """The run's periodic evaluations as (macro-step, success, training seconds so far),
    those of DQfD's pre-training first, at the end of the ``prefill`` (the agent has not
    acted yet)."""
    points: dict[tuple[str, int], dict[str, float]] = {}
    with (run / SCALARS).open(newline="") as table:
        for row in csv.DictReader(table):
            phase, _, measure = row["name"].partition("/")
            if phase in ("pretrain", "eval") and measure in EVALUATION_MEASURES:
                point = points.setdefault((phase, int(row["step"])), {})
                point[EVALUATION_MEASURES[measure]] = float(row["value"])
    order = sorted(points, key=lambda key: (key[0] != "pretrain", key[1]))
    return [
        (prefill if phase == "pretrain" else step, points[(phase, step)]["success"],
         points[(phase, step)].get("seconds"))
        for phase, step in order
        if "success" in points[(phase, step)]
    ]  # fmt: skip


def recipe_folder(model: str, runs: str | Path = "runs", seed: int = 0) -> Path:
    """Where ``scripts/train_models.sh`` puts a recipe's run: seed 0 in ``runs/<model>``,
    seed k in ``runs/<model>/seed<k>``."""
    return Path(runs) / model / (f"seed{seed}" if seed else "")


def recipe_record(model: str, runs: str | Path = "runs", seed: int = 0) -> dict:
    """One recipe's figures from its run folder; a clear error names what is missing."""
    folder = recipe_folder(model, runs, seed)
    run = folder / "run"
    needed = [folder / "trunk.json", run / "summary.json", run / "config.json", run / SCALARS]
    missing = [str(p) for p in needed if not p.is_file()]
    if missing:
        raise ValueError(
            f"{model}: {', '.join(missing)} not found; train it first"
            f" ({f'SEEDS={seed + 1} ' if seed else ''}bash scripts/train_models.sh {model})"
        )
    trunk = json.loads((folder / "trunk.json").read_text())
    summary = json.loads((run / "summary.json").read_text())
    config = json.loads((run / "config.json").read_text())
    curve = evaluations(run, config.get("prefill", 0))
    target = validation_target(model)
    first = next((e for e in curve if target is not None and e[1] >= target), None)
    # A run logged before evaluations carried their clock has no minutes to show.
    minutes = None if first is None or first[2] is None else (trunk["seconds"] + first[2]) / 60
    last_third = [success for step, success, _ in curve if step >= summary["steps"] * 2 / 3]
    seconds = summary["wall_clock_s"]
    return {
        "model": model if not seed else f"{model}, seed {seed}",
        "layout": config["layout"],
        "textures": config["textures"],
        "steps": summary["steps"],
        "updates": summary["updates"] + summary["pretrain_updates"],
        "trunk_s": trunk["seconds"],
        "trunk_accuracy": trunk["held_out_accuracy"],
        "train_s": seconds,
        "steps_per_run_second": summary["steps"] / seconds,
        "updates_per_run_second": (summary["updates"] + summary["pretrain_updates"]) / seconds,
        "best": summary["best_evaluation"],
        "best_step": summary["best_step"],
        "last": curve[-1][1] if curve else None,
        "last_third_mean": sum(last_third) / len(last_third) if last_third else None,
        "target": target,
        "reached_target": first is not None,
        "minutes_to_target": minutes,
        "curve": curve,
    }


def figure_text(value, digits: int = 2) -> str:
    """A figure for a table, or a dash where there is none."""
    return "—" if value is None else f"{value:.{digits}f}"


def recipes_markdown(records: list[dict]) -> str:
    """One row per recipe: its minutes, rates and validation figures."""
    lines = [
        "| network | layout | macro-steps | updates | trunk + training, min | macro-steps per"
        " s of the run | updates per s of the run | validation: best (step) / last / mean of"
        " last third | target | minutes to target |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        minutes = f"{r['trunk_s'] / 60:.1f} + {r['train_s'] / 60:.1f}"
        validation = (
            f"{figure_text(r['best'])} ({r['best_step']:,}) / {figure_text(r['last'])}"
            f" / {figure_text(r['last_third_mean'])}"
        )
        to_target = "—"
        if r["target"] is not None:
            to_target = (
                figure_text(r["minutes_to_target"], 1) if r["reached_target"] else "not reached"
            )
            if r["reached_target"] and r["minutes_to_target"] is None:
                to_target = "reached, clock not logged"
        lines.append(
            f"| {r['model']} | {r['layout']} | {r['steps']:,} | {r['updates']:,} | {minutes}"
            f" | {r['steps_per_run_second']:.0f} | {r['updates_per_run_second']:.2f} | {validation}"
            f" | {figure_text(r['target'])} | {to_target} |"
        )
    total = sum(r["trunk_s"] + r["train_s"] for r in records) / 60
    lines.append("")
    lines.append(f"All {len(records)} together: {total:.0f} min.")
    return "\n".join(lines) + "\n"


def plot_curves(records: list[dict], path: str | Path) -> Path:
    """Each recipe's validation success against its minutes, trunk included."""
    from deckland.viz.plots import pyplot, rate_axes, save

    plt = pyplot()
    figure, axes = plt.subplots(figsize=(7, 4))
    for r in records:
        points = [(r["trunk_s"] + s) / 60 for _, _, s in r["curve"] if s is not None]
        values = [success for _, success, s in r["curve"] if s is not None]
        axes.plot(points, values, marker="o", markersize=3, label=r["model"])
    xlabel = "minutes from nothing (trunk pre-training included)"
    rate_axes(axes, xlabel, "validation success (64 episodes)")
    return save(plt, figure, Path(path))
