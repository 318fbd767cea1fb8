"""The model file: a network's weights in fp16, its metadata and a SHA-256 of the weights.

A model file (``deckland-model-2``) is a safetensors file: the tensors in fp16 and, in the
header's metadata, one JSON object (format, task, layout, input norm, action count and the
SHA-256 of the tensors). Reading one parses JSON and raw numbers only, so a crafted file
cannot run code. It keeps no training state (see ``deckland.training.checkpoint``); fp16
halves the shipped files.

A policy file (``deckland-policy-1``) is the same kind of file for a Stable-Baselines3
actor-critic policy trained by ``deckland train-sb3``: its tensors in fp16 and, in the
metadata, the algorithm, the frames' shape and the network's widths it is rebuilt from.

Old ``deckland-model-1`` files were pickles (``torch.save``); :func:`convert_legacy_model`
turns one into the new format once, if its owner says it is trusted.
"""

from __future__ import annotations

import hashlib
import io
import json
import pickle
import pickletools
import struct
import warnings
import zipfile
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load as load_safetensors
from safetensors.torch import save as save_safetensors

from deckland.agents.base import HIDDEN
from deckland.agents.dqn import QNetwork
from deckland.agents.sb3 import SENSOR_COUNTS, SENSOR_FEATURES
from deckland.files import write_bytes

MODEL_FORMAT = "deckland-model-2"
POLICY_FORMAT = "deckland-policy-1"
LEGACY_FORMAT = "deckland-model-1"
MODEL_SUFFIX = ".safetensors"
META_KEY = "deckland"
"""The safetensors metadata key that holds the model's JSON metadata."""
_MAX_ACTIONS = 1024
"""More actions than any task has: a larger count in a file's metadata is corrupt."""
_MAX_HIDDEN = 65_536
"""A wider dense layer than any model file holds: a file that claims one is corrupt, and
building it first would take gigabytes."""
_PICKLE_SCAN_OPS = 10_000
"""How many pickle opcodes :func:`file_kind` reads looking for a format string."""


def export_model(network: QNetwork, task: str, path: str | Path) -> Path:
    """Write the network's weights in fp16 with its metadata and a SHA-256 of the weights
    (atomically: a crash mid-write leaves any old file whole)."""
    tensors = {
        k: v.detach().to("cpu", torch.float16).contiguous() for k, v in network.state_dict().items()
    }
    meta = {
        "task": task,
        "layout": network.layout,
        "input_norm": network.input_norm,
        "n_actions": network.n_actions,
    }
    return write_bytes(path, _model_bytes(tensors, meta))


def policy_bytes(model, task: str) -> bytes:
    """A ``deckland-policy-1`` file's bytes of a Stable-Baselines3 PPO model that sees
    :func:`deckland.agents.sb3.sensor_observation_space` and acts in ``task``'s box."""
    from deckland.agents.sb3 import FRAMES, SENSORS, reads_sensors
    from deckland.envs.tasks import TASKS

    if type(model).__name__ != "PPO" or not reads_sensors(model.observation_space):
        raise ValueError(
            "only PPO models trained by deckland train-sb3 (frames and sensors) are exported"
        )
    if model.action_space != TASKS[task].action_space():
        raise ValueError(f"the model's actions {model.action_space} are not task {task!r}'s")
    tensors = {
        k: v.detach().to("cpu", torch.float16).contiguous()
        for k, v in model.policy.state_dict().items()
    }
    meta = {
        "format": POLICY_FORMAT,
        "task": task,
        "algorithm": "PPO",
        "frames": list(model.observation_space[FRAMES].shape),
        "sensors": int(model.observation_space[SENSORS].shape[0]),
        "net_arch": model.policy.net_arch,
        "sha256": _digest(tensors),
    }
    return save_safetensors(tensors, metadata={META_KEY: json.dumps(meta)})


def load_model_file(path: str | Path) -> tuple[dict, object]:
    """An exported file's metadata and what it holds, every check made: a ``QNetwork``
    (``deckland-model-2``) or a Stable-Baselines3 policy (``deckland-policy-1``)."""
    path = Path(path)
    meta, tensors = _read_model(path)
    return meta, _rebuilt(meta, tensors, path)


def model_task(path: str | Path) -> str:
    """The task (``detection``, ``descent``, ``landing``) an exported model was trained for;
    the file is checked whole (a corrupt one raises ``ValueError``)."""
    return _read_model(Path(path))[0]["task"]


