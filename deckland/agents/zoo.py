"""The trained models shipped inside the package, by name: ``load_model("detection-marine")``.

Each model is an fp16 model file (``deckland.agents.serialization``: a DQN network, or
the PPO policy of ``deckland train-sb3``) in
``deckland/models/``. ``MODELS.json`` beside them records, per name, the task, the
SHA-256 of the whole file, the settings it is played with and how it was trained; a file
that does not match its checksum is refused (the file's own checksum of the weights is
checked as well).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

MODEL_DIR = Path(__file__).resolve().parent.parent / "models"
REGISTRY = MODEL_DIR / "MODELS.json"


def registry() -> dict[str, dict]:
    """Name → entry (``file``, ``task``, ``sha256``, play settings, training notes)."""
    if not REGISTRY.is_file():
        return {}
    return json.loads(REGISTRY.read_text())


def model_names() -> list[str]:
    """The shipped models' names, sorted."""
    return sorted(registry())


def model_path(name: str) -> Path:
    """The verified file of shipped model ``name``."""
    models = registry()
    if name not in models:
        valid = ", ".join(sorted(models)) or "none shipped"
        raise ValueError(f"unknown model {name!r}; shipped models: {valid}")
    entry = models[name]
    path = MODEL_DIR / entry["file"]
    if not path.is_file():
        raise ValueError(
            f"model {name!r}: {str(path)!r} is missing; reinstall deckland (pip install -e .)"
        )
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if digest != entry["sha256"]:
        raise ValueError(
            f"model {name!r}: {str(path)!r} fails its checksum ({digest[:12]}… instead of"
            f" {entry['sha256'][:12]}…); it is corrupt or was replaced: restore it from git"
        )
    return path


def load_model(
    name: str,
    seed: int = 0,
    symmetry: str | None = None,
    final_margin: float | None = None,
):
    """A ready greedy agent (``act(observation) -> action``) for a shipped model name or a
    model file path; ``agent.task`` and ``agent.env_id`` say which task it plays.

    ``symmetry`` and ``final_margin`` (see ``DQNAgent``): None takes a shipped model's
    entry in ``MODELS.json`` (chosen on validation episodes of the training textures), or
    the plain greedy net for a model file.
    """
    from deckland.agents.dqn import DQNAgent
    from deckland.agents.sb3 import SB3Agent
    from deckland.agents.serialization import POLICY_FORMAT, load_model_file

    path = Path(name)
    entry = registry().get(name)
    if entry is not None:
        path = model_path(name)
    elif not path.is_file():
        valid = ", ".join(model_names()) or "none shipped"
        raise ValueError(f"{name!r} is neither a shipped model ({valid}) nor a model file")
    meta, network = load_model_file(path)
    if meta["format"] == POLICY_FORMAT:  # a train-sb3 policy: set-points, played as trained
        return SB3Agent(network, task=meta["task"])
    entry = entry or {}
    return DQNAgent(
        network,
        meta["task"],
        seed=seed,
        final_margin=float(
            entry.get("final_margin", 0.0) if final_margin is None else final_margin
        ),
        symmetry=entry.get("symmetry", "none") if symmetry is None else symmetry,
    )
