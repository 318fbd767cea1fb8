"""Training a DQN on a landing task: config, loop, logs, checkpoints, exact resume, models.

``train(config, out)`` runs ``config.steps`` macro-steps of batched acting (a native
vector env), ε-greedy with a random-policy pre-fill, partitioned or uniform replay,
(double) DQN updates, periodic greedy evaluation on held-out textures, CSV scalars
(and TensorBoard when installed), and a checkpoint — networks, optimiser, replay, the
envs and every random generator — from which ``resume=True`` continues exactly.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import os
import pickle
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.dqn import INPUT_NORMS, DQNAgent, DQNLearner, QNetwork, pad_cells
from deckland.agents.expert import body_offsets, expert_actions_from_infos
from deckland.agents.models import TASK_ENVS
from deckland.agents.replay import PartitionedReplay, ReplayBuffer
from deckland.bench.evaluate import evaluate

TASKS = TASK_ENVS
"""Task name → env id (``landing``: the thesis's single-DQN baseline, all in one net)."""
DESCEND_ACTIONS = {"detection": 4, "descent": 4, "landing": 5}
"""The action exploration's bias ρ favours (the descent's "descend"; detection: trigger)."""
CHECKPOINT = "checkpoint.pt"
MODEL, BEST, LAST = "model.pt", "best.pt", "last.pt"
"""A run's exported weights: ``model.pt`` (what to use: the best evaluated), ``best.pt``,
``last.pt`` (the weights at the end)."""


@dataclass(frozen=True)
class TrainConfig:
    """Every setting of a training run (saved as ``config.json`` beside it)."""

    task: str = "detection"
    """``detection``, ``descent`` or ``landing`` (one network for the whole landing)."""
    textures: str | tuple[str, ...] = "train"
    """Training texture set (``train``, ``water-train``, ``single``, …) or a list of
    texture names, drawn uniformly: a name listed k times is drawn k times as often (to
    weight the grounds where the pad is hard to see, ``deckland pad-visibility``)."""
    eval_textures: str | None = None
    """Textures of the periodic evaluation, which also picks the exported weights
    (``model.pt`` holds the best evaluated ones). None: the training textures from start
    poses that training never draws (seeds 10 000+), a validation set, so the test
    textures stay unseen until the benchmark."""
    platform: str = "static"
    """Platform during training (the thesis trained marine models on a fixed deck)."""
    marker: str = "mbzirc"
    steps: int = 100_000
    """Macro-steps (environment transitions) in all."""
    num_envs: int = 8
    """Envs acting in one batch (one forward pass for all)."""
    layout: str = "qlab"
    """Q-network layout: ``qlab`` or ``thesis``."""
    input_norm: str = "unit"
    """How frames enter the network: ``unit`` ([0, 1], the SPEC's) or ``frame`` (each
    frame standardised, so that a faint pad on a smooth ground is not faint to the
    network; ``deckland.agents.dqn.standardise_frames``)."""
    double: bool = True
    """Double-DQN targets."""
    lr: float = 2.5e-4
    gamma: float = 0.99
    batch_size: int = 32
    target_sync: int = 10_000
    """Macro-steps between target-network syncs (thesis: 10 000 detection, 30 000 descent)."""
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_decay_steps: int = 500_000
    prefill: int = 10_000
    """Transitions from the pre-fill policy before learning starts."""
    prefill_policy: str = "random"
    """``random`` (the thesis) or ``expert`` (demonstrations of the privileged expert)."""
    expert_noise: float = 0.0
    """Probability of a random action in each expert pre-fill step (wider coverage)."""
    expert_weight: float = 0.0
    """λ of DQfD's large-margin loss on the expert's actions (0: plain DQN). The expert's
    action is recorded for every transition, so with λ > 0 the agent also learns from
    the expert in the states it visits itself."""
    expert_margin: float = 0.8
    """The margin of that loss (DQfD: 0.8)."""
    pretrain_updates: int = 0
    """DQfD's pre-training phase: once the expert pre-fill is in the replay, this many
    updates (the whole loss: TD, large margin, auxiliaries) on those demonstrations alone,
    before the agent first acts. 0: none. Needs ``prefill_policy = "expert"``."""
    pad_weight: float = 0.0
    """Weight of the auxiliary pad-localisation loss (which feature-map cell holds the
    pad; the simulator knows). 0: none, as in the thesis."""
    optimizer: str = "rmsprop"
    """``rmsprop`` (the thesis: decay 0.99, ε 1e-6) or ``adam`` (ε 1.5e-4)."""
    offset_weight: float = 0.0
    """Weight of the auxiliary regression of the pad's body-frame offset from the hidden
    layer. 0: none, as in the thesis."""
    init_from: str | None = None
    """A model file (or shipped model name) whose weights start the run (fine-tuning,
    e.g. a marine model from the land one); None: Glorot initialisation."""
    update_every: int = 4
    """Macro-steps per gradient update."""
    value_bound: float | None = None
    """Clamp bootstrapped values to [−b, b] (the tasks' returns lie in [−1, 1]); None: no
    clamp, as in the thesis (whose Q-max overshot 1 in the descent, its Fig. 5.4)."""
    terminal_timeouts: bool = False
    """Store a time-out as a terminal transition (no bootstrap), so that hovering until the
    step limit is worth its step costs, not the values of the states it hovers over.
    False: bootstrap through time-outs, as the thesis does (the time limit is not part
    of the state)."""
    average_decay: float = 0.0
    """d of the moving average of the weights that is evaluated and exported (θ̄ ← d·θ̄ +
    (1 − d)·θ per update); 0: the raw online weights, as in the thesis."""
    replay: str = "partitioned"
    """``partitioned`` (positive / negative / neutral) or ``uniform``."""
    replay_capacities: tuple[int, int, int] = (20_000, 20_000, 160_000)
    replay_fractions: tuple[float, float, float] = (0.25, 0.25, 0.5)
    uniform_capacity: int = 200_000
    descend_bias: float = 0.0
    """ρ: probability of "descend" among exploratory actions (descent task)."""
    texture_every: int = 50
    """Episodes between texture changes (thesis: 50)."""
    pad_shading: bool = False
    """Training envs shade the deck at random each episode (``ImageEffects.
    random_pad_shading``), so that the pad's brightness against the ground is no cue;
    evaluations see it unshaded, as the benchmark does."""
    altitude_low: float | None = None
    """Set: training episodes start at a height drawn in [altitude_low, 20 m] (detection),
    so that the net also finds the pad from lower down; evaluations start at 20 m, as the
    headline test does."""
    altitude_low_share: float = 1.0
    """With ``altitude_low``: the share of training episodes that draw their start height
    (the rest start at 20 m). Measured: with every episode drawn in 10-20 m the land
    detection learnt 10 m (0.94) but fell from 0.98 to 0.86 at 20 m within 4.5k
    pre-training updates."""
    start_box: float | None = None
    """Side of the start square in m (None: the task's own; small for sanity checks)."""
    eval_every: int = 10_000
    """Macro-steps between evaluations (and so between candidates for ``model.pt``)."""
    eval_episodes: int = 42
    checkpoint_every: int = 10_000
    bf16: bool = False
    """bfloat16 autocast for the network (AMX on this CPU)."""
    torch_threads: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        # TOML and config.json give lists; tuples keep a config comparable with the one
        # saved in a checkpoint (resume checks that they are equal) and hashable.
        for name in ("textures", "eval_textures", "replay_capacities", "replay_fractions"):
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; valid: {', '.join(TASKS)}")
        if self.prefill_policy not in ("random", "expert"):
            raise ValueError(
                f"unknown prefill_policy {self.prefill_policy!r}; valid: random, expert"
            )
        if (
            not 0.0 <= self.expert_noise <= 1.0
            or min(self.expert_weight, self.pad_weight, self.offset_weight) < 0
        ):
            raise ValueError(
                "expert_noise must lie in [0, 1]; expert_weight, pad_weight and"
                " offset_weight must be >= 0"
            )
        if self.pretrain_updates < 0 or (
            self.pretrain_updates > 0 and self.prefill_policy != "expert"
        ):
            raise ValueError(
                f"pretrain_updates={self.pretrain_updates} needs to be >= 0, and > 0 only with"
                ' prefill_policy = "expert" (it learns from the demonstrations in the pre-fill)'
            )
        if self.input_norm not in INPUT_NORMS:
            raise ValueError(
                f"unknown input_norm {self.input_norm!r}; valid: {', '.join(INPUT_NORMS)}"
            )
        if self.optimizer not in ("rmsprop", "adam"):
            raise ValueError(f"unknown optimizer {self.optimizer!r}; valid: rmsprop, adam")
        if self.replay not in ("partitioned", "uniform"):
            raise ValueError(f"unknown replay {self.replay!r}; valid: partitioned, uniform")
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"TrainConfig.{f.name} must be finite, got {value}")
        if self.steps < 1 or self.num_envs < 1 or self.batch_size < 1:
            raise ValueError("steps, num_envs and batch_size must be >= 1")
        if not 0.0 < self.altitude_low_share <= 1.0:
            raise ValueError(
                f"altitude_low_share must lie in (0, 1], got {self.altitude_low_share}"
            )
        if not 0.0 <= self.descend_bias < 1.0:
            raise ValueError(f"descend_bias must lie in [0, 1), got {self.descend_bias}")

    @property
    def env_id(self) -> str:
        return TASKS[self.task]

    def epsilon(self, step: int) -> float:
        frac = min(1.0, step / max(1, self.epsilon_decay_steps))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