def load_network(path: str | Path, n_actions: int | None = None) -> QNetwork:
    """Load an exported model, checking its checksum and (if given) its action count."""
    path = Path(path)
    meta, tensors = _read_model(path)
    if meta["format"] == POLICY_FORMAT:
        raise ValueError(
            f"{str(path)!r} holds a {meta['algorithm']} policy, not a DQN network: play it"
            " with deckland.load_model"
        )
    if n_actions is not None and meta["n_actions"] != n_actions:
        raise ValueError(
            f"model {str(path)!r} has {meta['n_actions']} actions but the task has"
            f" {n_actions}: it was trained for another task"
        )
    return _network(meta, tensors, path)


def file_kind(path: str | Path) -> tuple[str, str | None]:
    """What a file is, read without running anything in it: ``(kind, format)``.

    kind: ``missing``, ``safetensors``, ``zip`` (not a torch file), ``pickle`` (a torch
    file or a bare pickle) or ``unknown``; format: for a pickle, the first
    ``deckland-…`` format string it holds (``deckland-checkpoint-4``,
    ``deckland-model-1``), else None. Pickles are scanned with ``pickletools``, which
    lists opcodes and never executes them.
    """
    path = Path(path)
    if not path.is_file():
        return "missing", None
    with path.open("rb") as f:
        return _stream_kind(f, path.stat().st_size)


def check_model_bytes(data: bytes, path: str | Path) -> dict:
    """The metadata of a model file's bytes (``path`` names it in errors), after every
    check ``load_network`` makes, the network built: a ``ValueError`` says what is wrong.
    For a caller that must copy exactly the bytes it checked (``register-model``)."""
    path = Path(path)
    kind, fmt = _stream_kind(io.BytesIO(data), len(data))
    if kind != "safetensors":
        raise ValueError(_refusal(path, kind, fmt))
    meta, tensors = _parse_model(data, path)
    _rebuilt(meta, tensors, path)
    return meta


def convert_legacy_model(old_path: str | Path, new_path: str | Path, trust: bool = False) -> Path:
    """Convert a pickled ``deckland-model-1`` file to a ``deckland-model-2`` safetensors
    file, the same fp16 weights bit for bit; returns ``new_path``.

    A pickle can run code when it is loaded, so this runs only with ``trust=True`` (the
    file's owner vouches for it) and warns. Even then the pickle is read by an unpickler
    that refuses every class and function reference, which a genuine old model never
    needs. ``new_path`` must end in ``.safetensors`` and must not exist yet.
    """
    old, new = Path(old_path), Path(new_path)
    kind, fmt = file_kind(old)
    if kind == "missing":
        raise ValueError(f"{str(old)!r} does not exist: nothing to convert")
    if kind == "safetensors":
        raise ValueError(f"{str(old)!r} is already a safetensors file: nothing to convert")
    if fmt is not None and fmt.startswith("deckland-checkpoint-"):
        raise ValueError(
            f"{str(old)!r} is a training checkpoint, not a model: convert the run's model.pt"
            f" (or train again to get {old.parent / ('model' + MODEL_SUFFIX)})"
        )
    if kind != "pickle":
        raise ValueError(f"{str(old)!r} is not a pickled deckland model ({LEGACY_FORMAT})")
    if new.suffix != MODEL_SUFFIX:
        raise ValueError(f"the converted model must be named NAME{MODEL_SUFFIX}, not {new.name!r}")
    if new.exists():
        raise ValueError(f"{str(new)!r} already exists: remove it or choose another name")
    if not trust:
        raise ValueError(
            f"{str(old)!r} is a pickle, and loading a pickle can run any code it holds:"
            " convert it only if you trust where it came from (convert-model … --trust)"
        )
    warnings.warn(
        f"converting {str(old)!r}: pickles can run code when loaded; do this only with"
        " files you trust",
        UserWarning,
        stacklevel=2,
    )
    meta, tensors = _read_legacy(old)
    data = _model_bytes(tensors, meta)
    # Checked in memory before anything is written: the new file must load as a model.
    _network(*_parse_model(data, new), new)
    return write_bytes(new, data)


# ---------------------------------------------------------------------------- internals


