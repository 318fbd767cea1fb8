"""Shipping a run's model (training/ship.py): bad names, missing or corrupt files are
refused before anything in the package changes."""

import pytest

pytest.importorskip("torch", reason="model files need the 'learn' extra")

from deckland.agents import zoo  # noqa: E402
from deckland.agents.dqn import QNetwork  # noqa: E402
from deckland.agents.serialization import export_model  # noqa: E402
from deckland.training.ship import register  # noqa: E402


@pytest.fixture
def model_dir(tmp_path, monkeypatch):
    folder = tmp_path / "models"
    folder.mkdir()
    monkeypatch.setattr(zoo, "MODEL_DIR", folder)
    monkeypatch.setattr(zoo, "REGISTRY", folder / "MODELS.json")
    return folder


def test_a_model_is_shipped_with_its_own_facts_whatever_the_notes_say(model_dir, tmp_path):
    export_model(QNetwork(5), "descent", tmp_path / "model.pt")
    register("descent-test", tmp_path, {"task": "detection", "recipe": "by hand"})
    entry = zoo.registry()["descent-test"]
    assert entry["task"] == "descent" and entry["recipe"] == "by hand"
    assert zoo.load_model("descent-test").task == "descent"


@pytest.mark.parametrize("name", ["../escape", "Detection", "a b", ""])
def test_a_bad_name_is_refused(model_dir, tmp_path, name):
    export_model(QNetwork(5), "descent", tmp_path / "model.pt")
    with pytest.raises(ValueError, match="model name"):
        register(name, tmp_path)
    assert list(model_dir.iterdir()) == []


def test_a_missing_or_corrupt_model_replaces_nothing(model_dir, tmp_path):
    with pytest.raises(ValueError, match="train the run first"):
        register("descent-test", tmp_path)
    export_model(QNetwork(5), "descent", tmp_path / "model.pt")
    register("descent-test", tmp_path)
    shipped = (model_dir / "descent-test.pt").read_bytes()
    data = bytearray((tmp_path / "model.pt").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "model.pt").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum|corrupt"):
        register("descent-test", tmp_path)
    assert (model_dir / "descent-test.pt").read_bytes() == shipped
    zoo.load_model("descent-test")  # still the good one, with its checksum
