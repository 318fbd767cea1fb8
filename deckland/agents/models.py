"""The trained models shipped inside the package, by name: ``load_model("detection-marine")``.

Each model is an fp16 export (``deckland.agents.train.export_model``) in
``deckland/models/``. ``MODELS.json`` beside them records, per name, the task, the
SHA-256 of the whole file and how it was trained; a file that does not match its
checksum is refused (the export's own checksum of the weights is checked as well).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

MODEL_DIR = Path(__file__).resolve().parent.parent / "models"
REGISTRY = MODEL_DIR / "MODELS.json"

TASK_ENVS = {
    "detection": "deckland/LandmarkDetection-v0",
    "descent": "deckland/VerticalDescent-v0",
    "landing": "deckland/Landing-v0",
}
N_ACTIONS = {"detection": 5, "descent": 5, "landing": 7}


def registry() -> dict[str, dict]:
    """Name → entry (``file``, ``task``, ``sha256``, training notes) of the shipped models."""
    if not REGISTRY.is_file():
        return {}
    return json.loads(REGISTRY.read_text())


def model_names() -> list[str]:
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


def load_model(name: str, seed: int = 0):
    """A ready greedy agent (``act(observation) -> action``) for a shipped model name or a
    model file path; ``agent.task`` and ``agent.env_id`` say which task it plays. A shipped
    model's entry may set ``final_margin`` and ``symmetry`` (see ``DQNAgent``; chosen on
    validation episodes of the training textures); a model file is played plainly greedy."""
    from deckland.agents.dqn import DQNAgent
    from deckland.agents.train import load_network, model_task

    path = Path(name)
    entry = registry().get(name)
    if entry is not None:
        path = model_path(name)
    elif not path.is_file():
        valid = ", ".join(model_names()) or "none shipped"
        raise ValueError(f"{name!r} is neither a shipped model ({valid}) nor a model file")
    task = model_task(path)
    entry = entry or {}
    agent = DQNAgent(
        load_network(path, N_ACTIONS[task]),
        seed=seed,
        final_margin=float(entry.get("final_margin", 0.0)),
        symmetry=entry.get("symmetry", "none"),
    )
    agent.task = task
    agent.env_id = TASK_ENVS[task]
    return agent


def register(name: str, run: str | Path, notes: dict | None = None) -> Path:
    """Ship run folder ``run``'s exported model as ``name``: copy ``model.pt``, record its
    checksum, the run's steps and wall-clock time (``summary.json``) and ``notes``, and
    keep its training curve (``<name>.curve.csv``: step, episode reward, success)."""
    import csv

    from deckland.agents.train import model_task

    run = Path(run)
    source = run / "model.pt"
    data = source.read_bytes()
    target = MODEL_DIR / f"{name}.pt"
    target.write_bytes(data)
    summary = {}
    if (run / "summary.json").is_file():
        summary = json.loads((run / "summary.json").read_text())
    if (run / "scalars.csv").is_file():
        wanted = {"charts/episode_reward": "episode_reward", "charts/success_rate": "success_rate"}
        rows: dict[int, dict] = {}
        with (run / "scalars.csv").open() as f:
            for row in csv.DictReader(f):
                if row["name"] in wanted:
                    rows.setdefault(int(row["step"]), {})[wanted[row["name"]]] = row["value"]
        with (MODEL_DIR / f"{name}.curve.csv").open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["step", "episode_reward", "success_rate"])
            for step, row in sorted(rows.items()):
                if len(row) == 2:
                    writer.writerow([step, row["episode_reward"], row["success_rate"]])
    models = registry()
    models[name] = {
        "file": target.name,
        "task": model_task(target),
        "sha256": hashlib.sha256(data).hexdigest(),
        **summary,
        **(notes or {}),
    }
    REGISTRY.write_text(json.dumps(dict(sorted(models.items())), indent=2) + "\n")
    return target