PRESETS = {
    # The thesis's hyper-parameters (§5.3): 500k-step ε decay, 10k/30k target sync.
    "thesis": {},
    "thesis-descent": {"target_sync": 30_000, "descend_bias": 0.5},
    # Sized for this 2-core CPU, where an update of the network costs ~0.2 s and the
    # simulator ~0.5 ms a step: learn as much as possible from each update. DQN from
    # demonstrations (expert pre-fill, large-margin loss on the expert's action in every
    # stored state), an auxiliary pad-localisation loss, Adam, larger batches, a short ε
    # schedule (the expert has already explored), frequent target syncs. fp32 on both
    # cores: bf16 autocast is ~9x slower on this AVX2-only CPU. Against the greedy
    # policy's churn and the overestimation the thesis saw: bootstrapped values bounded
    # to the returns' range, a moving average of the weights, and the best evaluation
    # kept (measured on the land descent, evaluations 200 updates apart: raw weights 0.73,
    # 0.13, 0.85, 0.44; bounded and averaged 0.96, 0.96, 0.92, 0.92).
    "cpu": {
        "optimizer": "adam",
        "lr": 3e-4,
        "prefill": 20_000,
        "prefill_policy": "expert",
        "expert_noise": 0.3,
        "expert_weight": 1.0,
        "pad_weight": 1.0,
        "offset_weight": 1.0,
        "batch_size": 64,
        "update_every": 4,
        "num_envs": 16,
        "epsilon_start": 0.2,
        "epsilon_end": 0.05,
        "epsilon_decay_steps": 20_000,
        "target_sync": 2_000,
        "replay_capacities": (20_000, 20_000, 100_000),
        "average_decay": 0.995,
        "value_bound": 1.0,
        "eval_every": 2_000,
        "eval_episodes": 64,
        "checkpoint_every": 10_000,
        "torch_threads": 2,
    },
}


