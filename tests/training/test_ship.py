"""Shipping a run's model (training/ship.py): bad names, missing folders, missing or corrupt
files are refused before anything in the package changes; what is written, is written
atomically."""

import json
import os

import pytest

torch = pytest.importorskip("torch", reason="model files need the 'learn' extra")

from deckland import files  # noqa: E402
from deckland.agents import zoo  # noqa: E402
from deckland.agents.dqn import QNetwork  # noqa: E402
from deckland.agents.serialization import export_model  # noqa: E402
from deckland.training.ship import register  # noqa: E402

MODEL = "model.safetensors"


@pytest.fixture
def model_dir(tmp_path, monkeypatch):
    """An empty stand-in for the package's model folder (``zoo`` reads it, ``register``
    writes it through ``zoo``)."""
    folder = tmp_path / "models"
    folder.mkdir()
    monkeypatch.setattr(zoo, "MODEL_DIR", folder)
    monkeypatch.setattr(zoo, "REGISTRY", folder / "MODELS.json")
    return folder


@pytest.fixture
def run(tmp_path):
    """A run folder with an exported model and the scalars of a training curve."""
    folder = tmp_path / "run"
    export_model(QNetwork(5), "descent", folder / MODEL)
    (folder / "scalars.csv").write_text(
        "step,name,value\n1000,charts/episode_reward,0.5\n1000,charts/success_rate,0.25\n"
    )
    (folder / "summary.json").write_text(json.dumps({"steps": 1000}))
    return folder


def _contents(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_model_is_shipped_with_its_own_facts_whatever_the_notes_say(model_dir, run):
    target = register("descent-test", run, {"task": "detection", "recipe": "by hand"})
    assert target == model_dir / "descent-test.safetensors"
    assert target.read_bytes() == (run / MODEL).read_bytes()
    entry = zoo.registry()["descent-test"]
    assert entry["task"] == "descent" and entry["recipe"] == "by hand"
    assert entry["steps"] == 1000 and entry["file"] == target.name
    assert zoo.load_model("descent-test").task == "descent"
    curve = (model_dir / "descent-test.curve.csv").read_text().splitlines()
    assert curve == ["step,episode_reward,success_rate", "1000,0.5,0.25"]


def test_a_train_sb3_runs_seconds_are_shipped_as_the_registrys_one_training_time(model_dir, run):
    """train-sb3 writes "seconds" where the DQN loop writes "wall_clock_s": the registry
    keeps one key, rounded, and a summary with both keeps its own wall_clock_s."""
    (run / "summary.json").write_text(json.dumps({"steps": 1000, "seconds": 10.04}))
    register("descent-test", run)
    entry = zoo.registry()["descent-test"]
    assert entry["wall_clock_s"] == 10.0 and "seconds" not in entry
    (run / "summary.json").write_text(json.dumps({"wall_clock_s": 5.0, "seconds": 7.0}))
    register("descent-test", run)
    assert zoo.registry()["descent-test"]["wall_clock_s"] == 5.0


@pytest.mark.parametrize("seconds", [None, "ten", True])
def test_a_summary_whose_seconds_are_not_a_number_is_one_line_and_writes_nothing(
    model_dir, run, seconds
):
    (run / "summary.json").write_text(json.dumps({"steps": 1000, "seconds": seconds}))
    before = _contents(model_dir)
    with pytest.raises(ValueError, match="not a number: train the run again"):
        register("descent-test", run)
    assert _contents(model_dir) == before


@pytest.mark.parametrize("name", ["../escape", "../../x", "Detection", "a b", "", "x/y", "a."])
def test_a_bad_name_is_refused(model_dir, run, name):
    with pytest.raises(ValueError, match="model name"):
        register(name, run)
    assert list(model_dir.iterdir()) == []
    assert not (model_dir.parent / "x.safetensors").exists()


def test_a_missing_run_folder_is_one_line_and_writes_nothing(model_dir, tmp_path):
    """Row 2: a missing run folder gave a traceback."""
    with pytest.raises(ValueError, match="run folder .*nope.* does not exist") as error:
        register("descent-test", tmp_path / "nope")
    assert "\n" not in str(error.value)
    (tmp_path / "empty-run").mkdir()
    with pytest.raises(ValueError, match="train the run first"):
        register("descent-test", tmp_path / "empty-run")
    assert list(model_dir.iterdir()) == []


@pytest.mark.parametrize("what", ["random bytes", "flipped byte", "checkpoint", "pickle"])
def test_a_corrupt_model_replaces_nothing(model_dir, run, what):
    """Row 2: random bytes were copied over the shipped model before they were checked."""
    register("descent-test", run)
    shipped = _contents(model_dir)
    data = bytearray((run / MODEL).read_bytes())
    if what == "random bytes":
        data = os.urandom(len(data))
    elif what == "flipped byte":
        data[len(data) // 2] ^= 0xFF
    elif what == "checkpoint":
        path = run / MODEL
        torch.save({"format": "deckland-checkpoint-4"}, path)
        data = path.read_bytes()
    else:
        data = b"\x80\x04K\x01."  # the pickle of 1
    (run / MODEL).write_bytes(bytes(data))
    (run / "summary.json").write_text(json.dumps({"steps": 2000}))
    with pytest.raises(ValueError, match="checksum|corrupt|not a deckland model|checkpoint|pickle"):
        register("descent-test", run)
    assert _contents(model_dir) == shipped
    zoo.load_model("descent-test")  # still the good one, with its checksum


def test_an_unreadable_summary_or_registry_is_refused_before_anything_is_written(model_dir, run):
    (run / "summary.json").write_text("{not json")
    with pytest.raises(ValueError, match="summary .* not readable JSON"):
        register("descent-test", run)
    assert list(model_dir.iterdir()) == []
    (run / "summary.json").write_text("{}")
    zoo.REGISTRY.write_text("[broken")
    with pytest.raises(ValueError, match="registry .* not readable JSON"):
        register("descent-test", run)
    assert [p.name for p in model_dir.iterdir()] == ["MODELS.json"]


def test_the_files_are_written_atomically(model_dir, run, monkeypatch):
    """A crash while a file is being written (here: the rename that completes it fails)
    leaves the shipped model and the registry as they were, and no stray files."""
    register("descent-test", run)
    shipped = _contents(model_dir)
    export_model(QNetwork(5), "descent", run / MODEL)  # new weights to ship

    def crash(*args):
        raise OSError("disk full")

    monkeypatch.setattr(files.os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        register("descent-test", run)
    assert _contents(model_dir) == shipped
