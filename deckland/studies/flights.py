"""``deckland fly``: classic-pipeline landings per scenario, with plots, metrics and a video."""

from __future__ import annotations

import dataclasses
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from deckland import checks, files
from deckland.classic.scenario import THESIS_LANDING_SECONDS, FlightConfig, fly
from deckland.envs.view import VIEW_SIZE, top_view
from deckland.viz.plots import flight_plots
from deckland.viz.video import Video, write_video

VIDEO_CAMERA_WIDTH = 600


def flight_video(log, path: str | Path, marker_size: float, fps: float = 5.0) -> Video:
    """The camera image the pipeline used beside a top view of drone and platform."""
    frames = []
    uav = np.asarray(log.uav)
    pad = np.asarray(log.pad)
    for k, camera, image in log.frames:
        img = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        # Letterbox every camera into one frame size: a video has a single size.
        scale = min(VIDEO_CAMERA_WIDTH / img.shape[1], VIEW_SIZE / img.shape[0])
        img = cv2.resize(
            img,
            (int(img.shape[1] * scale), int(img.shape[0] * scale)),
            interpolation=cv2.INTER_AREA,
        )
        box = np.zeros((VIEW_SIZE, VIDEO_CAMERA_WIDTH, 3), np.uint8)
        y0 = (VIEW_SIZE - img.shape[0]) // 2
        box[y0 : y0 + img.shape[0], : img.shape[1]] = img
        img = box
        label = f"{camera} camera  t={log.time[k]:5.1f}s  {log.phase[k]}"
        label += "  marker seen" if log.seen[k] else "  marker lost"
        cv2.putText(
            img, label, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 255, 255), 1, cv2.LINE_AA
        )
        top = top_view(
            pad[k, :2],
            0.0,
            marker_size,
            uav[k, :2],
            uav[k, 3],
            uav[k, 2] - pad[k, 2],
            [p[:2] for p in uav[: k + 1]],
            span=6.0,
            fov_deg=36.5,
        )
        frames.append(cv2.cvtColor(np.concatenate([img, top], axis=1), cv2.COLOR_BGR2RGB))
    return write_video(path, frames, fps=fps)


def _fly_one(args):
    """One unrecorded flight (a pool worker's job)."""
    config, seed = args
    result, _ = fly(config, seed)
    return result


def summarise_flights(results: list) -> dict:
    """Landings, touchdown error and times over a scenario's flights."""
    landed = [r for r in results if r.landed]
    errors = [r.touchdown_error for r in landed]
    times = [r.landing_time for r in landed if r.landing_time is not None]
    # Over every touchdown: the hard ones are why a flight did not land.
    impacts = [r.impact_speed for r in results if r.impact_speed is not None]
    seen = np.array([r.first_detection_distance for r in results], float)  # NaN: never seen
    return {
        "runs": len(results),
        "landed": len(landed),
        "mean_touchdown_error_m": float(np.mean(errors)) if errors else None,
        "mean_landing_time_s": float(np.mean(times)) if times else None,
        "mean_impact_speed": float(np.mean(impacts)) if impacts else None,
        "mean_first_detection_m": float(np.nanmean(seen)) if np.isfinite(seen).any() else None,
        "mean_time_lost_s": float(np.mean([r.time_lost for r in results])),
        "outcomes": {o: sum(r.outcome == o for r in results) for o in {r.outcome for r in results}},
    }