def config_from(preset: str = "cpu", toml_path: str | None = None, **overrides) -> TrainConfig:
    """A config from a preset, then a TOML file, then explicit overrides."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; valid: {', '.join(PRESETS)}")
    values = dict(PRESETS[preset])
    if overrides.get("task") == "descent" and preset == "thesis":
        values.update(PRESETS["thesis-descent"])
    if toml_path:
        path = Path(toml_path)
        if not path.is_file():
            raise ValueError(f"config file {str(path)!r} does not exist")
        values.update(tomllib.loads(path.read_text()))
    values.update({k: v for k, v in overrides.items() if v is not None})
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    unknown = set(values) - names
    if unknown:
        valid = ", ".join(sorted(names))
        raise ValueError(f"unknown config keys {sorted(unknown)}; valid: {valid}")
    return TrainConfig(**values)


@dataclass
class RunState:
    """Everything a run needs to continue exactly where it stopped."""

    config: TrainConfig
    learner: DQNLearner
    replay: object
    envs: object
    obs: np.ndarray
    episode_start: np.ndarray
    skip: np.ndarray
    rng: np.random.Generator
    step: int = 0
    updates: int = 0
    episodes: int = 0
    returns: np.ndarray = field(default_factory=lambda: np.zeros(0))
    recent: list = field(default_factory=list)
    expert: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    """The expert's action in each env's current observation."""
    pad_cell: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    """The feature-map cell of the pad in each env's current observation (−1: none)."""
    pad_offset: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """The pad's body-frame offset (m) in each env's current observation."""
    seconds: float = 0.0
    """Wall-clock seconds of training so far, summed over resumed pieces."""
    best_success: float = -1.0
    """The best periodic evaluation so far (its weights are ``best.pt``); −1: none yet."""
    best_step: int = 0
    pretrained: int = 0
    """Pre-training updates done (``TrainConfig.pretrain_updates``)."""


