"""The ``deckland`` command (also ``python -m deckland``).

Simulator: ``render`` (camera views), ``episode`` (one episode as a video),
``pad-visibility`` (how well the pad stands out from each ground), ``sea-states`` (how
much each sea state moves the deck), ``ring-thresholds`` (the touchdown detector's scores),
``bench-speed``.
Agents: ``train``, ``pretrain-trunk`` (the trunk from labelled frames), ``recipes`` (the
recipes' runs: minutes and validation curves), ``sweep`` (training settings as Ray Tune
trials), ``train-sb3`` (SB3's PPO on the continuous landing at sea), ``eval``,
``register-model`` (ship a run's model), ``convert-model`` (an old pickled model file to
the safe format), ``bench-models`` (the shipped models on their acceptance tests).
Benchmark: ``bench`` (agents × suites → report), ``play`` (fly a test yourself),
``heave-timing`` (the hierarchy's timed touchdown against landing at once, at sea).
Classic pipeline: ``fly``, ``marker-study``.
The landing demo: ``demo``. Every figure of the README and docs: ``figures``.
``deckland COMMAND --help`` tells each one's options.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from deckland import checks, files
from deckland.envs.tasks import DISCRETE_TASKS, ENV_IDS, TASKS, task_of_env
from deckland.studies.figures import BENCH_AGENTS

WORLD_OPTIONS = (
    "textures",
    "platform",
    "marker",
    "wind",
    "aerodynamics",
    "camera_tier",
    "gimbal",
    "range_hz",
)
"""The env arguments every command that builds an env takes (one parent parser)."""
DETECTION_ENV = TASKS["detection"].env_id
OPTIONAL_MODULES = {"torch": "learn", "safetensors": "learn", "stable_baselines3": "sb3"}
"""Optional dependencies → the extra that installs them (pyproject.toml)."""


def _cmd_render(args) -> int:
    """PNGs of every camera view and a contact sheet."""
    from deckland.studies.gallery import render_gallery

    sheet = render_gallery(args.out)
    print(f"wrote {sheet} and one PNG per view in {args.out}")
    return 0


def _cmd_episode(args) -> int:
    """One episode of an agent as a video, and its summary as JSON."""
    import gymnasium as gym

    from deckland.agents.factory import make_agent
    from deckland.envs.base import agent_control
    from deckland.viz.video import film_episode, write_video

    task_of_env(args.env)
    agent = make_agent(args.agent, args.env, seed=args.seed)
    world = {**agent_control(agent, args.env), **_world(args)}
    env = gym.make(args.env, render_mode="rgb_array", frame_hz=args.frame_hz, **world)
    views, infos, total = film_episode(env, agent, args.seed)
    info, steps = infos[-1], len(infos) - 1
    video = write_video(args.video, views, fps=args.fps)
    summary = {
        "env": args.env,
        "agent": args.agent,
        "steps": steps,
        "return": total,
        "success": info["success"],
        "texture": info["texture"],
        "video": str(video),
        "codec": video.codec,
    }
    print(json.dumps(summary))
    return 0


def _cmd_bench(args) -> int:
    """The benchmark: agents × suites, then the report."""
    from deckland.bench.report import write_report
    from deckland.bench.runner import run_bench

    agents = [a.strip() for a in args.agents.split(",") if a.strip()]
    suites = [s.strip() for s in args.suite.split(",") if s.strip()]
    results = run_bench(
        agents,
        suites,
        args.episodes,
        workers=args.workers,
        human=args.human,
        split=args.split,
        out=args.out,
        resume=args.resume,
        force=args.force,
        ray=args.ray,
    )
    path = write_report(results, args.episodes, args.out)
    for r in results:
        print(
            f"{r['agent']:>18} | {r['suite']:>18} | {r['test']:<18} |"
            f" success {r['success_rate']:.2f} | off target {r['off_target_ends']}"
        )
    print(f"report: {path}")
    return 0


def _cmd_play(args) -> int:
    """A person flies a benchmark test from the keyboard."""
    from deckland.bench.human import play

    play(args.suite, args.test, args.episodes, args.out, keys=args.keys, window=args.window)
    return 0


def _cmd_demo(args) -> int:
    """The landing demo (the main job of ``scripts/demo.sh``)."""
    from deckland.studies.demo import demo

    path = demo(args.out, args.episodes, args.classic_flights, args.models)
    print(f"demo report: {path}")
    return 0


def _cmd_register_model(args) -> int:
    """Ship a training run's model inside the package."""
    from deckland.training.ship import register

    notes = None
    if args.notes:
        try:
            notes = json.loads(args.notes)
        except json.JSONDecodeError as error:
            raise ValueError(f"--notes must be a JSON object ({error})") from error
        if not isinstance(notes, dict):
            raise ValueError('--notes must be a JSON object, like {"recipe": "..."}')
    path = register(args.name, args.run, notes)
    print(f"shipped {args.name}: {path} (checksum in {path.parent / 'MODELS.json'})")
    return 0