def _digest(tensors: dict[str, torch.Tensor]) -> str:
    """SHA-256 of the tensors' names, dtypes, shapes and bytes (independent of layout)."""
    digest = hashlib.sha256()
    for name in sorted(tensors):
        tensor = tensors[name].contiguous()
        digest.update(json.dumps([name, str(tensor.dtype), list(tensor.shape)]).encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy())
    return digest.hexdigest()


def _model_bytes(tensors: dict[str, torch.Tensor], meta: dict) -> bytes:
    meta = {
        "format": MODEL_FORMAT,
        "task": meta["task"],
        "layout": meta["layout"],
        "input_norm": meta["input_norm"],
        "n_actions": int(meta["n_actions"]),
        "sha256": _digest(tensors),
    }
    return save_safetensors(tensors, metadata={META_KEY: json.dumps(meta)})


def _stream_kind(f, size: int) -> tuple[str, str | None]:
    """:func:`file_kind` of an open binary stream of ``size`` bytes."""
    head = f.read(9)
    if head.startswith(b"PK\x03\x04"):
        try:
            with zipfile.ZipFile(f) as archive:
                pickles = [n for n in archive.namelist() if n.endswith("/data.pkl")]
                if not pickles:
                    return "zip", None
                with archive.open(pickles[0]) as data:
                    return "pickle", _format_string(data)
        except (zipfile.BadZipFile, OSError):
            return "unknown", None
    if head[:1] == b"\x80":
        f.seek(0)
        return "pickle", _format_string(f)
    if len(head) == 9:
        (length,) = struct.unpack("<Q", head[:8])
        if 2 <= length <= size - 8 and head[8:9] == b"{":
            return "safetensors", None
    return "unknown", None


def _format_string(stream) -> str | None:
    """The first ``deckland-…`` string among a pickle's opcodes (read, never run)."""
    try:
        for count, (_, argument, _) in enumerate(pickletools.genops(stream)):
            if isinstance(argument, str) and argument.startswith("deckland-"):
                return argument
            if count >= _PICKLE_SCAN_OPS:
                break
    except Exception:  # noqa: BLE001 - a malformed pickle simply names no format
        pass
    return None


def _first_line(error: Exception) -> str:
    """An error as one short line (torch's messages run over several)."""
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0][:160]}" if lines else type(error).__name__


def _refusal(path: Path, kind: str, fmt: str | None) -> str:
    """Why the file at ``path`` is not a model, and what to use instead (one line)."""
    where = str(path)
    if kind == "missing":
        return f"model file {where!r} does not exist"
    if fmt is not None and fmt.startswith("deckland-checkpoint-"):
        return (
            f"{where!r} is a training checkpoint, not a model:"
            f" use {str(path.parent / ('model' + MODEL_SUFFIX))!r} (the run's exported model)"
        )
    if fmt == LEGACY_FORMAT:
        return (
            f"{where!r} is an old pickled deckland model ({LEGACY_FORMAT}), which is never"
            " loaded as it is (a pickle can run code): if you trust it, convert it once with"
            f" deckland convert-model {where} NEW{MODEL_SUFFIX} --trust"
        )
    if kind == "pickle":
        return (
            f"{where!r} is a pickle, not a deckland model: deckland models are"
            f" {MODEL_SUFFIX} files exported by deckland train"
        )
    if kind == "zip":
        return (
            f"{where!r} is a zip file, not a deckland model (for a Stable-Baselines3 model"
            " use sb3:PATH.zip)"
        )
    return (
        f"{where!r} is not a deckland model (not a safetensors file): deckland models are"
        f" {MODEL_SUFFIX} files exported by deckland train"
    )


def _read_model(path: Path) -> tuple[dict, dict[str, torch.Tensor]]:
    # Sniffed from the file first: a checkpoint passed by mistake is not read whole.
    kind, fmt = file_kind(path)
    if kind != "safetensors":
        raise ValueError(_refusal(path, kind, fmt))
    return _parse_model(path.read_bytes(), path)