def stored_done(config: TrainConfig, terminated: bool, truncated: bool) -> bool:
    """Whether a transition is stored as terminal (its target does not bootstrap)."""
    return terminated or (config.terminal_timeouts and truncated)


def _make_replay(config: TrainConfig):
    if config.replay == "partitioned":
        return PartitionedReplay(config.replay_capacities, config.replay_fractions)
    return ReplayBuffer(config.uniform_capacity)


def _new_state(config: TrainConfig) -> RunState:
    torch.manual_seed(config.seed)
    envs = gym.make_vec(
        config.env_id,
        num_envs=config.num_envs,
        vectorization_mode="vector_entry_point",
        textures=config.textures,
        platform=config.platform,
        marker=config.marker,
        texture_every=config.texture_every,
        start_box=config.start_box,
        pad_shading=config.pad_shading,
        altitude_low=config.altitude_low,
        altitude_low_share=config.altitude_low_share,
    )
    obs, infos = envs.reset(seed=config.seed)
    learner = _make_learner(config, envs.single_action_space.n)
    if config.init_from:
        from deckland.agents.models import load_model

        learner.reset_weights(load_model(config.init_from).network.state_dict())
    n = config.num_envs
    return RunState(
        config,
        learner,
        _make_replay(config),
        envs,
        obs,
        np.ones(n, bool),
        np.zeros(n, bool),
        np.random.default_rng(config.seed),
        returns=np.zeros(n),
        **_labels(config.task, infos, learner.online.grid),
    )


def _labels(task: str, infos: dict, grid: int) -> dict[str, np.ndarray]:
    """What the simulator knows of each env's current observation, stored beside it: the
    expert's action, the pad's feature-map cell and its body-frame offset."""
    return {
        "expert": expert_actions_from_infos(task, infos),
        "pad_cell": pad_cells(infos["pad_pixel"], grid),
        "pad_offset": body_offsets(infos["offset"], infos["uav_yaw"]),
    }


def _make_learner(config: TrainConfig, n_actions: int) -> DQNLearner:
    return DQNLearner(
        n_actions,
        config.layout,
        config.lr,
        config.gamma,
        config.double,
        config.bf16,
        expert_weight=config.expert_weight,
        expert_margin=config.expert_margin,
        pad_weight=config.pad_weight,
        optimizer=config.optimizer,
        offset_weight=config.offset_weight,
        average_decay=config.average_decay,
        value_bound=config.value_bound,
        input_norm=config.input_norm,
    )


def _explore(state: RunState, n_actions: int, k: int) -> np.ndarray:
    bias = state.config.descend_bias
    if bias <= 0:
        return state.rng.integers(0, n_actions, k)
    favoured = DESCEND_ACTIONS[state.config.task]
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