def _cmd_figures(args) -> int:
    """Measure the README's and the docs' figures again (docs/figures/NAME.md)."""
    from deckland.studies.figures import Settings, regenerate

    names = [n.strip() for n in args.only.split(",")] if args.only else None
    settings = Settings(episodes=args.episodes, flights=args.flights, workers=args.workers)
    for path in regenerate(names, args.docs, args.readme, settings):
        print(f"wrote {path}")
    return 0


def _cmd_convert_model(args) -> int:
    """Convert an old pickled model file to the safe format, once, for a trusted file."""
    import warnings

    from deckland.agents.serialization import convert_legacy_model

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = convert_legacy_model(args.old, args.new, trust=args.trust)
    for warning in caught:
        print(f"deckland: warning: {warning.message}", file=sys.stderr)
    print(f"wrote {path}; it loads without running code, and {args.old} can be deleted")
    return 0


def _cmd_bench_models(args) -> int:
    """The shipped models on their acceptance tests."""
    from deckland.bench.model_targets import evaluate_models, markdown, write_report

    names = args.models.split(",") if args.models else None
    rows = evaluate_models(names, episodes=args.episodes, candidates=args.candidates)
    print(markdown(rows, args.episodes, args.candidates))
    print(f"written: {write_report(rows, args.episodes, args.out, args.candidates)}")
    return 0


def _cmd_bench_speed(args) -> int:
    """Simulator (and optionally update) speed, as figures to compare side by side."""
    from deckland.studies.speed import bench_speed, format_speed

    result = bench_speed(
        args.env,
        steps=args.steps,
        num_envs=args.num_envs,
        batch_steps=args.batch_steps,
        frames=args.frames,
        threads=args.threads,
    )
    print(format_speed(result))
    if args.updates:
        from deckland.studies.speed import bench_updates, format_updates

        result["updates"] = bench_updates(threads=args.torch_threads)
        print(format_updates(result["updates"]))
    if args.json:
        files.write_text(args.json, json.dumps(result, indent=2))
    return 0


def _cmd_fly(args) -> int:
    """Classic-pipeline landings with plots, metrics and videos."""
    from deckland.classic.scenario import SCENARIOS, FlightConfig
    from deckland.classic.tracker import PipelineConfig
    from deckland.studies.flights import flights_table, run_flights

    scenarios = list(SCENARIOS) if args.scenario == "all" else [args.scenario]
    for scenario in scenarios:
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; valid: {', '.join(SCENARIOS)}, all")
    config = FlightConfig(
        scenario=scenarios[0],
        camera=args.camera,
        max_seconds=args.max_seconds,
        pipeline=PipelineConfig(rate_hz=args.rate),
        wind=args.wind,
        start=args.start,
    )
    table = run_flights(
        scenarios, args.seeds, args.out, config, workers=args.workers, video=not args.no_video
    )
    print(flights_table(table))
    codecs = {s.get("video_codec") for s in table.values()} - {None}
    if codecs:
        print(f"videos: {', '.join(sorted(codecs))}")
    print(f"plots, metrics and videos in {args.out}/<scenario>/")
    return 0


def _world(args) -> dict:
    """The env arguments given on the command line (the shared ``world`` options)."""
    return {name: getattr(args, name) for name in WORLD_OPTIONS if getattr(args, name) is not None}


def _cmd_eval(args) -> int:
    """One agent's success rate on one env, with its 95 % interval."""
    from deckland.agents.factory import make_agent
    from deckland.envs.base import agent_control
    from deckland.evaluation import evaluate

    task_of_env(args.env)
    agent = make_agent(args.agent, args.env, seed=args.seed)
    world = {**agent_control(agent, args.env), **_world(args)}  # an option given wins
    result = evaluate(agent, args.env, episodes=args.episodes, seed=args.seed, **world)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        steps = result["mean_steps_to_success"]
        low, high = result["success_ci95"]
        print(
            f"{args.agent} on {args.env} ({args.textures}, {args.platform or 'static'},"
            f" {args.marker or 'mbzirc'}): "
            f"success {result['success_rate']:.2f} (95 % interval {low:.2f}–{high:.2f}) ±"
            f" {result['std_across_textures']:.2f} (std across textures), mean steps to success "
            f"{'–' if steps is None else f'{steps:.1f}'}, "
            f"ends off the target {result['off_target_ends']} of {result['episodes']}"
        )
    return 0


