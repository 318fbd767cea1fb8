"""Shipping a training run's model inside the package (``deckland register-model``)."""

from __future__ import annotations

import csv
import hashlib
import json
import re
from pathlib import Path

from deckland.agents import zoo
from deckland.agents.serialization import model_task
from deckland.training.log import SCALARS
from deckland.training.loop import MODEL, SUMMARY

MODEL_NAME = re.compile(r"[a-z0-9]+(-[a-z0-9]+)*")
"""What a shipped model's name may be (it names a file inside the package)."""


def register(name: str, run: str | Path, notes: dict | None = None) -> Path:
    """Ship run folder ``run``'s exported model as ``name``: copy ``model.pt``, record its
    checksum, the run's steps and wall-clock time (``summary.json``) and ``notes``, and
    keep its training curve (``<name>.curve.csv``: step, episode reward, success)."""
    if not MODEL_NAME.fullmatch(name):
        raise ValueError(
            f"model name {name!r} must be lower-case words joined by '-', like detection-multi"
        )
    run = Path(run)
    source = run / MODEL
    if not source.is_file():
        raise ValueError(
            f"{str(source)!r} does not exist: train the run first (deckland train TASK --out {run})"
        )
    task = model_task(source)  # a corrupt file is refused before it replaces a shipped one
    data = source.read_bytes()
    target = zoo.MODEL_DIR / f"{name}.pt"
    target.write_bytes(data)
    summary = {}
    if (run / SUMMARY).is_file():
        summary = json.loads((run / SUMMARY).read_text())
    if (run / SCALARS).is_file():
        wanted = {"charts/episode_reward": "episode_reward", "charts/success_rate": "success_rate"}
        rows: dict[int, dict] = {}
        with (run / SCALARS).open() as f:
            for row in csv.DictReader(f):
                if row["name"] in wanted:
                    rows.setdefault(int(row["step"]), {})[wanted[row["name"]]] = row["value"]
        with (zoo.MODEL_DIR / f"{name}.curve.csv").open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["step", "episode_reward", "success_rate"])
            for step, row in sorted(rows.items()):
                if len(row) == 2:
                    writer.writerow([step, row["episode_reward"], row["success_rate"]])
    models = zoo.registry()
    models[name] = {
        **summary,
        **(notes or {}),
        # Last, so that no note can stand in for the file's own facts.
        "file": target.name,
        "task": task,
        "sha256": hashlib.sha256(data).hexdigest(),
    }
    zoo.REGISTRY.write_text(json.dumps(dict(sorted(models.items())), indent=2) + "\n")
    return target