def save_checkpoint(state: RunState, out: Path) -> Path:
    """Atomically write everything (replay and envs included) to ``out/checkpoint.pt``."""
    payload = {
        "format": "deckland-checkpoint-1",
        "config": dataclasses.asdict(state.config),
        "online": state.learner.online.state_dict(),
        "target": state.learner.target.state_dict(),
        "pad_head": state.learner.pad_head.state_dict(),
        "offset_head": state.learner.offset_head.state_dict(),
        "average": None if state.learner.average is None else state.learner.average.state_dict(),
        "optimizer": state.learner.optimizer.state_dict(),
        "torch_rng": torch.get_rng_state(),
        "rest": pickle.dumps(
            {
                k: getattr(state, k)
                for k in (
                    "replay",
                    "envs",
                    "obs",
                    "episode_start",
                    "skip",
                    "rng",
                    "step",
                    "updates",
                    "episodes",
                    "returns",
                    "recent",
                    "expert",
                    "pad_cell",
                    "pad_offset",
                    "seconds",
                    "best_success",
                    "best_step",
                    "pretrained",
                )
            }
        ),
    }
    path = out / CHECKPOINT
    tmp = out / (CHECKPOINT + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(out: Path, config: TrainConfig) -> RunState:
    path = out / CHECKPOINT
    if not path.is_file():
        raise ValueError(f"no checkpoint to resume in {str(out)!r}: run without --resume first")
    try:
        payload = torch.load(path, weights_only=False)
    except Exception as error:
        raise ValueError(
            f"checkpoint {str(path)!r} is corrupt ({error}); delete it and"
            " start again, or restore a copy"
        ) from error
    if payload.get("format") != "deckland-checkpoint-1":
        raise ValueError(f"{str(path)!r} is not a deckland training checkpoint")
    saved = TrainConfig(**payload["config"])
    if dataclasses.replace(saved, steps=config.steps) != config:
        raise ValueError(
            f"checkpoint {str(path)!r} was made with another config; resume with"
            " the same settings (only --steps may change)"
        )
    rest = pickle.loads(payload["rest"])
    learner = _make_learner(config, rest["envs"].single_action_space.n)
    learner.online.load_state_dict(payload["online"])
    learner.target.load_state_dict(payload["target"])
    learner.pad_head.load_state_dict(payload["pad_head"])
    learner.offset_head.load_state_dict(payload["offset_head"])
    if learner.average is not None:
        learner.average.load_state_dict(payload["average"])
    learner.optimizer.load_state_dict(payload["optimizer"])
    torch.set_rng_state(payload["torch_rng"])
    return RunState(config=config, learner=learner, **rest)


class ScalarLog:
    """Namespaced scalars to ``scalars.csv`` (and TensorBoard when it is installed)."""

    def __init__(self, out: Path, resumed_at: tuple[int, int] | None = None) -> None:
        """A fresh run starts the file again. A resumed run (``resumed_at``: the
        checkpoint's step and pre-training updates) keeps the rows up to there and drops
        the ones a killed run wrote after it, which the resumed run writes again."""
        self.path = out / "scalars.csv"
        kept = []
        if resumed_at is not None and self.path.is_file():
            step, pretrained = resumed_at
            with self.path.open(newline="") as old:
                for row in list(csv.reader(old))[1:]:
                    limit = pretrained if row[1].startswith("pretrain/") else step
                    if int(row[0]) <= limit:
                        kept.append(row)
        self.file = self.path.open("w", newline="")
        self.writer = csv.writer(self.file)
        self.writer.writerows([["step", "name", "value"], *kept])
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(out / "tensorboard"))
        except Exception:  # tensorboard is optional
            self.tb = None

    def add(self, name: str, value: float, step: int) -> None:
        self.writer.writerow([step, name, f"{value:.6g}"])
        self.file.flush()  # readable while the run goes on, and complete if it is killed
        if self.tb is not None:
            self.tb.add_scalar(name, value, step)

    def close(self) -> None:
        self.file.close()
        if self.tb is not None:
            self.tb.close()


def _progress_bar(total: int, initial: int, desc: str, unit: str, show: bool) -> tqdm:
    return tqdm(
        total=total, initial=initial, desc=desc, unit=unit, disable=not show, dynamic_ncols=True
    )