def _cmd_train(args) -> int:
    """Train (or resume) a DQN run from a preset, a TOML file and the options."""
    from deckland.training.config import config_from
    from deckland.training.loop import MODEL, train

    config = config_from(
        args.preset,
        args.config,
        task=args.task,
        task_required=True,
        **_world(args),
        steps=args.steps,
        seed=args.seed,
        num_envs=args.num_envs,
        init_from=args.init_from,
        init_trunk_from=args.init_trunk_from,
        eval_textures=args.eval_textures,
    )
    state = train(config, args.out, resume=args.resume, force=args.force)
    print(
        f"trained {state.step} steps ({state.updates} updates, {state.episodes} episodes);"
        f" model: {Path(args.out) / MODEL}"
    )
    return 0


def _cmd_sweep(args) -> int:
    """Training configurations as Ray Tune trials, ASHA on the validation figure."""
    from deckland.training.config import config_from
    from deckland.training.sweep import parse_params, run_sweep, summary_table

    grid = parse_params(args.param or [])
    base = config_from(args.preset, args.config, task_required=True, steps=args.steps)
    rows = run_sweep(base, grid, args.seeds, args.out, address=args.ray)
    print(summary_table(rows, grid), end="")
    print(f"run folders and summary.md in {args.out}")
    return 0


def _cmd_recipes(args) -> int:
    """The recipes' runs as one table and one plot of their validation curves."""
    from deckland.studies.recipes import (
        RECIPE_MODELS,
        plot_curves,
        recipe_record,
        recipes_markdown,
    )

    models = args.models or RECIPE_MODELS
    records = [recipe_record(m, args.runs, seed) for m in models for seed in range(args.seeds)]
    table = recipes_markdown(records)
    print(table)
    if args.out:
        files.write_text(checks.output_file("--out", args.out), table)
    if args.plot:
        print(f"validation curves: {plot_curves(records, checks.output_file('--plot', args.plot))}")
    return 0


def _cmd_train_sb3(args) -> int:
    """Train (or resume) Stable-Baselines3's PPO on the continuous landing at sea."""
    from deckland.training.sb3 import MODEL, config_from_file, train_sb3

    config = config_from_file(args.config, steps=args.steps, seed=args.seed)
    summary = train_sb3(config, args.out, resume=args.resume, force=args.force)
    print(
        f"trained {summary['steps']} steps in {summary['seconds'] / 60:.1f} min; best"
        f" evaluation {summary['best']:.2f} at step {summary['best_step']}; model:"
        f" sb3:{Path(args.out) / MODEL}"
    )
    return 0


def _cmd_pretrain_trunk(args) -> int:
    """Supervised pre-training of the Q-network's trunk on labelled frames."""
    from deckland.training.config import config_from
    from deckland.training.trunk import pretrain_trunk

    config = config_from(
        args.preset, args.config, task=args.task, task_required=True, seed=args.seed, **_world(args)
    )
    result = pretrain_trunk(config, args.out, frames=args.frames, updates=args.updates)
    # Beside the trunk, so that a recipe's report can count its minutes and accuracy.
    files.write_text(Path(args.out).with_suffix(".json"), json.dumps(result, indent=2))
    print(json.dumps(result))
    print(f"use it with init_trunk_from = {str(args.out)!r} (and freeze_trunk = true to keep it)")
    return 0


def _cmd_marker_study(args) -> int:
    """The largest detection distance against marker size (thesis table 4.1)."""
    from deckland.studies.marker_study import marker_study_report, marker_table

    result = marker_study_report(
        args.out, camera=args.camera, tier=args.camera_tier, view=args.view
    )
    print(marker_table(result), end="")
    return 0


def _cmd_pad_visibility(args) -> int:
    """How well the pad stands out from each ground of a texture set."""
    from deckland.studies.visibility import LOW_VISIBILITY, visibility_table

    table = visibility_table(args.textures, args.altitude)
    if args.json:
        print(json.dumps(table, indent=2))
        return 0
    print(
        f"the pad from {args.altitude:g} m: visibility (its contrast over the ground's spread"
        " at its size) and found (share of single frames in which a matched filter that"
        " knows its look on that ground finds it)"
    )
    print(f"{'texture':24s} {'visibility':>10s} {'found':>6s}")
    for name, row in sorted(table.items(), key=lambda item: item[1]["visibility"]):
        flag = "  <- the pad hardly stands out" if row["visibility"] < LOW_VISIBILITY else ""
        print(f"{name:24s} {row['visibility']:10.2f} {row['found']:6.2f}{flag}")
    return 0