def _parse_model(data: bytes, path: Path) -> tuple[dict, dict[str, torch.Tensor]]:
    """The metadata and fp16 tensors of a model file's bytes, every field checked."""
    where = str(path)
    try:
        (length,) = struct.unpack("<Q", data[:8])
        header = json.loads(data[8 : 8 + length])
        tensors = load_safetensors(data)
    except Exception as error:
        raise ValueError(
            f"model file {where!r} is corrupt: not a readable safetensors file"
            f" ({type(error).__name__}); restore or re-export it"
        ) from error
    raw = (header.get("__metadata__") or {}).get(META_KEY) if isinstance(header, dict) else None
    if raw is None:
        raise ValueError(
            f"{where!r} is a safetensors file without deckland's metadata, not a deckland"
            " model: export one with deckland train"
        )
    try:
        meta = json.loads(raw)
        fmt = meta["format"]
    except (ValueError, TypeError, KeyError) as error:
        raise ValueError(
            f"model file {where!r} is corrupt: its metadata is not deckland's JSON; restore"
            " or re-export it"
        ) from error
    if fmt == POLICY_FORMAT:
        frames = meta.get("frames")
        fields_ok = (
            all(isinstance(meta.get(k), str) for k in ("task", "algorithm", "sha256"))
            and isinstance(frames, list)
            and len(frames) == 3
            and all(isinstance(n, int) and n > 0 for n in frames)
            and isinstance(meta.get("net_arch"), dict)
            and meta.get("sensors", SENSOR_FEATURES) in SENSOR_COUNTS
        )
        if not fields_ok:
            raise ValueError(
                f"policy file {where!r} is corrupt: its metadata lacks or mangles task,"
                " algorithm, frames, sensors, net_arch or sha256; restore or re-export it"
            )
    elif fmt != MODEL_FORMAT:
        raise ValueError(
            f"model file {where!r} is in format {fmt!r}; this deckland reads {MODEL_FORMAT}"
            f" and {POLICY_FORMAT}"
        )
    else:
        n = meta.get("n_actions")
        fields_ok = (
            all(isinstance(meta.get(k), str) for k in ("task", "layout", "input_norm", "sha256"))
            and isinstance(n, int)
            and not isinstance(n, bool)
            and 1 <= n <= _MAX_ACTIONS
        )
        if not fields_ok:
            raise ValueError(
                f"model file {where!r} is corrupt: its metadata lacks or mangles task, layout,"
                " input_norm, n_actions or sha256; restore or re-export it"
            )
    if _digest(tensors) != meta["sha256"]:
        raise ValueError(
            f"model file {where!r} fails its checksum: it is corrupt; restore or re-export it"
        )
    return meta, tensors


def _rebuilt(meta: dict, tensors: dict[str, torch.Tensor], path: Path):
    """The network or policy that a file's checked metadata describes, with its weights."""
    if meta["format"] == POLICY_FORMAT:
        return _policy(meta, tensors, path)
    return _network(meta, tensors, path)


def _policy(meta: dict, tensors: dict[str, torch.Tensor], path: Path):
    """The Stable-Baselines3 policy a ``deckland-policy-1`` file describes (in fp32)."""
    from gymnasium import spaces

    from deckland.agents.sb3 import sensor_observation_space
    from deckland.envs.tasks import TASKS

    try:
        from stable_baselines3.common.policies import MultiInputActorCriticPolicy
    except ImportError as error:
        raise ValueError(
            f"{str(path)!r} is a {meta['algorithm']} policy, which needs stable-baselines3:"
            " pip install 'deckland[sb3]'"
        ) from error
    if meta["algorithm"] != "PPO" or meta["task"] not in TASKS:
        raise ValueError(
            f"policy file {str(path)!r} holds a {meta['algorithm']} policy for task"
            f" {meta['task']!r}; this deckland plays PPO policies of its tasks"
        )
    frames = spaces.Box(0, 255, tuple(meta["frames"]), np.uint8)
    # Files exported before the deck profile existed do not say how many sensor features.
    profile = meta.get("sensors", SENSOR_FEATURES) == SENSOR_COUNTS[1]
    try:
        policy = MultiInputActorCriticPolicy(
            sensor_observation_space(frames, profile),
            TASKS[meta["task"]].action_space(),
            lr_schedule=lambda _: 0.0,
            net_arch=meta["net_arch"],
        )
        policy.load_state_dict({k: v.float() for k, v in tensors.items()})
    except (ValueError, RuntimeError, TypeError, KeyError) as error:
        raise ValueError(
            f"policy file {str(path)!r} does not hold the policy its metadata describes"
            f" ({_first_line(error)}); restore or re-export it"
        ) from error
    policy.set_training_mode(False)
    return policy


