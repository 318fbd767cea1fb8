"""Saving and restoring a training run exactly (``deckland train --resume``).

A checkpoint holds tensors and plain data only (dicts, lists, tuples, str, numbers), and
is read with ``torch.load(weights_only=True)``, which builds nothing else: a crafted
checkpoint cannot run code. Numpy arrays are kept as tensors of their raw bytes with
their dtype and shape, numpy generators as their ``bit_generator.state``, the replay as
its ``get_state()`` and the envs as theirs (``TaskVectorEnv.get_state``), never as
pickled objects, so a new env option changes nothing for old checkpoints.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch

from deckland.agents.replay import PartitionedReplay, ReplayBuffer
from deckland.agents.serialization import file_kind
from deckland.files import atomic_path
from deckland.training.config import TrainConfig
from deckland.training.state import RunState, make_envs, make_learner, make_replay

CHECKPOINT = "checkpoint.pt"
CHECKPOINT_FORMAT = "deckland-checkpoint-4"
"""Version 4 holds tensors and plain data only (read without unpickling objects);
version 3 added the drones' sensors and touchdowns to the envs' state; version 2 kept
the envs' state without them; version 1 pickled the env objects."""


_SAVED_APART = ("config", "learner", "envs")
_REST = tuple(f.name for f in dataclasses.fields(RunState) if f.name not in _SAVED_APART)
"""Every other field of ``RunState`` (replay, counters, generators), encoded together."""

_ARRAY, _GENERATOR, _REPLAY = "__numpy__", "__generator__", "__replay__"
"""Markers of the encoded values that come back as numpy arrays, generators, replays."""
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
_REPLAYS = {"ReplayBuffer": ReplayBuffer, "PartitionedReplay": PartitionedReplay}


def encode(value):
    """``value`` as tensors and plain data that ``torch.load(weights_only=True)`` reads;
    :func:`decode` gives it back (numpy arrays of the same dtype, generators in the same
    state). Anything else raises ``TypeError``, so nothing is saved that cannot be read."""
    if isinstance(value, (np.ndarray, np.generic)):
        array = np.asarray(value)
        if array.dtype.hasobject or np.dtype(array.dtype.str) != array.dtype:
            raise TypeError(f"a checkpoint cannot hold a numpy array of dtype {array.dtype}")
        raw = array.reshape(-1)
        if not (raw.flags.c_contiguous and raw.flags.writeable):
            raw = raw.copy()  # torch.from_numpy shares memory, so it needs a plain buffer
        # The raw bytes as a uint8 tensor: any numpy dtype, torch's or not, and no copy.
        data = torch.from_numpy(raw.view(np.uint8))
        return {
            _ARRAY: array.dtype.str,
            "shape": list(array.shape),
            "scalar": isinstance(value, np.generic),
            "data": data,
        }
    if isinstance(value, np.random.Generator):
        return {_GENERATOR: encode(value.bit_generator.state)}
    if isinstance(value, (ReplayBuffer, PartitionedReplay)):
        return {_REPLAY: type(value).__name__, "state": encode(value.get_state())}
    if isinstance(value, dict):
        if not all(isinstance(key, str) for key in value):
            raise TypeError("a checkpoint's dicts have str keys only")
        return {key: encode(item) for key, item in value.items()}
    if isinstance(value, list):
        return [encode(item) for item in value]
    if isinstance(value, tuple):
        return tuple(encode(item) for item in value)
    if value is None or isinstance(value, (bool, int, float, str, torch.Tensor)):
        return value
    raise TypeError(f"a checkpoint cannot hold a {type(value).__module__}.{type(value).__name__}")


def decode(value):
    """The value :func:`encode` was given (replays are returned as their state dicts,
    marked ``{"__replay__": kind, "state": …}``, for :func:`_restore_replay`)."""
    if isinstance(value, dict):
        if _ARRAY in value:
            dtype = np.dtype(value[_ARRAY])
            array = value["data"].numpy().view(dtype).reshape(value["shape"])
            return array[()] if value["scalar"] else array
        if _GENERATOR in value:
            saved = decode(value[_GENERATOR])
            name = saved.get("bit_generator")
            if name not in _BIT_GENERATORS:
                raise ValueError(f"unknown numpy bit generator {name!r}")
            bit_generator = getattr(np.random, name)()
            bit_generator.state = saved
            return np.random.Generator(bit_generator)
        if _REPLAY in value:
            return {_REPLAY: value[_REPLAY], "state": decode(value["state"])}
        return {key: decode(item) for key, item in value.items()}
    if isinstance(value, list):
        return [decode(item) for item in value]
    if isinstance(value, tuple):
        return tuple(decode(item) for item in value)
    return value


