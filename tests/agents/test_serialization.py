"""The model file: fp16 weights with a checksum, and the input norm it was trained with."""

import io

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")

from deckland.agents.dqn import QNetwork  # noqa: E402
from deckland.agents.serialization import export_model, load_network  # noqa: E402


def test_exported_model_keeps_its_input_norm(tmp_path):
    net = QNetwork(5, input_norm="frame")
    path = export_model(net, "detection", tmp_path / "m.pt")
    loaded = load_network(path, 5)
    assert loaded.input_norm == "frame"
    obs = torch.as_tensor(np.random.default_rng(1).integers(0, 255, (2, 4, 84, 84), np.uint8))
    assert torch.allclose(loaded(obs), net(obs), atol=1e-2)


def test_export_is_fp16_with_checksum(tmp_path):
    path = export_model(QNetwork(5), "detection", tmp_path / "m.pt")
    payload = torch.load(path, weights_only=False)
    assert len(payload["meta"]["sha256"]) == 64
    weights = torch.load(io.BytesIO(payload["weights"]), weights_only=True)
    assert all(w.dtype == torch.float16 for w in weights.values())
