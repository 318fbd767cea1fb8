"""A training run's state (``RunState``) and how a fresh one is built.

``RunState`` holds everything a run needs to continue exactly: networks, optimiser,
replay, the envs and every random generator (``deckland.training.checkpoint`` saves it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from deckland.agents.dqn import DQNLearner, QNetwork, pad_cells, widened_weights
from deckland.agents.expert import body_offsets, expert_actions_from_infos
from deckland.agents.replay import PartitionedReplay, ReplayBuffer
from deckland.agents.zoo import load_model, model_names
from deckland.envs.tasks import TASKS
from deckland.training.config import TrainConfig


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
    """The best periodic evaluation so far (its weights are ``best.safetensors``); −1: none yet."""
    best_step: int = 0
    pretrained: int = 0
    """Pre-training updates done (``TrainConfig.pretrain_updates``)."""


def stored_done(config: TrainConfig, terminated: bool, truncated: bool) -> bool:
    """Whether a transition is stored as terminal (its target does not bootstrap)."""
    return terminated or (config.terminal_timeouts and truncated)


def make_replay(config: TrainConfig):
    """The run's empty replay: partitioned by reward (the thesis's) or uniform."""
    if config.replay == "partitioned":
        return PartitionedReplay(config.replay_capacities, config.replay_fractions)
    return ReplayBuffer(config.uniform_capacity)


def make_envs(config: TrainConfig):
    """The run's native vector env (its arguments come from the config alone, so a
    resumed run rebuilds it and restores its saved state)."""
    return gym.make_vec(
        config.env_id,
        num_envs=config.num_envs,
        vectorization_mode="vector_entry_point",
        textures=config.training_textures(),
        platform=config.platform,
        marker=config.marker,
        **config.world_kwargs(),
        **config.task_kwargs(),
        texture_every=config.texture_every,
        start_box=config.start_box,
        pad_shading=config.pad_shading,
        randomize_images=config.randomize_images,
        altitude_low=config.altitude_low,
        altitude_low_share=config.altitude_low_share,
    )


def _check_source(source: QNetwork, network: QNetwork, option: str, name: str, fix: str) -> None:
    """Refuse a start net ``source`` whose layout or input norm differs from the run's."""
    for attribute in ("layout", "input_norm"):
        if getattr(source, attribute) != getattr(network, attribute):
            raise ValueError(
                f"{option}={name!r} has {attribute} {getattr(source, attribute)!r} and this"
                f" run {getattr(network, attribute)!r}: {fix} {attribute}"
            )


def load_trunk(network: QNetwork, source: str | Path) -> None:
    """Copy the convolutional trunk (``features``) of model file or shipped model
    ``source`` into ``network``; the layouts and input norms must match."""
    trunk = load_model(str(source)).network
    _check_source(trunk, network, "init_trunk_from", str(source), "pre-train a trunk of the run's")
    network.features.load_state_dict(trunk.features.state_dict())


def new_state(config: TrainConfig) -> RunState:
    """A fresh run: seeded networks and envs, an empty replay."""
    if config.init_from and not (
        config.init_from in model_names() or Path(config.init_from).is_file()
    ):
        raise ValueError(
            f"init_from={config.init_from!r} is neither a shipped model nor a model file: train"
            " the run it names first (scripts/train_models.sh runs the stages in order)"
        )
    if config.init_trunk_from and not (
        config.init_trunk_from in model_names() or Path(config.init_trunk_from).is_file()
    ):
        raise ValueError(
            f"init_trunk_from={config.init_trunk_from!r} is neither a shipped model nor a model"
            " file: make one with deckland pretrain-trunk TASK --out FILE.safetensors"
        )
    torch.manual_seed(config.seed)
    envs = make_envs(config)
    obs, infos = envs.reset(seed=config.seed)
    learner = make_learner(config)
    if config.init_from:
        source = load_model(config.init_from).network
        _check_source(source, learner.online, "init_from", config.init_from, "set the model's")
        if source.hidden > config.hidden:
            raise ValueError(
                f"init_from={config.init_from!r} has a dense layer {source.hidden} wide and this"
                f" run {config.hidden}: set hidden = {source.hidden} or more"
            )
        # A narrower net (a pruned one) starts the run with its own Q-values.
        learner.reset_weights(widened_weights(source, learner.online))
    if config.init_trunk_from:
        load_trunk(learner.online, config.init_trunk_from)
        learner.reset_weights(learner.online.state_dict())
    n = config.num_envs
    return RunState(
        config,
        learner,
        make_replay(config),
        envs,
        obs,
        np.ones(n, bool),
        np.zeros(n, bool),
        np.random.default_rng(config.seed),
        returns=np.zeros(n),
        **labels(config.task, infos, learner.online.grid),
    )


def labels(task: str, infos: dict, grid: int) -> dict[str, np.ndarray]:
    """What the simulator knows of each env's current observation, stored beside it: the
    expert's action, the pad's feature-map cell and its body-frame offset."""
    return {
        "expert": expert_actions_from_infos(task, infos),
        "pad_cell": pad_cells(infos["pad_pixel"], grid),
        "pad_offset": body_offsets(infos["offset"], infos["uav_yaw"]),
    }


def make_learner(config: TrainConfig) -> DQNLearner:
    """The run's networks, losses and optimiser, as the config sets them."""
    learner = DQNLearner(
        TASKS[config.task].n_actions,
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
        hidden=config.hidden,
    )
    if config.freeze_trunk:
        # No gradient reaches the trunk, so the optimiser leaves it as loaded.
        learner.online.features.requires_grad_(False)
    return learner