def _network(meta: dict, tensors: dict[str, torch.Tensor], path: Path) -> QNetwork:
    """The network the metadata describes, with the file's weights (in fp32)."""
    # The dense layer's width is read off its weights, so files from before it varied load.
    dense = tensors.get("head.1.weight")
    hidden = HIDDEN if dense is None else (dense.shape[0] if dense.ndim == 2 else 0)
    if not 1 <= hidden <= _MAX_HIDDEN:
        raise ValueError(
            f"model file {str(path)!r} is corrupt: its dense layer head.1.weight has shape"
            f" {tuple(dense.shape)}; restore or re-export it"
        )
    try:
        network = QNetwork(
            meta["n_actions"], meta["layout"], input_norm=meta["input_norm"], hidden=hidden
        )
        network.load_state_dict({k: v.float() for k, v in tensors.items()})
    except (ValueError, RuntimeError) as error:
        raise ValueError(
            f"model file {str(path)!r} does not hold the network its metadata describes"
            f" ({_first_line(error)}); restore or re-export it"
        ) from error
    return network.eval()


def _numeric_dtype(*args) -> np.dtype:
    dtype = np.dtype(*args)
    if dtype.kind not in "biuf":
        raise pickle.UnpicklingError(f"refused a {dtype} value: only numbers are allowed")
    return dtype


def _numeric_scalar(dtype, data: bytes):
    if not isinstance(dtype, np.dtype) or dtype.kind not in "biuf" or dtype.hasobject:
        raise pickle.UnpicklingError(f"refused a {dtype} value: only numbers are allowed")
    return np.frombuffer(data, dtype, count=1)[0].item()


class _NoCodeUnpickler(pickle.Unpickler):
    """Builds only plain data (dict, list, str, bytes, numbers, numpy numbers): every
    other class or function reference, the way a pickle runs code, is refused."""

    # deckland-model-1 files hold numpy integers (``n_actions``): rebuilt from raw bytes.
    ALLOWED = {
        ("numpy", "dtype"): _numeric_dtype,
        ("numpy._core.multiarray", "scalar"): _numeric_scalar,
        ("numpy.core.multiarray", "scalar"): _numeric_scalar,
    }

    def find_class(self, module: str, name: str):
        if (module, name) in self.ALLOWED:
            return self.ALLOWED[module, name]
        raise pickle.UnpicklingError(f"refused reference to {module}.{name}")

    def persistent_load(self, pid):
        raise pickle.UnpicklingError("refused a torch storage: a deckland-model-1 holds none")


def _read_legacy(path: Path) -> tuple[dict, dict[str, torch.Tensor]]:
    """The metadata and fp16 tensors of a ``deckland-model-1`` file, checked like the old
    loader did (its checksum of the weights blob), without running the pickle's code."""
    where = str(path)
    try:
        with zipfile.ZipFile(path) as archive:
            name = next(n for n in archive.namelist() if n.endswith("/data.pkl"))
            payload = _NoCodeUnpickler(io.BytesIO(archive.read(name))).load()
        meta, blob = payload["meta"], payload["weights"]
        fmt = meta["format"]
    except Exception as error:
        raise ValueError(
            f"{where!r} is not a {LEGACY_FORMAT} file: it holds more than a deckland model's"
            f" plain data ({_first_line(error)})"
        ) from error
    if fmt != LEGACY_FORMAT or not isinstance(blob, bytes):
        raise ValueError(f"{where!r} is in format {fmt!r}, not {LEGACY_FORMAT}")
    if hashlib.sha256(blob).hexdigest() != meta.get("sha256"):
        raise ValueError(f"{where!r} fails its checksum: it is corrupt; restore it")
    try:
        # The inner blob holds only fp16 tensors: torch's tensor-only loader reads it.
        weights = torch.load(io.BytesIO(blob), weights_only=True, map_location="cpu")
    except Exception as error:
        raise ValueError(
            f"{where!r} holds weights torch cannot read ({_first_line(error)})"
        ) from error
    if not isinstance(weights, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in weights.items()
    ):
        raise ValueError(f"{where!r} holds something other than named tensors as its weights")
    # Models exported before the option existed all took [0, 1] frames.
    meta = {**meta, "input_norm": meta.get("input_norm", "unit")}
    return meta, {k: v.contiguous() for k, v in weights.items()}
