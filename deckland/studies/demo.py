"""``deckland demo``: the shipped hierarchy and the classic tracker land on the rocking vessel.

On built-in defaults: the hierarchy (detection DQN → descent DQN → touchdown, the marine
models) flies ``episodes`` full landings (``deckland/Landing-v0``) on the rolling and
pitching vessel over the sea test textures, and the classic vision + EKF + controller
pipeline flies ``classic_flights`` landings on the same scenario. Writes
``report.md`` with the success figures, trajectory plots and one video of each.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from deckland import checks, files
from deckland.agents.hierarchy import shipped_hierarchy
from deckland.envs.tasks import TASKS
from deckland.evaluation import evaluate
from deckland.studies.flights import run_flights
from deckland.viz.plots import trajectory_plot
from deckland.viz.video import film_episode, write_video

SCENARIO = "usv-roll-pitch"
ENV_KWARGS = {"textures": "water-test", "platform": SCENARIO}
LANDING = TASKS["landing"].env_id


def _record_episode(agent, seed: int, path: Path):
    """One filmed landing: video frames (camera + top view) and the 3-D trajectory."""
    env = gym.make(LANDING, render_mode="rgb_array", frame_hz=2.0, **ENV_KWARGS)
    views, infos, _ = film_episode(env, agent, seed)
    write_video(path, views, fps=6.0)
    trajectory = np.asarray(env.unwrapped.core.trajectory[0])
    pads = np.asarray([info["pad_position"] for info in infos])
    return trajectory, pads, infos[-1], list(agent.events)


def demo(
    out: str | Path = "results/demo",
    episodes: int = 20,
    classic_flights: int = 4,
    models: str = "marine",
    progress: bool = True,
) -> Path:
    """Run the demo; returns the path of ``report.md``."""
    out = checks.output_folder("--out", out)
    checks.positive_int("--episodes", episodes)
    checks.positive_int("--classic-flights", classic_flights)
    out.mkdir(parents=True, exist_ok=True)
    agent = shipped_hierarchy(models)
    steps = tqdm(total=3, desc="demo", unit="part", disable=not progress)
    result = evaluate(agent, LANDING, episodes, seed=0, progress=progress, **ENV_KWARGS)
    steps.update()
    trajectory, pads, info, events = _record_episode(agent, 0, out / "hierarchy.mp4")
    trajectory_plot(
        trajectory,
        pads,
        out / "hierarchy_trajectory.png",
        f"hierarchy ({models} models) on {SCENARIO}:"
        f" {'landed on the pad' if info['success'] else 'missed'}",
    )
    steps.update()
    classic = run_flights([SCENARIO], classic_flights, out / "classic", workers=2)[SCENARIO]
    steps.update()
    steps.close()
    files.write_text(
        out / "demo.json",
        json.dumps(
            {"hierarchy": result, "classic": classic, "events": events}, indent=2, default=str
        ),
    )
    lines = [
        f"# Landing demo: the rolling and pitching vessel ({SCENARIO})",
        "",
        "| pipeline | landings on the pad | tries | off the pad | notes |",
        "|---|---|---|---|---|",
        f"| hierarchy (detection-{models} → descent-{models} → touchdown),"
        f" `Landing-v0` | {result['success_rate']:.2f} | {result['episodes']} |"
        f" {result['off_target_ends']} | mean {result['mean_steps_to_success'] or 0:.1f}"
        " macro-steps to touchdown |",
        f"| classic (vision + EKF + damped spring), AR.Drone cameras |"
        f" {classic['landed'] / classic['runs']:.2f} | {classic['runs']} |"
        f" {classic['runs'] - classic['landed']} |"
        f" mean touchdown error {classic['mean_touchdown_error_m'] or 0:.2f} m,"
        f" {classic['mean_landing_time_s'] or 0:.1f} s from first sighting |",
        "",
        "## Hierarchy",
        "",
        f"One landing (seed 0), phase changes: {', '.join(f'step {s}: {w}' for s, w in events)}.",
        "",
        "![hierarchy trajectory](hierarchy_trajectory.png)",
        "",
        "Video: [hierarchy.mp4](hierarchy.mp4) (camera view beside a top view).",
        "",
        "## Classic pipeline",
        "",
        f"![classic trajectory](classic/{SCENARIO}/trajectory.png)",
        "",
        f"Video: [classic/{SCENARIO}/flight.mp4](classic/{SCENARIO}/flight.mp4);"
        f" details: [classic/{SCENARIO}/summary.md](classic/{SCENARIO}/summary.md).",
    ]
    path = out / "report.md"
    return files.write_text(path, "\n".join(lines) + "\n")
