"""The continuous-control baseline's run (``deckland train-sb3``) as its figure reads it:
the run's summary, and its evaluation and training curves as a plot."""

from __future__ import annotations

import csv
import json
from pathlib import Path

SB3_RUN = Path("runs/sb3-ppo-sea/run")
"""Where ``deckland train-sb3 --config configs/sb3-ppo-sea/recipe.toml`` is run to."""
SB3_RECIPE = "configs/sb3-ppo-sea/recipe.toml"


def run_record(run: str | Path = SB3_RUN) -> dict:
    """A finished run's settings, summary and curves (``eval``: (step, success) of each
    evaluation; ``train``: (step, success) of each training episode), or a one-line error
    naming the command that makes it."""
    run = Path(run)
    if not (run / "summary.json").is_file():
        raise ValueError(
            f"{run} holds no finished train-sb3 run: deckland train-sb3 --config"
            f" {SB3_RECIPE} --out {run} (add --resume to finish a killed one)"
        )
    curves: dict[str, list[tuple[int, float]]] = {"eval": [], "train": []}
    with (run / "scalars.csv").open(newline="") as scalars:
        for row in csv.DictReader(scalars):
            kind = {"eval/success": "eval", "train/success": "train"}.get(row["name"])
            if kind:
                curves[kind].append((int(row["step"]), float(row["value"])))
    return {
        "config": json.loads((run / "config.json").read_text()),
        "summary": json.loads((run / "summary.json").read_text()),
        **curves,
    }


def plot_curve(record: dict, path: str | Path, window: int = 200) -> Path:
    """The evaluation's landing rate against PPO's steps, with the training episodes'
    landing rate (a moving mean over ``window`` episodes) beside it."""
    import numpy as np

    from deckland.viz.plots import pyplot, rate_axes, save

    plt = pyplot()

    figure, axes = plt.subplots(figsize=(7, 4))
    steps, values = zip(*record["eval"], strict=True)
    config = record["config"]
    tests = len(config["eval_sea_states"]) * len(config["eval_winds"])
    label = (
        f"evaluation, mean set-points ({tests} sea tests × {config['eval_episodes']}"
        " episodes, water-train)"
    )
    axes.plot(steps, values, marker="o", label=label)
    if len(record["train"]) >= window:
        train_steps, landed = (np.array(v) for v in zip(*record["train"], strict=True))
        mean = np.convolve(landed, np.ones(window) / window, mode="valid")
        label = (
            f"training episodes, sampled set-points (sea state {config['sea_state']},"
            f" {config['wind']:g} m/s; mean of {window})"
        )
        axes.plot(train_steps[window - 1 :], mean, alpha=0.7, label=label)
    xlabel = "PPO steps (step 0: the policy cloned from the expert's labels)"
    rate_axes(axes, xlabel, "landing rate")
    return save(plt, figure, Path(path))
