"""The model file: a network's weights in fp16, its metadata and a SHA-256 of the weights.

A model file is what training exports and what agents load; it keeps no training state
(see ``deckland.training.checkpoint`` for that). fp16 halves the shipped files.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import torch

from deckland.agents.dqn import QNetwork


def export_model(network: QNetwork, task: str, path: str | Path) -> Path:
    """The network's weights in fp16 with its metadata and a SHA-256 of the weights."""
    weights = {k: v.detach().to(torch.float16) for k, v in network.state_dict().items()}
    buffer = io.BytesIO()
    torch.save(weights, buffer)
    blob = buffer.getvalue()
    meta = {
        "format": "deckland-model-1",
        "task": task,
        "layout": network.layout,
        "input_norm": network.input_norm,
        "n_actions": network.n_actions,
        "sha256": hashlib.sha256(blob).hexdigest(),
    }
    path = Path(path)
    # Protocol 4 stores the bytes as they are; torch's default (2) pickles bytes as text,
    # half as large again.
    torch.save({"meta": meta, "weights": blob}, path, pickle_protocol=4)
    return path


def model_task(path: str | Path) -> str:
    """The task (``detection``, ``descent``, ``landing``) an exported model was trained for."""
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
