"""Training a DQN on a landing task: ``train(config, out)`` runs or resumes a run.

Batched acting on a native vector env, ε-greedy after a random or expert pre-fill
(with DQfD's optional pre-training on the demonstrations), partitioned or uniform
replay, (double) DQN updates, periodic greedy evaluation that keeps the best weights,
scalars, and checkpoints from which ``resume=True`` continues exactly.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import shutil
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from deckland import checks, files
from deckland.agents.dqn import DQNAgent
from deckland.agents.serialization import export_model
from deckland.envs.tasks import TASKS
from deckland.evaluation import evaluate
from deckland.training.checkpoint import CHECKPOINT, load_checkpoint, save_checkpoint
from deckland.training.config import VALIDATION_SEED, TrainConfig
from deckland.training.log import SCALARS, ScalarLog, log_losses, progress_bar
from deckland.training.state import RunState, labels, new_state, stored_done

MODEL, BEST, LAST = "model.safetensors", "best.safetensors", "last.safetensors"
"""A run's exported weights: ``model.safetensors`` (what to use: the best evaluated),
``best.safetensors``, ``last.safetensors`` (the weights at the end)."""
SUMMARY = "summary.json"
"""Steps, updates, wall-clock and the chosen weights of a finished run."""
CONFIG = "config.json"
TENSORBOARD = "tensorboard"


def run_files(out: Path) -> list[Path]:
    """The files (and TensorBoard folder) of a run in ``out`` that exist."""
    names = (CHECKPOINT, CONFIG, SCALARS, MODEL, BEST, LAST, SUMMARY, TENSORBOARD)
    return [out / name for name in names if (out / name).exists()]


@contextlib.contextmanager
def _stop_requests():
    """A list that SIGINT/SIGTERM append their name to, so the loop saves a checkpoint at
    the next consistent point and stops; a second signal stops at once (the checkpoint on
    disk, written atomically, is still whole)."""
    requested: list[str] = []
    if threading.current_thread() is not threading.main_thread():
        yield requested  # signal handlers can only be set from the main thread
        return

    def request(signum, frame):
        if requested:
            raise KeyboardInterrupt
        requested.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, request) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield requested
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _stop_if_requested(state: RunState, out: Path, requested: list[str]) -> None:
    if requested:
        save_checkpoint(state, out)
        raise files.Interrupted(
            f"{requested[0]} at step {state.step} (update {state.updates}): checkpoint saved in"
            f" {out}; continue with --resume"
        )


def _explore(state: RunState, n_actions: int, k: int) -> np.ndarray:
    bias = state.config.descend_bias
    if bias <= 0:
        return state.rng.integers(0, n_actions, k)
    favoured = TASKS[state.config.task].explore_action
    others = [a for a in range(n_actions) if a != favoured]
    pick = state.rng.random(k) < bias
    return np.where(pick, favoured, state.rng.choice(others, k))


def _act(state: RunState) -> np.ndarray:
    config, n = state.config, state.config.num_envs
    n_actions = state.envs.single_action_space.n
    if state.step < config.prefill:
        if config.prefill_policy == "random":
            return _explore(state, n_actions, n)
        noisy = state.rng.random(n) < config.expert_noise
        return np.where(noisy, _explore(state, n_actions, n), state.expert)
    greedy = state.learner.q_values(state.obs).argmax(axis=1)
    explore = state.rng.random(n) < config.epsilon(state.step - config.prefill)
    return np.where(explore, _explore(state, n_actions, n), greedy)


def _evaluate_and_keep_best(
    state: RunState, out: Path, log, write, pretraining: bool = False, on_evaluation=None
):
    """Evaluate the policy weights; keep them as ``best.safetensors`` if no earlier evaluation beat
    them; ``on_evaluation(step, success)`` hears of each (a sweep's scheduler)."""
    config = state.config
    policy = state.learner.policy_network
    result = evaluate(
        DQNAgent(policy, config.task),
        config.env_id,
        config.eval_episodes,
        seed=VALIDATION_SEED,
        progress=False,
        **config.evaluation_kwargs(),
    )
    policy.train()
    success = result["success_rate"]
    # The run's clock at each evaluation gives its minutes to a validation target.
    if pretraining:
        log.add("pretrain/eval_success_rate", success, state.pretrained)
        log.add("pretrain/eval_wall_clock_s", state.seconds, state.pretrained)
    else:
        log.add("eval/success_rate", success, state.step)
        log.add("eval/wall_clock_s", state.seconds, state.step)
    # Ties go to the later weights: as good, and trained on more data.
    if success >= state.best_success:
        state.best_success, state.best_step = success, state.step
        export_model(policy, config.task, out / BEST)
        when = f"pre-training update {state.pretrained}" if pretraining else f"step {state.step}"
        write(f"{when}: evaluation {success:.3f} (best)")
    if on_evaluation is not None:
        on_evaluation(state.step, success)


def _pretrain(
    state: RunState, out: Path, log, progress: bool, requested: list[str], on_evaluation=None
) -> None:
    """DQfD's pre-training phase: updates on the demonstrations of the pre-fill alone.

    Why: on the land detection, DQN training had plateaued, and supervised updates on
    expert frames reached the same closed-loop success in far fewer updates (the
    figures are in the docs: training). Target syncs, evaluations and checkpoints keep
    the main loop's spacing, counted in updates (one per ``update_every`` steps).
    """
    config = state.config
    per = max(1, config.update_every)
    sync_every = max(1, config.target_sync // per)
    eval_every = max(1, config.eval_every // per)
    checkpoint_every = max(1, config.checkpoint_every // per)
    bar = progress_bar(
        config.pretrain_updates, state.pretrained, f"pre-train {config.task}", "update", progress
    )
    started, seconds_before = time.perf_counter(), state.seconds
    try:
        while state.pretrained < config.pretrain_updates:
            stats = state.learner.update(state.replay.sample(state.rng, config.batch_size))
            state.pretrained += 1
            if state.pretrained % 100 == 0:
                log_losses(log, config, stats, "pretrain", state.pretrained)
            if state.pretrained % sync_every == 0:
                state.learner.sync_target()
            done = state.pretrained == config.pretrain_updates
            state.seconds = seconds_before + time.perf_counter() - started
            if state.pretrained % eval_every == 0 or done:
                _evaluate_and_keep_best(
                    state, out, log, bar.write, pretraining=True, on_evaluation=on_evaluation
                )
                state.seconds = seconds_before + time.perf_counter() - started
            bar.update(1)
            if state.pretrained % checkpoint_every == 0 or done:
                save_checkpoint(state, out)
            _stop_if_requested(state, out, requested)
    finally:
        bar.close()


def train(
    config: TrainConfig,
    out: str | Path,
    resume: bool = False,
    progress: bool = True,
    force: bool = False,
    on_evaluation: Callable[[int, float], None] | None = None,
) -> RunState:
    """Run (or continue) a training run into folder ``out``; ``on_evaluation(step,
    success)`` is called after each periodic evaluation.

    A folder that holds a run is refused unless ``resume`` (continue it) or ``force``
    (delete its run files and start over). Everything is checked and built before the
    folder is touched, so a failed start leaves nothing behind. SIGINT/SIGTERM save a
    checkpoint and raise ``deckland.files.Interrupted``.
    """
    out = checks.output_folder("--out", out)
    existing = run_files(out)
    if resume and not (out / CHECKPOINT).is_file() and (out / CONFIG).is_file():
        # Started, but stopped before its first checkpoint: nothing to lose by starting again.
        resume, force = False, True
    if resume:
        state = load_checkpoint(out, config)
    elif existing and not force:
        raise ValueError(
            f"{out} holds a run; use --resume to continue it, or --force to start over"
        )
    else:
        state = new_state(config)
    torch.set_num_threads(config.torch_threads)
    if not resume:
        for path in existing:  # --force: the old run's files go, nothing else in the folder
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    out.mkdir(parents=True, exist_ok=True)
    files.write_text(out / CONFIG, json.dumps(dataclasses.asdict(config), indent=2))
    log = ScalarLog(out, (state.step, state.pretrained) if resume else None)
    bar = progress_bar(config.steps, state.step, f"train {config.task}", "step", progress)
    with _stop_requests() as requested, contextlib.ExitStack() as closing:
        closing.callback(log.close)
        closing.callback(bar.close)
        _train_loop(state, out, log, bar, progress, requested, on_evaluation)
    return state


def _train_loop(
    state: RunState, out: Path, log, bar, progress: bool, requested: list, on_evaluation=None
) -> None:
    """The acting, learning, evaluating and checkpointing loop up to ``config.steps``."""
    config, n = state.config, state.config.num_envs
    started, started_step, seconds_before = time.perf_counter(), state.step, state.seconds
    while state.step < config.steps:
        if state.step >= config.prefill and state.pretrained < config.pretrain_updates:
            _pretrain(state, out, log, progress, requested, on_evaluation)
        actions = _act(state)
        next_obs, rewards, terminated, truncated, infos = state.envs.step(actions)
        for i in range(n):
            if state.skip[i]:  # the autoreset step: no transition, a new episode starts
                continue
            state.replay.add(
                state.obs[i],
                int(actions[i]),
                float(rewards[i]),
                next_obs[i],
                stored_done(config, bool(terminated[i]), bool(truncated[i])),
                bool(state.episode_start[i]),
                expert_action=int(state.expert[i]),
                pad_cell=int(state.pad_cell[i]),
                pad_offset=state.pad_offset[i],
            )
        state.returns += np.where(state.skip, 0.0, rewards)
        ended = (terminated | truncated) & ~state.skip
        for i in np.flatnonzero(ended):
            state.episodes += 1
            state.recent = (state.recent + [(float(state.returns[i]), bool(infos["success"][i]))])[
                -100:
            ]
            state.returns[i] = 0.0
        state.episode_start = state.skip.copy()
        state.skip = terminated | truncated
        state.obs = next_obs
        for name, value in labels(config.task, infos, state.learner.online.grid).items():
            setattr(state, name, value)
        previous = state.step
        state.step += n
        # One update per `update_every` macro-steps after the pre-fill; counted from
        # the step so that a resumed run updates exactly when an unbroken one would.
        due = max(0, state.step - config.prefill) // config.update_every
        while state.updates < due:
            stats = state.learner.update(state.replay.sample(state.rng, config.batch_size))
            state.updates += 1
            if state.updates % 100 == 0:
                log_losses(log, config, stats, "losses", state.step)
        if previous // config.target_sync != state.step // config.target_sync:
            state.learner.sync_target()
        bar.update(n)
        if previous // 1000 != state.step // 1000 and state.recent:
            rate = (state.step - started_step) / max(1e-9, time.perf_counter() - started)
            log.add(
                "charts/episode_reward",
                float(np.mean([r for r, _ in state.recent])),
                state.step,
            )
            log.add("charts/success_rate", float(np.mean([s for _, s in state.recent])), state.step)
            log.add(
                "charts/epsilon",
                config.epsilon(max(0, state.step - config.prefill)),
                state.step,
            )
            log.add("charts/SPS", rate, state.step)
            bar.set_postfix(success=f"{np.mean([s for _, s in state.recent]):.2f}")
        state.seconds = seconds_before + time.perf_counter() - started
        # Evaluations start with the learning: during the pre-fill the weights stand still.
        if previous // config.eval_every != state.step // config.eval_every and state.updates > 0:
            _evaluate_and_keep_best(state, out, log, bar.write, on_evaluation=on_evaluation)
            state.seconds = seconds_before + time.perf_counter() - started
        if previous // config.checkpoint_every != state.step // config.checkpoint_every:
            save_checkpoint(state, out)
        _stop_if_requested(state, out, requested)
    save_checkpoint(state, out)
    export_model(state.learner.policy_network, config.task, out / LAST)
    # model.safetensors: the best evaluated weights (a checkpoint-selection rule, as SB3's
    # EvalCallback keeps best_model); the last ones when no evaluation ran.
    chosen = out / (BEST if (out / BEST).is_file() else LAST)
    with files.atomic_path(out / MODEL) as tmp:
        shutil.copyfile(chosen, tmp)
    files.write_text(
        out / SUMMARY,
        json.dumps(
            {
                "steps": state.step,
                "updates": state.updates,
                "pretrain_updates": state.pretrained,
                "episodes": state.episodes,
                "wall_clock_s": round(state.seconds, 1),
                "init_from": config.init_from,
                "model": chosen.name,
                "best_step": state.best_step if chosen.name == BEST else state.step,
                "best_evaluation": state.best_success if chosen.name == BEST else None,
            },
            indent=2,
        ),
    )
