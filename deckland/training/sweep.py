"""``deckland sweep``: training configurations as Ray Tune trials (the ``ray`` extra).

A grid of settings (``--param NAME=V1,V2``, each value read as TOML) times ``--seeds``
training seeds; each trial is one ``deckland train`` run into its own folder of ``out``,
and an ASHA scheduler stops the trials whose periodic validation (the run's own
evaluation, training textures with their own seeds) falls behind. ``summary.md`` and
``summary.json`` give every trial's settings, its best and last validation, and where it
stopped.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path

import tomllib

from deckland import checks, cluster, files
from deckland.training.config import TrainConfig
from deckland.training.loop import BEST, MODEL, train

SUMMARY = "summary.json"


def parse_params(items: list[str]) -> dict[str, list]:
    """``["lr=1e-4,3e-4", ...]`` as ``{"lr": [1e-4, 3e-4], ...}``; each value is read as
    TOML (numbers, true/false, quoted strings), a bare word as a string."""
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    grid = {}
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep or not name or not values.strip():
            raise ValueError(f"--param {item!r}: write NAME=VALUE[,VALUE...], like lr=1e-4,3e-4")
        if name not in names:
            raise ValueError(
                f"--param {name!r} is no training setting; valid: {', '.join(sorted(names))}"
            )
        if name in grid:
            raise ValueError(f"--param {name!r} is given twice: list its values in one")
        if name == "seed":
            raise ValueError("--param seed: the training seeds are --seeds N (0 … N − 1)")
        grid[name] = [_value(v.strip()) for v in values.split(",")]
    return grid


def _value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def trials(base: TrainConfig, grid: dict[str, list], seeds: int) -> dict[str, TrainConfig]:
    """Every grid point × seeds ``0 … seeds − 1``, by a folder name that says its settings;
    each config is checked as ``deckland train`` checks it."""
    seeds = checks.positive_int("--seeds", seeds)
    configs = {}
    for point in itertools.product(*grid.values()):
        settings = dict(zip(grid, point, strict=True))
        for seed in range(seeds):
            config = dataclasses.replace(base, **settings, seed=seed)
            name = "_".join(f"{k}-{v}" for k, v in (*settings.items(), ("seed", seed)))
            configs[name.replace("/", "-")] = config
    return configs


def run_sweep(
    base: TrainConfig,
    grid: dict[str, list],
    seeds: int,
    out: str | Path,
    address: str = "local",
    grace_evaluations: int = 1,
) -> list[dict]:
    """Train every trial of :func:`trials` on Ray, ASHA stopping the laggards after at
    least ``grace_evaluations`` evaluations; returns (and writes) the summary rows."""
    # Ray Tune runs each trial in a folder of its own: every path is made absolute first.
    out = checks.output_folder("--out", out).resolve()
    configs = {name: _absolute_paths(config) for name, config in trials(base, grid, seeds).items()}
    taken = [name for name in configs if (out / name).exists()]
    if taken:
        raise ValueError(
            f"{out} already holds trial {taken[0]!r}: choose another --out for a new sweep"
        )
    # Every evaluation reports, the DQfD pre-training's too (one per eval_every's worth of
    # updates): ASHA's rungs count reports.
    per = max(1, base.eval_every // max(1, base.update_every))
    evaluations = max(1, base.steps // base.eval_every + base.pretrain_updates // per + 1)
    with cluster.session(address):
        out.mkdir(parents=True, exist_ok=True)  # once Ray is there: a failed start leaves none
        from ray import tune
        from ray.tune.schedulers import ASHAScheduler

        def trainable(params):
            name = params["trial"]
            train(
                configs[name],
                out / name,
                progress=False,
                on_evaluation=lambda step, success: tune.report(
                    {"validation": success, "step": step}
                ),
            )

        scheduler = ASHAScheduler(
            max_t=evaluations, grace_period=min(grace_evaluations, evaluations), reduction_factor=2
        )
        tuner = tune.Tuner(
            tune.with_resources(trainable, {"cpu": base.torch_threads}),
            param_space={"trial": tune.grid_search(list(configs))},
            tune_config=tune.TuneConfig(metric="validation", mode="max", scheduler=scheduler),
            run_config=tune.RunConfig(
                name="tune", storage_path=str((out / "tune").resolve()), verbose=0
            ),
        )
        results = tuner.fit()
    reported = {}
    for result in results:
        frame = result.metrics_dataframe
        curve = [] if frame is None or frame.empty else list(frame["validation"])
        reported[result.config["trial"]] = (curve, result.error)
    rows = [_row(name, configs[name], grid, out / name, *reported.get(name, ([], None)))
            for name in configs]  # fmt: skip
    files.write_text(out / SUMMARY, json.dumps(rows, indent=2))
    files.write_text(out / "summary.md", summary_table(rows, grid))
    return rows


def _absolute_paths(config: TrainConfig) -> TrainConfig:
    """``config`` with its settings that name existing files or folders made absolute."""
    changes = {}
    for name in ("init_from", "init_trunk_from", "textures", "eval_textures"):
        value = getattr(config, name)
        if isinstance(value, str) and Path(value).exists():
            changes[name] = str(Path(value).resolve())
    return dataclasses.replace(config, **changes)


def _row(name, config, grid, folder: Path, curve: list[float], error) -> dict:
    finished = (folder / MODEL).is_file()
    return {
        "trial": name,
        **{k: getattr(config, k) for k in grid},
        "seed": config.seed,
        "evaluations": len(curve),
        "best_validation": max(curve) if curve else None,
        "last_validation": curve[-1] if curve else None,
        "finished": finished,
        "error": None if error is None else str(error).splitlines()[0],
        "run": str(folder),
        "model": str(folder / (MODEL if finished else BEST)),
    }


def summary_table(rows: list[dict], grid: dict[str, list]) -> str:
    """The sweep as a Markdown table, best validation first."""
    head = ["trial", *grid, "seed", "evaluations", "best validation", "last validation", "end"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def figure(value):
        return "–" if value is None else f"{value:.3f}"

    for r in sorted(rows, key=lambda r: -(r["best_validation"] or -1.0)):
        end = "error" if r["error"] else "finished" if r["finished"] else "stopped by ASHA"
        cells = [r["trial"], *(str(r[k]) for k in grid), str(r["seed"]), str(r["evaluations"])]
        cells += [figure(r["best_validation"]), figure(r["last_validation"]), end]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