def _world_parser(textures: str | None = None) -> argparse.ArgumentParser:
    """The world options (textures, platform, marker); ``textures``: the command's default
    (None leaves the config's or env's). Each default needs its own parent parser: a
    ``set_defaults`` on one command would change the shared option of every command."""
    world = argparse.ArgumentParser(add_help=False)
    group = world.add_argument_group("world")
    group.add_argument(
        "--textures",
        default=textures,
        help="train, test, water-train, water-test, water-validation, mosaic, cluttered,"
        " single, wide-train, a folder of photographs, or comma-free texture names"
        + ("" if textures else " (default: the config's, else the env's: train)"),
    )
    group.add_argument(
        "--platform", default=None, help="static, usv-roll-pitch, usv-sea-state-N, … (env docs)"
    )
    group.add_argument("--marker", default=None, help="mbzirc, mbzirc-corrupted, aruco, apriltag")
    group.add_argument(
        "--wind",
        type=_checked(_non_negative_number, "--wind"),
        default=None,
        help="mean wind, m/s, with Dryden turbulence and gusts (the sea suites': 0, 6, 10)",
    )
    group.add_argument(
        "--aerodynamics",
        action="store_const",
        const=True,
        default=None,
        help="drag, ground effect and the velocity loop's integral term in calm air too",
    )
    group.add_argument(
        "--camera-tier",
        choices=("off", "real"),
        default=None,
        help="real: a real camera's frames (noise, blur, exposure, glint), as the sea suites",
    )
    group.add_argument(
        "--gimbal",
        action="store_const",
        const=True,
        default=None,
        help="the bottom camera on a gimbal, level whatever the drone's tilt, as the sea suites",
    )
    group.add_argument(
        "--range-hz",
        type=_checked(checks.positive_number, "--range-hz"),
        default=None,
        help="range-finder readings per second in the sensor history, as the sea suites'"
        " 10 (the hierarchy times its touchdown to the deck's heave from them)",
    )
    return world


def _env_parser(world, env_id) -> argparse.ArgumentParser:
    """``--env``, ``--seed`` and the world options, for the commands that run one env."""
    env = argparse.ArgumentParser(add_help=False, parents=[world, env_id])
    env.add_argument(
        "--seed",
        type=checks.for_argparse(checks.seed, "--seed"),
        default=0,
        help="the first episode's seed (the others follow it)",
    )
    return env


def _env_id_parser() -> argparse.ArgumentParser:
    """``--env``, shared by the commands that name an env."""
    env_id = argparse.ArgumentParser(add_help=False)
    env_id.add_argument("--env", default=DETECTION_ENV, help=f"one of {', '.join(ENV_IDS)}")
    return env_id


def _cmd_ring_thresholds(args) -> int:
    """The pad-ring detector's scores on the pad and off it, against its thresholds."""
    from deckland.studies.ring_thresholds import threshold_study, threshold_table

    print(threshold_table(threshold_study(args.textures, args.frames)), end="")
    return 0


def _cmd_sea_states(args) -> int:
    """The deck's RMS motion in each sea state, beside the STANAG 4154 limits."""
    from deckland.sim.waves import SEA_STATES
    from deckland.studies.sea_states import deck_motion, sea_state_table

    if args.episodes < 1 or args.seconds <= 0:
        raise ValueError("--episodes must be >= 1 and --seconds > 0")
    rows = [deck_motion(s, args.episodes, args.seconds) for s in SEA_STATES]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(sea_state_table(rows), end="")
    return 0


def _cmd_heave_timing(args) -> int:
    """The shipped hierarchy at sea in calm air, landing at once and heave-timed."""
    from deckland.studies import heave_timing as study

    if args.trials and args.following:
        raise ValueError("--trials and --following are two measures: give one")
    if args.trials:
        rows = study.touchdown_trials(args.split, args.episodes or 40)
        text = study.touchdown_markdown(rows)
    elif args.following:
        rows = study.following_trials(args.split, args.episodes or 30)
        text = study.following_markdown(rows, args.split)
        rows = [{k: v for k, v in r.items() if k != "trace"} for r in rows]
    else:
        rows = study.heave_timing(args.split, args.episodes)
        text = study.heave_timing_markdown(rows, args.split)
    print(json.dumps(rows, indent=2, default=str) if args.json else text, end="")
    return 0


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Every option's help ends with its default (unless it says it already, or there is
    none to give); descriptions keep their line breaks."""

    def _get_help_string(self, action) -> str:
        help = action.help or ""
        if "default" in help or action.default in (None, False, argparse.SUPPRESS):
            return help
        if action.option_strings or action.nargs in ("?", "*"):
            return f"{help} (default: %(default)s)"
        return help


def _checked(check, name: str):
    """An argparse type from the shared validation layer (``deckland.checks``)."""
    return checks.for_argparse(check, name)


def _non_negative_number(name: str, value) -> float:
    return checks.number(name, value, minimum=0.0)


def _count(parser, flag: str, default: int | None, help: str) -> None:
    """An option that counts something: an integer >= 1."""
    parser.add_argument(flag, type=_checked(checks.positive_int, flag), default=default, help=help)


def _amount(parser, flag: str, default: float, help: str) -> None:
    """An option that measures something: a finite number > 0."""
    parser.add_argument(
        flag, type=_checked(checks.positive_number, flag), default=default, help=help
    )


def _split(parser, default: str, help: str) -> None:
    """``--split``: the benchmark's test or validation seeds and grounds."""
    from deckland.bench.suites import SPLITS

    parser.add_argument("--split", default=default, choices=list(SPLITS), help=help)


