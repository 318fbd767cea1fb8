"""Shipping a training run's model inside the package (``deckland register-model``).

Everything is read and checked first (the name, the run folder, the model, its summary,
its scalars, the registry); only then are the model, its curve and ``MODELS.json``
written, each atomically, so a refused registration changes nothing in the package.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import re
from pathlib import Path

from deckland.agents import zoo
from deckland.agents.sb3 import load_sb3_model
from deckland.agents.serialization import MODEL_SUFFIX, check_model_bytes, policy_bytes
from deckland.files import write_bytes, write_text
from deckland.training.log import SCALARS
from deckland.training.loop import MODEL, SUMMARY
from deckland.training.sb3 import MODEL as SB3_MODEL

MODEL_NAME = re.compile(r"[a-z0-9]+(-[a-z0-9]+)*")
"""What a shipped model's name may be (it names a file inside the package)."""

_CURVE = {"charts/episode_reward": "episode_reward", "charts/success_rate": "success_rate"}
"""The scalars a shipped curve keeps, by their column name."""


def register(name: str, run: str | Path, notes: dict | None = None) -> Path:
    """Ship run folder ``run``'s exported model as ``name``: copy its model file, record its
    checksum, the run's steps and wall-clock time (``summary.json``) and ``notes``, and
    keep its training curve (``<name>.curve.csv``: step, episode reward, success). A
    ``train-sb3`` run's ``model.zip`` is shipped as its policy's fp16 file."""
    if not isinstance(name, str) or not MODEL_NAME.fullmatch(name):
        raise ValueError(
            f"model name {name!r} must be lower-case words joined by '-', like detection-multi"
        )
    if notes is not None and not isinstance(notes, dict):
        raise ValueError(f"notes must be a JSON object, not {type(notes).__name__}")
    run = Path(run)
    if not run.is_dir():
        raise ValueError(
            f"run folder {str(run)!r} does not exist: train it first (deckland train TASK"
            f" --out {run})"
        )
    source = run / MODEL
    if source.is_file():
        data = source.read_bytes()
    elif (run / SB3_MODEL).is_file():  # a train-sb3 run: its policy in fp16, as a file
        source = run / SB3_MODEL
        data = policy_bytes(load_sb3_model(str(source)), "continuous")
    else:
        raise ValueError(
            f"{str(source)!r} does not exist: train the run first (deckland train TASK --out"
            f" {run}, or deckland train-sb3 --out {run})"
        )
    # The very bytes that are copied are checked: a corrupt file replaces nothing.
    task = check_model_bytes(data, source)["task"]
    summary = _read_json(run / SUMMARY, "the run's summary") if (run / SUMMARY).is_file() else {}
    if "seconds" in summary and "wall_clock_s" not in summary:
        # The DQN loop writes "wall_clock_s" and train-sb3 "seconds"; the registry keeps a
        # model's training time under one key, whichever trained it.
        seconds = summary.pop("seconds")
        if isinstance(seconds, bool) or not isinstance(seconds, int | float):
            raise ValueError(
                f"the run's summary {str(run / SUMMARY)!r} gives seconds {seconds!r}, not a"
                " number: train the run again or fix its summary.json"
            )
        summary["wall_clock_s"] = round(float(seconds), 1)
    curve = _curve(run / SCALARS) if (run / SCALARS).is_file() else None
    models = _registry()
    target = zoo.MODEL_DIR / f"{name}{MODEL_SUFFIX}"
    models[name] = {
        **summary,
        **(notes or {}),
        # Last, so that no note can stand in for the file's own facts.
        "file": target.name,
        "task": task,
        "sha256": hashlib.sha256(data).hexdigest(),
    }
    registry_text = json.dumps(dict(sorted(models.items())), indent=2) + "\n"
    # The registry last: until it names the new checksum, nothing loads a half-shipped model.
    write_bytes(target, data)
    if curve is not None:
        write_text(zoo.MODEL_DIR / f"{name}.curve.csv", curve)
    write_text(zoo.REGISTRY, registry_text)
    return target


def _read_json(path: Path, what: str) -> dict:
    try:
        value = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{what} {str(path)!r} is not readable JSON ({error})") from error
    if not isinstance(value, dict):
        raise ValueError(f"{what} {str(path)!r} is not a JSON object")
    return value


def _registry() -> dict:
    """The shipped models' registry as it is now (refused if it cannot be read)."""
    if not zoo.REGISTRY.is_file():
        return {}
    return _read_json(zoo.REGISTRY, "the model registry")


def _curve(scalars: Path) -> str | None:
    """The training curve CSV text (step, episode reward, success) of a run's scalars;
    None when they log neither (a ``train-sb3`` run's curve is its own figure's)."""
    rows: dict[int, dict] = {}
    try:
        with scalars.open(newline="") as f:
            for row in csv.DictReader(f):
                if row.get("name") in _CURVE:
                    rows.setdefault(int(row["step"]), {})[_CURVE[row["name"]]] = row["value"]
    except (OSError, UnicodeDecodeError, csv.Error, KeyError, TypeError, ValueError) as error:
        raise ValueError(
            f"the run's scalars {str(scalars)!r} are not readable ({type(error).__name__}: {error})"
        ) from error
    if not rows:
        return None
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(["step", "episode_reward", "success_rate"])
    for step, row in sorted(rows.items()):
        if len(row) == 2:
            writer.writerow([step, row["episode_reward"], row["success_rate"]])
    return text.getvalue()