def _log_losses(log, config: TrainConfig, stats, prefix: str, x: int) -> None:
    """One update's losses as ``prefix/NAME``; the auxiliary ones only when weighted."""
    log.add(f"{prefix}/td_loss", stats.loss, x)
    log.add(f"{prefix}/q_max", stats.q_max, x)
    for name, weight in (
        ("expert_loss", config.expert_weight),
        ("pad_loss", config.pad_weight),
        ("offset_loss", config.offset_weight),
    ):
        if weight > 0:
            log.add(f"{prefix}/{name}", getattr(stats, name), x)


def _evaluate_and_keep_best(state: RunState, out: Path, log, write, pretraining: bool = False):
    """Evaluate the policy weights; keep them as ``best.pt`` if no earlier evaluation beat
    them."""
    config = state.config
    policy = state.learner.policy_network
    result = evaluate(
        DQNAgent(policy),
        config.env_id,
        config.eval_episodes,
        seed=10_000,
        progress=False,
        textures=config.eval_textures or config.textures,
        platform=config.platform,
        marker=config.marker,
        start_box=config.start_box,
    )
    policy.train()
    success = result["success_rate"]
    if pretraining:
        log.add("pretrain/eval_success_rate", success, state.pretrained)
    else:
        log.add("eval/success_rate", success, state.step)
    # Ties go to the later weights: as good, and trained on more data.
    if success >= state.best_success:
        state.best_success, state.best_step = success, state.step
        export_model(policy, config, out / BEST)
        when = f"pre-training update {state.pretrained}" if pretraining else f"step {state.step}"
        write(f"{when}: evaluation {success:.3f} (best)")


