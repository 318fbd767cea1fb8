"""Saving and restoring a training run exactly (``deckland train --resume``).

The checkpoint keeps the envs' state as plain data (``TaskVectorEnv.get_state``), not the
pickled env objects, so a new env option changes nothing for old checkpoints.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
from pathlib import Path

import torch

from deckland.training.config import TrainConfig
from deckland.training.state import RunState, make_envs, make_learner

CHECKPOINT = "checkpoint.pt"
CHECKPOINT_FORMAT = "deckland-checkpoint-3"
"""Version 3 adds the drones' sensors and touchdowns to the envs' state; version 2 kept
the envs' state without them; version 1 pickled the env objects."""


_SAVED_APART = ("config", "learner", "envs")
_REST = tuple(f.name for f in dataclasses.fields(RunState) if f.name not in _SAVED_APART)
"""Every other field of ``RunState`` (replay, counters, generators), pickled together."""


def save_checkpoint(state: RunState, out: Path) -> Path:
    """Atomically write everything (replay and envs included) to ``out/checkpoint.pt``."""
    payload = {
        "format": CHECKPOINT_FORMAT,
        "config": dataclasses.asdict(state.config),
        "online": state.learner.online.state_dict(),
        "target": state.learner.target.state_dict(),
        "pad_head": state.learner.pad_head.state_dict(),
        "offset_head": state.learner.offset_head.state_dict(),
        "average": None if state.learner.average is None else state.learner.average.state_dict(),
        "optimizer": state.learner.optimizer.state_dict(),
        "torch_rng": torch.get_rng_state(),
        "envs": state.envs.get_state(),
        "rest": pickle.dumps({name: getattr(state, name) for name in _REST}),
    }
    path = out / CHECKPOINT
    tmp = out / (CHECKPOINT + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(out: Path, config: TrainConfig) -> RunState:
    """The state saved in ``out/checkpoint.pt``, for a run with the same ``config``
    (only ``steps`` may differ); its envs are rebuilt from the config and restored."""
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
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(
            f"{str(path)!r} is not a deckland training checkpoint of this version"
            f" ({CHECKPOINT_FORMAT}); start the run again without --resume"
        )
    saved = TrainConfig(**payload["config"])
    if dataclasses.replace(saved, steps=config.steps) != config:
        raise ValueError(
            f"checkpoint {str(path)!r} was made with another config; resume with"
            " the same settings (only --steps may change)"
        )
    rest = pickle.loads(payload["rest"])
    envs = make_envs(config)
    envs.set_state(payload["envs"])
    learner = make_learner(config)
    learner.online.load_state_dict(payload["online"])
    learner.target.load_state_dict(payload["target"])
    learner.pad_head.load_state_dict(payload["pad_head"])
    learner.offset_head.load_state_dict(payload["offset_head"])
    if learner.average is not None:
        learner.average.load_state_dict(payload["average"])
    learner.optimizer.load_state_dict(payload["optimizer"])
    torch.set_rng_state(payload["torch_rng"])
    return RunState(config=config, learner=learner, envs=envs, **rest)