def run_flights(
    scenarios,
    seeds: int,
    out: str | Path,
    config: FlightConfig | None = None,
    workers: int = 2,
    video: bool = True,
    progress: bool = True,
) -> dict:
    """Fly every scenario ``seeds`` times; one logged, plotted and filmed run per scenario.

    The output folder is checked before the first flight; the progress bar of each
    scenario counts all its ``seeds`` landings. Each scenario's summary says the codec of
    its video (``video_codec``: h264, mp4v, or None without a video)."""
    seeds = checks.positive_int("--seeds", seeds)
    workers = checks.positive_int("--workers", workers)
    out = checks.output_folder("--out", out)
    out.mkdir(parents=True, exist_ok=True)
    base = config or FlightConfig()
    table = {}
    for scenario in scenarios:
        cfg = dataclasses.replace(base, scenario=scenario)
        folder = out / scenario
        folder.mkdir(exist_ok=True)
        with tqdm(total=seeds, desc=f"fly {scenario}", unit="landing", disable=not progress) as bar:
            result, log = fly(cfg, 0, record_frames=2 if video else 0)
            bar.update()
            flight_plots(log, folder, scenario)
            written = None
            if video:
                written = flight_video(log, folder / "flight.mp4", cfg.pipeline.marker_size)
            results = [result]
            jobs = [(cfg, seed) for seed in range(1, seeds)]
            if jobs and workers == 1:
                for job in jobs:
                    results.append(_fly_one(job))
                    bar.update()
            elif jobs:
                with ProcessPoolExecutor(max_workers=workers) as pool:
                    for flown in pool.map(_fly_one, jobs):
                        results.append(flown)
                        bar.update()
        summary = summarise_flights(results)
        summary["thesis_landing_time_s"] = THESIS_LANDING_SECONDS.get(scenario)
        summary["video_codec"] = written.codec if written else None
        files.write_text(
            folder / "metrics.json",
            json.dumps({"summary": summary, "runs": [r.as_dict() for r in results]}, indent=2),
        )
        files.write_text(folder / "summary.md", _markdown(scenario, summary, results))
        table[scenario] = summary
    files.write_text(out / "flights.json", json.dumps(table, indent=2))
    files.write_text(out / "README.md", flights_table(table))
    return table


def _fmt(value, digits=2):
    """A figure for a table, or – when there is none."""
    return (
        "–"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f"{value:.{digits}f}"
    )


def _markdown(scenario, summary, results) -> str:
    """A scenario's summary page: figures, plots and one row per flight."""
    lines = [
        f"# Classic pipeline — {scenario}",
        "",
        f"Landed {summary['landed']} of {summary['runs']}; mean touchdown error "
        f"{_fmt(summary['mean_touchdown_error_m'])} m; mean landing time "
        f"{_fmt(summary['mean_landing_time_s'], 1)} s (thesis "
        f"{_fmt(summary['thesis_landing_time_s'], 0)} s).",
        "",
        "![trajectory](trajectory.png)",
        "",
        "![commands](commands.png)",
        "",
        "| seed | outcome | touchdown error [m] | landing time [s] | first seen at [m] |"
        " marker lost [s] |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in results:
        lines.append(
            f"| {r.seed} | {r.outcome} | {_fmt(r.touchdown_error)} | "
            f"{_fmt(r.landing_time, 1)} | {_fmt(r.first_detection_distance)} | "
            f"{r.time_lost:.1f} |"
        )
    return "\n".join(lines) + "\n"


def flights_table(table: dict) -> str:
    """One row per scenario, beside the thesis's landing time, with why the others missed."""
    lines = [
        "| scenario | landed | mean touchdown error [m] | mean landing time [s] |"
        " thesis landing time [s] | marker lost [s] | impact speed [m/s] | misses |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for scenario, s in table.items():
        misses = ", ".join(
            f"{count} {outcome}"
            for outcome, count in sorted(s.get("outcomes", {}).items())
            if outcome != "landed"
        )
        lines.append(
            f"| {scenario} | {s['landed']}/{s['runs']} | "
            f"{_fmt(s['mean_touchdown_error_m'])} | {_fmt(s['mean_landing_time_s'], 1)} |"
            f" {_fmt(s['thesis_landing_time_s'], 0)} | {s['mean_time_lost_s']:.1f} |"
            f" {_fmt(s.get('mean_impact_speed'))} | {misses or '–'} |"
        )
    return "\n".join(lines) + "\n"