def _pretrain(state: RunState, out: Path, log, progress: bool) -> None:
    """DQfD's pre-training phase: updates on the demonstrations of the pre-fill alone.

    Why: on the land detection, DQN training had plateaued (validation 0.70-0.80 over
    the old net's 17,000 updates and in two fine-tunes after them). Supervised updates
    on 150k expert frames (margin and auxiliary losses only, an experiment) matched
    those 17,000 updates' closed-loop success in 5,000 from scratch; with this phase
    from the plateaued net, then DQN, the test success rose from 0.79 to 0.83 (see the
    README). Target syncs, evaluations and checkpoints keep the main loop's spacing,
    counted in updates (one per ``update_every`` steps).
    """
    config = state.config
    per = max(1, config.update_every)
    sync_every = max(1, config.target_sync // per)
    eval_every = max(1, config.eval_every // per)
    checkpoint_every = max(1, config.checkpoint_every // per)
    bar = _progress_bar(
        config.pretrain_updates, state.pretrained, f"pre-train {config.task}", "update", progress
    )
    started, seconds_before = time.perf_counter(), state.seconds
    try:
        while state.pretrained < config.pretrain_updates:
            stats = state.learner.update(state.replay.sample(state.rng, config.batch_size))
            state.pretrained += 1
            if state.pretrained % 100 == 0:
                _log_losses(log, config, stats, "pretrain", state.pretrained)
            if state.pretrained % sync_every == 0:
                state.learner.sync_target()
            done = state.pretrained == config.pretrain_updates
            if state.pretrained % eval_every == 0 or done:
                _evaluate_and_keep_best(state, out, log, bar.write, pretraining=True)
            bar.update(1)
            state.seconds = seconds_before + time.perf_counter() - started
            if state.pretrained % checkpoint_every == 0 or done:
                save_checkpoint(state, out)
    finally:
        bar.close()


def train(
    config: TrainConfig, out: str | Path, resume: bool = False, progress: bool = True
) -> RunState:
    """Run (or continue) a training run into folder ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.torch_threads)
    state = load_checkpoint(out, config) if resume else _new_state(config)
    if not resume:
        (out / BEST).unlink(missing_ok=True)  # a fresh run: an old best is not its own
    (out / "config.json").write_text(json.dumps(dataclasses.asdict(config), indent=2))
    log = ScalarLog(out, (state.step, state.pretrained) if resume else None)
    n = config.num_envs
    bar = _progress_bar(config.steps, state.step, f"train {config.task}", "step", progress)
    started, started_step = time.perf_counter(), state.step
    seconds_before = state.seconds
    try:
        while state.step < config.steps:
            if state.step >= config.prefill and state.pretrained < config.pretrain_updates:
                _pretrain(state, out, log, progress)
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
                state.recent = (
                    state.recent + [(float(state.returns[i]), bool(infos["success"][i]))]
                )[-100:]
                state.returns[i] = 0.0
            state.episode_start = state.skip.copy()
            state.skip = terminated | truncated
            state.obs = next_obs
            for name, value in _labels(config.task, infos, state.learner.online.grid).items():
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
                    _log_losses(log, config, stats, "losses", state.step)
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
                log.add(
                    "charts/success_rate", float(np.mean([s for _, s in state.recent])), state.step
                )
                log.add(
                    "charts/epsilon",
                    config.epsilon(max(0, state.step - config.prefill)),
                    state.step,
                )
                log.add("charts/SPS", rate, state.step)
                bar.set_postfix(success=f"{np.mean([s for _, s in state.recent]):.2f}")
            # Evaluations start with the learning: during the pre-fill the weights stand still.
            if (
                previous // config.eval_every != state.step // config.eval_every
                and state.updates > 0
            ):
                _evaluate_and_keep_best(state, out, log, bar.write)
            state.seconds = seconds_before + time.perf_counter() - started
            if previous // config.checkpoint_every != state.step // config.checkpoint_every:
                save_checkpoint(state, out)
        save_checkpoint(state, out)
        export_model(state.learner.policy_network, config, out / LAST)
        # model.pt: the best evaluated weights (a checkpoint-selection rule, as SB3's
        # EvalCallback keeps best_model); the last ones when no evaluation ran.
        chosen = out / (BEST if (out / BEST).is_file() else LAST)
        shutil.copyfile(chosen, out / MODEL)
        (out / "summary.json").write_text(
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
            )
        )
    finally:
        bar.close()
        log.close()
    return state


# ----------------------------------------------------------------------------- models


def export_model(network: QNetwork, config: TrainConfig, path: str | Path) -> Path:
    """The network's weights in fp16 with its metadata and a SHA-256 of the weights."""
    weights = {k: v.detach().to(torch.float16) for k, v in network.state_dict().items()}
    buffer = io.BytesIO()
    torch.save(weights, buffer)
    blob = buffer.getvalue()
    meta = {
        "format": "deckland-model-1",
        "task": config.task,
        "layout": network.layout,
        "input_norm": network.input_norm,
        "n_actions": network.n_actions,
        "sha256": hashlib.sha256(blob).hexdigest(),
    }
    path = Path(path)
    # Protocol 4 stores the bytes as they are; torch's default (2) pickles bytes as text,
    # which made a 8.1 MB model a 12.2 MB file.
    torch.save({"meta": meta, "weights": blob}, path, pickle_protocol=4)
    return path


def model_task(path: str | Path) -> str:
    """The task (``detection`` / ``descent``) an exported model was trained for."""
    return _read_model(Path(path))[0]["task"]


def _read_model(path: Path):
    if not path.is_file():
        raise ValueError(f"model file {str(path)!r} does not exist")
    try:
        payload = torch.load(path, weights_only=False)
        meta, blob = payload["meta"], payload["weights"]
    except Exception as error:
        raise ValueError(
            f"model file {str(path)!r} is corrupt or not a deckland model ({error})"
        ) from error
    if hashlib.sha256(blob).hexdigest() != meta.get("sha256"):
        raise ValueError(
            f"model file {str(path)!r} fails its checksum: it is corrupt; restore or re-export it"
        )
    return meta, blob


def load_network(path: str | Path, n_actions: int | None = None) -> QNetwork:
    """Load an exported model, checking its checksum and (if given) its action count."""
    path = Path(path)
    meta, blob = _read_model(path)
    if n_actions is not None and meta["n_actions"] != n_actions:
        raise ValueError(
            f"model {str(path)!r} has {meta['n_actions']} actions but the task has"
            f" {n_actions}: it was trained for another task"
        )
    # Models exported before the option existed all took [0, 1] frames.
    network = QNetwork(meta["n_actions"], meta["layout"], input_norm=meta.get("input_norm", "unit"))
    weights = torch.load(io.BytesIO(blob), weights_only=True)
    network.load_state_dict({k: v.float() for k, v in weights.items()})
    return network.eval()