def _choice(parser, flag: str, choices: tuple[str, ...], help: str) -> None:
    """An option that picks one of ``choices``; the first is the default."""
    parser.add_argument(flag, default=choices[0], choices=list(choices), help=help)


def _command(sub, name: str, help: str, parents=()) -> argparse.ArgumentParser:
    return sub.add_parser(
        name, help=help, description=help, parents=list(parents), formatter_class=_HelpFormatter
    )


AGENT_KINDS = (
    "random, expert (privileged), ar-tracker, a shipped model (deckland bench-models lists"
    " them), a model file (runs/NAME/model.safetensors), hierarchy, hierarchy-X over the"
    " shipped detection-X and descent-X (hierarchy-marine), hierarchy-timed (its"
    " touchdown timed to the deck's heave), hierarchy-marine-continuous (on the continuous"
    " landing, its last descent closed loop), hierarchy-marine-following (the same on the"
    " continuous landing's 0.5-s steps, its last descent following the deck's heave, its"
    " aborts climbing clear and, over a deck that heaves little, going around),"
    " sb3:PATH.zip, module:callable; a continuous"
    " agent with -guarded after it (ppo-marine-guarded) descends low down only over the pad,"
    " with -guarded-timed also for a quiet deck"
)


def build_parser() -> argparse.ArgumentParser:
    """The ``deckland`` parser: one sub-command per job, the env options shared."""
    from deckland.training.config import PRESETS

    parser = argparse.ArgumentParser(
        prog="deckland", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    world = _world_parser()
    env_id = _env_id_parser()
    # Episodes and evaluations from the command line show held-out grounds by default.
    env = _env_parser(_world_parser(textures="test"), env_id)
    episodes = _checked(checks.positive_int, "--episodes")
    workers = _checked(checks.positive_int, "--workers")
    out_folder = _checked(checks.output_folder, "--out")

    p = _command(sub, "render", "PNGs of what the cameras see, and a contact sheet")
    p.add_argument("--out", type=out_folder, default="results/render", help="output folder")
    p.set_defaults(func=_cmd_render)

    p = _command(sub, "episode", "run one episode and write a video", [env])
    p.add_argument("--agent", default="random", help=AGENT_KINDS)
    p.add_argument(
        "--video",
        type=checks.for_argparse(
            lambda name, value: checks.output_file(name, value, (".mp4", ".gif")), "--video"
        ),
        default="results/episode.mp4",
        help=".mp4 (H.264 where the encoder has it) or .gif",
    )
    p.add_argument(
        "--frame-hz",
        type=_checked(_non_negative_number, "--frame-hz"),
        default=2.0,
        help="frames per simulated second in the video (0: one per macro-step)",
    )
    _amount(p, "--fps", 8.0, "playback frames per second")
    p.set_defaults(func=_cmd_episode)

    p = _command(sub, "fly", "classic-pipeline landings: plots, metrics, video")
    p.add_argument(
        "--scenario",
        default="static",
        help="a scenario (static, ugv-straight, ugv-rotate, usv-roll, ...) or all",
    )
    p.add_argument("--out", type=out_folder, default="results/fly", help="output folder")
    _count(p, "--seeds", 1, "landings per scenario (seeds 0..N-1)")
    p.add_argument("--camera", default="ardrone", help="camera profile (ardrone, qlab)")
    _amount(p, "--rate", 5.0, "control loop rate, Hz")
    _amount(p, "--max-seconds", 120.0, "a flight that has not landed by then fails")
    p.add_argument("--workers", type=workers, default=2, help="processes")
    p.add_argument(
        "--wind",
        type=_checked(_non_negative_number, "--wind"),
        default=0.0,
        help="mean wind, m/s, with Dryden turbulence and gusts (0: calm)",
    )
    _choice(
        p,
        "--start",
        ("aligned", "offset"),
        "aligned: the marker nearly straight ahead; offset: up to 2 m to the side",
    )
    p.add_argument("--no-video", action="store_true", help="skip the videos")
    p.set_defaults(func=_cmd_fly)

    p = _command(sub, "train", "train a DQN on the detection, descent or landing task", [world])
    p.add_argument(
        "task",
        nargs="?",
        choices=DISCRETE_TASKS,
        help=f"one of {', '.join(DISCRETE_TASKS)} (default: the config file's task)",
    )
    p.add_argument(
        "--out", type=out_folder, required=True, help="run folder (config, scalars, checkpoint)"
    )
    p.add_argument(
        "--preset", default="cpu", choices=list(PRESETS), help="the settings a config starts from"
    )
    p.add_argument("--config", help="TOML file of TrainConfig fields (configs/<model>/stageN.toml)")
    _count(p, "--steps", None, "macro-steps in all (default: the config's)")
    _count(p, "--num-envs", None, "envs stepped together (default: the config's)")
    p.add_argument(
        "--seed",
        type=_checked(checks.seed, "--seed"),
        default=None,
        help="training seed (default: the config's)",
    )
    p.add_argument(
        "--eval-textures",
        default=None,
        help="textures of the periodic evaluation that picks the model (default: the"
        " training textures from unseen start poses)",
    )
    p.add_argument(
        "--init-from", default=None, help="start from this model's weights (fine-tuning)"
    )
    p.add_argument(
        "--init-trunk-from",
        default=None,
        help="the trunk to start from (deckland pretrain-trunk; default: the config's)",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    group.add_argument(
        "--force", action="store_true", help="delete the run already in --out and start over"
    )
    p.set_defaults(func=_cmd_train)

    p = _command(
        sub, "train-sb3", "train SB3's PPO on the continuous landing at sea (the sb3 extra)"
    )
    p.add_argument(
        "--config", help="TOML file of SB3Config fields (configs/sb3-ppo-sea/recipe.toml)"
    )
    p.add_argument(
        "--out", type=out_folder, required=True, help="run folder (config, scalars, model.zip)"
    )
    _count(p, "--steps", None, "PPO's env steps in all (default: the config's)")
    p.add_argument(
        "--seed", type=_checked(checks.seed, "--seed"), default=None, help="training seed"
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    group.add_argument(
        "--force", action="store_true", help="delete the run already in --out and start over"
    )
    p.set_defaults(func=_cmd_train_sb3)

    p = _command(
        sub, "pretrain-trunk", "pre-train the Q-network's trunk on labelled frames", [world]
    )
    p.add_argument(
        "task", nargs="?", choices=DISCRETE_TASKS, help="the task (default: the config file's)"
    )
    p.add_argument("--config", help="TOML file of TrainConfig fields (layout, textures, world)")
    p.add_argument(
        "--preset", default="cpu", choices=list(PRESETS), help="the settings a config starts from"
    )
    _count(p, "--frames", 20_000, "labelled frames to render")
    _count(p, "--updates", 2_000, "minibatch updates of 64 frames")
    p.add_argument(
        "--seed",
        type=_checked(checks.seed, "--seed"),
        default=None,
        help="seed of the frames and the updates (default: the config's)",
    )
    p.add_argument("--out", required=True, help="the trunk's model file (.safetensors)")
    p.set_defaults(func=_cmd_pretrain_trunk)

    p = _command(sub, "recipes", "the recipes' runs: minutes, rates and validation curves")
    p.add_argument(
        "models", nargs="*", help="recipe names (default: the seven of scripts/train_models.sh)"
    )
    p.add_argument("--runs", default="runs", help="the folder holding runs/<model>/")
    _count(p, "--seeds", 1, "training seeds per recipe (SEEDS of train_models.sh)")
    p.add_argument("--out", help="also write the markdown table to this file")
    p.add_argument("--plot", help="also plot the validation curves to this image file")
    p.set_defaults(func=_cmd_recipes)

    p = _command(sub, "sweep", "training configurations as Ray Tune trials (the ray extra)")
    p.add_argument("config", help="TOML file of TrainConfig fields: the settings all trials share")
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=V1,V2",
        help="a setting's values to try (repeatable: the trials are the grid of them all)",
    )
    _count(p, "--seeds", 1, "training seeds per setting (0, 1, ...)")
    _count(p, "--steps", None, "macro-steps per trial (default: the config's)")
    p.add_argument(
        "--preset", default="cpu", choices=list(PRESETS), help="the settings a config starts from"
    )
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        default="local",
        help="'local' starts Ray on this machine; HOST:PORT joins a cluster (default: local)",
    )
    p.add_argument("--out", type=out_folder, default="results/sweep", help="output folder")
    p.set_defaults(func=_cmd_sweep)

    p = _command(sub, "eval", "success rate of an agent on a task", [env])
    p.add_argument("agent", help=AGENT_KINDS)
    p.add_argument("--episodes", type=episodes, default=100, help="episodes to score")
    p.add_argument("--json", action="store_true", help="print the full result as JSON")
    p.set_defaults(func=_cmd_eval)

    p = _command(sub, "marker-study", "largest detection distance against marker size")
    p.add_argument("--out", type=out_folder, default="results/marker_study", help="output folder")
    p.add_argument("--camera", default="ardrone", help="camera profile (ardrone, qlab)")
    _choice(
        p,
        "--camera-tier",
        ("off", "real"),
        "real: the calibrated real-camera model (blur, noise, exposure, JPEG)",
    )
    _choice(
        p,
        "--view",
        ("flat", "facing"),
        "flat: the marker on the deck; facing: upright at lens height, as table 4.1",
    )
    p.set_defaults(func=_cmd_marker_study)

    p = _command(sub, "pad-visibility", "how well the pad stands out from each texture")
    p.add_argument("--textures", default="test", help="an env textures argument")
    _amount(p, "--altitude", 20.0, "camera height in m")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=_cmd_pad_visibility)

    p = _command(sub, "ring-thresholds", "the touchdown ring detector's scores vs thresholds")
    p.add_argument(
        "--textures",
        default="train",
        choices=["train", "test"],
        help="train (validation frames) or test",
    )
    _count(p, "--frames", 100, "frames on the pad and off it, each")
    p.set_defaults(func=_cmd_ring_thresholds)

    p = _command(sub, "sea-states", "the deck's RMS motion per sea state vs STANAG 4154")
    p.add_argument("--episodes", type=episodes, default=32, help="seas per state")
    _amount(p, "--seconds", 900.0, "length of each sea")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.set_defaults(func=_cmd_sea_states)

    p = _command(
        sub, "heave-timing", "the hierarchy's heave-timed touchdown vs landing at once, at sea"
    )
    _split(p, "validation", "validation (where its settings were chosen) or test")
    p.add_argument(
        "--episodes",
        type=episodes,
        default=None,
        help="per sea state (default: the suite's 50; 40 with --trials, 30 with --following)",
    )
    p.add_argument(
        "--trials",
        action="store_true",
        help="the touchdown alone, in each timing it was chosen among (sea states 3-5)",
    )
    p.add_argument(
        "--following",
        action="store_true",
        help="the continuous landing's last descent alone, following the deck or not"
        " (sea states 3-5, calm and 6 m/s)",
    )
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.set_defaults(func=_cmd_heave_timing)

    p = _command(sub, "bench", "the evaluation protocol: agents x suites -> report")
    p.add_argument(
        "--agents",
        default=",".join(BENCH_AGENTS),
        help=f"comma-separated: {AGENT_KINDS}, human",
    )
    p.add_argument(
        "--suite",
        default="all",
        help="suites or groups, comma-separated: detection, descent, floating-detection,"
        " floating-descent, landing, sea-detection, sea-descent, sea-landing; thesis, sea,"
        " all",
    )
    _split(p, "test", "test (report) or validation (training textures, own seeds: choose on it)")
    p.add_argument(
        "--episodes",
        type=episodes,
        default=None,
        help="episodes per test (default: the protocol's, 100 per thesis test and 50 per sea test)",
    )
    p.add_argument("--workers", type=workers, default=None, help="processes (default: the cores)")
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="send the jobs to Ray: 'local' starts it on this machine, HOST:PORT joins a"
        " cluster (the ray extra)",
    )
    p.add_argument("--human", help="folder of saved `deckland play` sessions")
    p.add_argument("--out", type=out_folder, default="results/bench", help="output folder")
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--resume", action="store_true", help="keep the tests already finished in --out"
    )
    group.add_argument(
        "--force", action="store_true", help="delete the tests saved in --out and start over"
    )
    p.set_defaults(func=_cmd_bench)

    p = _command(sub, "play", "fly a benchmark test yourself from the keyboard")
    p.add_argument("--suite", default="detection", help="a suite of deckland bench")
    p.add_argument("--test", default="uniform textures", help="a test of that suite")
    p.add_argument("--episodes", type=episodes, default=5, help="episodes to fly")
    p.add_argument("--out", type=out_folder, default="results/human", help="sessions folder")
    p.add_argument("--keys", help="scripted key presses instead of the keyboard (testing)")
    p.add_argument("--window", action="store_true", help="a matplotlib window, not the terminal")
    p.set_defaults(func=_cmd_play)

    p = _command(sub, "demo", "hierarchy and classic pipeline land on the rocking vessel")
    p.add_argument("--out", type=out_folder, default="results/demo", help="output folder")
    p.add_argument("--episodes", type=episodes, default=20, help="hierarchy landings to score")
    _count(p, "--classic-flights", 4, "classic-pipeline landings")
    p.add_argument(
        "--models", default="marine", choices=["marine", "multi"], help="which shipped networks"
    )
    p.set_defaults(func=_cmd_demo)

    p = _command(sub, "register-model", "ship a training run's model inside the package")
    p.add_argument("name", help="lower-case words joined by '-', e.g. detection-marine")
    p.add_argument(
        "run",
        help="the run folder (with its model, summary.json, scalars.csv); a train-sb3 run's"
        " model.zip ships as its fp16 policy",
    )
    p.add_argument("--notes", help="a JSON object of extra facts to record")
    p.set_defaults(func=_cmd_register_model)

    p = _command(
        sub, "convert-model", "convert a model file of the old pickled format (trusted only)"
    )
    p.add_argument("old", help="the old .pt model file")
    p.add_argument("new", help="the new .safetensors file to write")
    p.add_argument(
        "--trust",
        action="store_true",
        help="you trust where OLD came from: reading a pickle can run code in it",
    )
    p.set_defaults(func=_cmd_convert_model)

    p = _command(sub, "figures", "measure every figure of the README and the docs again")
    p.add_argument(
        "--only",
        help="comma-separated measures (default: all but the training runs' (recipes,"
        " recipe-seeds), which need runs/ from scripts/train_models.sh; see docs/figures)",
    )
    p.add_argument(
        "--episodes",
        type=episodes,
        default=None,
        help="episodes per test (default: the protocol's, 100 per thesis test and 50 per sea test)",
    )
    _count(p, "--flights", 20, "classic-pipeline landings per scenario")
    p.add_argument("--workers", type=workers, default=None, help="processes (default: the cores)")
    p.add_argument("--docs", type=out_folder, default="docs", help="the docs folder")
    p.add_argument("--readme", default="README.md", help="the README whose blocks to replace")
    p.set_defaults(func=_cmd_figures)

    p = _command(sub, "bench-models", "the shipped models on their held-out tests")
    p.add_argument("--models", help="comma-separated names (default: all)")
    p.add_argument("--episodes", type=episodes, default=100, help="episodes per test")
    p.add_argument("--out", type=out_folder, default="results/models", help="output folder")
    p.add_argument(
        "--candidates",
        metavar="PATTERN",
        help="model files to test instead, played as the shipped ones, with {model} for the"
        " name: runs/{model}/run/model.safetensors (scripts/train_models.sh's runs)",
    )
    p.set_defaults(func=_cmd_bench_models)

    p = _command(sub, "bench-speed", "simulator speed against QLaB", [env_id])
    _count(p, "--steps", 2000, "macro-steps for the single env")
    _count(p, "--num-envs", 64, "envs of the vector env")
    _count(p, "--batch-steps", 60, "batched steps (each num-envs)")
    _count(p, "--frames", 2000, "frames rendered on their own")
    _count(p, "--threads", 1, "OpenCV threads (1 = one core)")
    p.add_argument("--updates", action="store_true", help="also time DQN training updates")
    _count(p, "--torch-threads", 2, "torch threads for --updates")
    p.add_argument(
        "--json",
        type=checks.for_argparse(checks.output_file, "--json"),
        help="also write the figures to this file",
    )
    p.set_defaults(func=_cmd_bench_speed)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; a ValueError (bad input) is one line on stderr and exit code 2."""
    args = build_parser().parse_args(argv)
    if getattr(args, "frame_hz", None) == 0:
        args.frame_hz = None
    try:
        return args.func(args)
    except files.Interrupted as error:
        print(f"deckland: stopped: {error}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("deckland: stopped by Ctrl-C; nothing was left half-written", file=sys.stderr)
        return 130
    except ValueError as error:
        print(f"deckland: error: {error}", file=sys.stderr)
        return 2
    except (PermissionError, FileNotFoundError, IsADirectoryError, NotADirectoryError) as error:
        # The paths were checked at the start; this is a disk that changed under the run.
        print(
            f"deckland: error: cannot write {error.filename!r}: {error.strerror}", file=sys.stderr
        )
        return 2
    except ModuleNotFoundError as error:
        extra = OPTIONAL_MODULES.get((error.name or "").split(".")[0])
        if extra is None:
            raise
        print(
            f"deckland: error: {args.command} needs {error.name}, which is not installed:"
            f" pip install 'deckland[{extra}]' (or bash scripts/setup.sh {extra})",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    sys.exit(main())
