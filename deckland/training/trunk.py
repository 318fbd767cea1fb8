"""Supervised pre-training of the Q-network's convolutional trunk on labelled frames.

The simulator knows where the pad is in every frame it renders, so the trunk can learn to
find it from thousands of labelled frames before any reinforcement learning: a 1 × 1
convolution on the last feature maps scores each cell, one more logit stands for "no pad
in view", and a cross-entropy over the cells and that logit trains trunk and scorer
together. The result is a model file whose ``features`` a run takes with
``init_trunk_from`` (and keeps fixed with ``freeze_trunk``).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from deckland import checks
from deckland.agents.dqn import QNetwork
from deckland.agents.serialization import export_model
from deckland.envs.tasks import TASKS
from deckland.training.config import TrainConfig
from deckland.training.state import labels, make_envs

HELD_OUT = 0.1
"""Share of the frames kept out of the updates, to measure the trunk on."""


def labelled_frames(config: TrainConfig, frames: int, progress: bool = True):
    """``frames`` observations of the run's training envs under random moves, with each
    one's pad cell in the feature grid (−1: no pad in view)."""
    frames = checks.positive_int("--frames", frames)
    envs = make_envs(dataclasses.replace(config, num_envs=min(config.num_envs, frames)))
    grid = QNetwork(TASKS[config.task].n_actions, config.layout).grid
    rng = np.random.default_rng(config.seed)
    obs, infos = envs.reset(seed=config.seed)
    stacks, cells = [], []
    with tqdm(total=frames, desc="frames", unit="frame", disable=not progress) as bar:
        while len(stacks) < frames:
            take = min(len(obs), frames - len(stacks))
            stacks += list(obs[:take])
            cells += list(labels(config.task, infos, grid)["pad_cell"][:take])
            bar.update(take)
            actions = rng.integers(0, envs.single_action_space.n, len(obs))
            obs, _, _, _, infos = envs.step(actions)
    envs.close()
    return np.stack(stacks), np.asarray(cells, np.int64)


def _logits(net: QNetwork, scorer: nn.Conv2d, none: nn.Parameter, obs) -> torch.Tensor:
    cells = scorer(net.feature_maps(obs)).flatten(1)
    return torch.cat([cells, none.expand(len(cells), 1)], dim=1)


def _targets(cells: np.ndarray, grid: int) -> torch.Tensor:
    """The class of each frame: its pad cell, or the last class when no pad is in view."""
    return torch.as_tensor(np.where(cells < 0, grid * grid, cells))


def pretrain_trunk(
    config: TrainConfig,
    out: str | Path,
    frames: int = 20_000,
    updates: int = 2_000,
    batch_size: int = 64,
    lr: float = 1e-3,
    progress: bool = True,
) -> dict:
    """Train a trunk of ``config``'s layout on ``frames`` labelled frames for ``updates``
    minibatches; write it to ``out`` as a model file; return its held-out accuracy (the
    share of frames whose pad cell, or absence, it names) and the time taken."""
    out = checks.output_file("--out", out)
    updates = checks.positive_int("--updates", updates)
    batch_size = checks.positive_int("--batch-size", batch_size)
    started = time.perf_counter()
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.torch_threads)
    obs, cells = labelled_frames(config, frames, progress)
    n_test = max(1, int(len(obs) * HELD_OUT)) if len(obs) > 1 else 0
    test, train = slice(0, n_test), slice(n_test, None)
    net = QNetwork(TASKS[config.task].n_actions, config.layout, input_norm=config.input_norm)
    scorer = nn.Conv2d(net.feature_channels, 1, 1)
    none = nn.Parameter(torch.zeros(1))
    optimizer = torch.optim.Adam([*net.features.parameters(), *scorer.parameters(), none], lr=lr)
    targets = _targets(cells, net.grid)
    train_obs, train_targets = torch.as_tensor(obs[train]), targets[train]
    rng = np.random.default_rng(config.seed + 1)
    bar = tqdm(range(updates), desc="pre-train trunk", unit="update", disable=not progress)
    for _ in bar:
        pick = torch.as_tensor(rng.integers(0, len(train_obs), batch_size))
        loss = nn.functional.cross_entropy(
            _logits(net, scorer, none, train_obs[pick]), train_targets[pick]
        )
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        bar.set_postfix(loss=f"{loss.item():.3f}")
    accuracy = None
    if n_test:
        with torch.no_grad():
            guess = _logits(net, scorer, none, torch.as_tensor(obs[test])).argmax(1)
        accuracy = float((guess == targets[test]).float().mean())
    export_model(net, config.task, out)
    return {
        "frames": len(obs),
        "updates": updates,
        "held_out_accuracy": accuracy,
        "pad_in_view": float(np.mean(cells >= 0)),
        "seconds": round(time.perf_counter() - started, 1),
        "model": str(out),
    }