def save_checkpoint(state: RunState, out: Path) -> Path:
    """Atomically write everything (replay and envs included) to ``out/checkpoint.pt``."""
    payload = {
        "format": CHECKPOINT_FORMAT,
        "config": encode(dataclasses.asdict(state.config)),
        "online": state.learner.online.state_dict(),
        "target": state.learner.target.state_dict(),
        "pad_head": state.learner.pad_head.state_dict(),
        "offset_head": state.learner.offset_head.state_dict(),
        "average": None if state.learner.average is None else state.learner.average.state_dict(),
        "optimizer": state.learner.optimizer.state_dict(),
        "torch_rng": torch.get_rng_state(),
        "envs": encode(state.envs.get_state()),
        "rest": encode({name: getattr(state, name) for name in _REST}),
    }
    path = Path(out) / CHECKPOINT
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def load_checkpoint(out: Path, config: TrainConfig) -> RunState:
    """The state saved in ``out/checkpoint.pt``, for a run with the same ``config``
    (only ``steps`` may differ); its envs are rebuilt from the config and restored."""
    path = Path(out) / CHECKPOINT
    if not path.is_file():
        raise ValueError(f"no checkpoint to resume in {str(out)!r}: run without --resume first")
    try:
        payload = torch.load(path, weights_only=True, map_location="cpu")
    except Exception as error:
        raise ValueError(_unreadable(path, error)) from error
    fmt = payload.get("format") if isinstance(payload, dict) else None
    if fmt != CHECKPOINT_FORMAT:
        raise ValueError(_other_format(path, fmt))
    try:
        saved = decode(payload["config"])
        rest = decode(payload["rest"])
        envs_state = decode(payload["envs"])
    except Exception as error:
        raise ValueError(
            f"checkpoint {str(path)!r} is corrupt ({type(error).__name__}); delete it and"
            " start again without --resume, or restore a copy"
        ) from error
    differences = config_differences(saved, config)
    if differences:
        raise ValueError(
            f"checkpoint {str(path)!r} was made with {differences[0]}, the config now gives"
            f" {differences[1]}; resume with the same settings (only --steps may change)"
        )
    envs = make_envs(config)
    envs.set_state(envs_state)
    learner = make_learner(config)
    learner.online.load_state_dict(payload["online"])
    learner.target.load_state_dict(payload["target"])
    learner.pad_head.load_state_dict(payload["pad_head"])
    learner.offset_head.load_state_dict(payload["offset_head"])
    if learner.average is not None:
        learner.average.load_state_dict(payload["average"])
    learner.optimizer.load_state_dict(payload["optimizer"])
    torch.set_rng_state(payload["torch_rng"])
    rest["replay"] = _restore_replay(config, rest["replay"])
    return RunState(config=config, learner=learner, envs=envs, **rest)


def config_differences(saved: dict, config: TrainConfig) -> tuple[str, str] | None:
    """Where a checkpoint's config (``saved``, as ``dataclasses.asdict`` gave it) and
    ``config`` differ, ``steps`` aside: ("lr=0.0001, gamma=0.99", "lr=0.0003,
    gamma=0.9"), the checkpoint's values first; None where they agree."""
    now = dataclasses.asdict(config)
    # A setting added since the checkpoint was saved had its default in that run.
    defaults = {f.name: f.default for f in dataclasses.fields(TrainConfig)}
    saved = {**{k: v for k, v in defaults.items() if k not in saved}, **saved}
    names = [k for k in {**saved, **now} if k != "steps" and saved.get(k) != now.get(k)]
    if not names:
        return None

    def show(values: dict, name: str) -> str:
        return f"{name}={values[name]!r}" if name in values else f"no {name}"

    return (
        ", ".join(show(saved, name) for name in names),
        ", ".join(show(now, name) for name in names),
    )


def _restore_replay(config: TrainConfig, saved: dict):
    """The run's replay, made from the config and filled from its saved state."""
    replay = make_replay(config)
    if saved.get(_REPLAY) != type(replay).__name__:
        raise ValueError(
            f"the checkpoint's replay is a {saved.get(_REPLAY)}, the config's a"
            f" {type(replay).__name__}: resume with the same settings"
        )
    replay.set_state(saved["state"])
    return replay


def _unreadable(path: Path, error: Exception) -> str:
    """Why ``torch.load(weights_only=True)`` refused ``path``, in one line."""
    kind, fmt = file_kind(path)
    if fmt is not None and fmt.startswith("deckland-checkpoint-") and fmt != CHECKPOINT_FORMAT:
        return _other_format(path, fmt)
    if fmt is not None and fmt.startswith("deckland-model-"):
        return f"{str(path)!r} is a model, not a training checkpoint: resume from a run folder"
    if kind == "pickle":
        return (
            f"checkpoint {str(path)!r} holds Python objects a deckland checkpoint never has"
            " (loading them could run code), so it is not read: delete it and start again"
            " without --resume, or restore a copy"
        )
    return (
        f"checkpoint {str(path)!r} is corrupt ({type(error).__name__}); delete it and"
        " start again without --resume, or restore a copy"
    )


def _other_format(path: Path, fmt) -> str:
    if isinstance(fmt, str) and fmt.startswith("deckland-checkpoint-"):
        return (
            f"checkpoint {str(path)!r} is in format {fmt}, this deckland reads"
            f" {CHECKPOINT_FORMAT}: start the run again without --resume"
        )
    return (
        f"{str(path)!r} is not a deckland training checkpoint ({CHECKPOINT_FORMAT});"
        " start the run again without --resume"
    )
