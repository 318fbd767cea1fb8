"""The model file: fp16 safetensors with deckland's JSON metadata and a checksum, read
without running code; anything else is refused in one line naming the file; old pickled
models convert once, only when trusted."""

import hashlib
import io
import json
import pickle
import warnings

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")
safetensors_torch = pytest.importorskip("safetensors.torch")
from safetensors import safe_open  # noqa: E402

from deckland.agents import zoo  # noqa: E402
from deckland.agents.dqn import QNetwork  # noqa: E402
from deckland.agents.serialization import (  # noqa: E402
    MODEL_FORMAT,
    convert_legacy_model,
    export_model,
    load_network,
    model_task,
)


class RunsCode:
    """A pickle payload that creates ``marker`` when it is unpickled (as ``os.system`` would
    run a command): the marker's existence shows that loading ran the file's code."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _legacy_model(path, network, task="detection"):
    """A ``deckland-model-1`` file, as the old ``export_model`` wrote it (a pickle)."""
    weights = {k: v.detach().to(torch.float16) for k, v in network.state_dict().items()}
    buffer = io.BytesIO()
    torch.save(weights, buffer)
    blob = buffer.getvalue()
    meta = {
        "format": "deckland-model-1",
        "task": task,
        "layout": network.layout,
        "input_norm": network.input_norm,
        "n_actions": np.int64(network.n_actions),  # as the old files hold it
        "sha256": hashlib.sha256(blob).hexdigest(),
    }
    torch.save({"meta": meta, "weights": blob}, path, pickle_protocol=4)
    return weights


def _frames(seed=1, n=2):
    return torch.as_tensor(np.random.default_rng(seed).integers(0, 256, (n, 4, 84, 84), np.uint8))


def test_exported_model_keeps_its_input_norm(tmp_path):
    net = QNetwork(5, input_norm="frame")
    path = export_model(net, "detection", tmp_path / "m.safetensors")
    loaded = load_network(path, 5)
    assert loaded.input_norm == "frame"
    obs = _frames()
    assert torch.allclose(loaded(obs), net(obs), atol=1e-2)


def test_a_narrow_network_loads_at_its_own_width_in_a_smaller_file(tmp_path):
    wide = export_model(QNetwork(5), "descent", tmp_path / "wide.safetensors")
    net = QNetwork(5, hidden=64)
    narrow = export_model(net, "descent", tmp_path / "narrow.safetensors")
    loaded = load_network(narrow, 5)
    assert loaded.hidden == 64
    obs = _frames()
    assert torch.allclose(loaded(obs), net(obs), atol=1e-2)
    assert narrow.stat().st_size < wide.stat().st_size / 6


def test_a_dense_layer_of_a_bad_shape_is_a_corrupt_file_not_a_crash(tmp_path):
    from deckland.agents.serialization import _model_bytes

    tensors = {k: v.half() for k, v in QNetwork(5).state_dict().items()}
    meta = {"task": "descent", "layout": "qlab", "input_norm": "unit", "n_actions": 5}
    for shape in ((512,), (10**6, 0)):
        tensors["head.1.weight"] = torch.zeros(shape, dtype=torch.float16)
        path = tmp_path / "bad.safetensors"
        path.write_bytes(_model_bytes(tensors, meta))
        with pytest.raises(ValueError, match="is corrupt: its dense layer head.1.weight has"):
            load_network(path, 5)


def test_export_is_fp16_safetensors_with_json_metadata(tmp_path):
    """The file is plain safetensors: fp16 tensors and deckland's JSON in its header."""
    path = export_model(QNetwork(7), "landing", tmp_path / "m.safetensors")
    with safe_open(str(path), framework="pt") as f:
        meta = json.loads(f.metadata()["deckland"])
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    assert meta["format"] == MODEL_FORMAT == "deckland-model-2"
    assert (meta["task"], meta["n_actions"], meta["layout"]) == ("landing", 7, "qlab")
    assert meta["input_norm"] == "unit" and len(meta["sha256"]) == 64
    assert tensors and all(t.dtype == torch.float16 for t in tensors.values())
    assert model_task(path) == "landing"


@pytest.mark.parametrize("container", ["torch.save", "pickle"])
def test_a_crafted_pickle_never_runs_when_loaded_as_a_model(tmp_path, container):
    """Row 3: ``eval evil.pt`` ran the file's code; now every model loader refuses it
    with a ValueError and the code never runs."""
    marker = tmp_path / "code-ran"
    evil = tmp_path / "evil.pt"
    payload = {"meta": RunsCode(marker), "weights": b""}
    if container == "torch.save":
        torch.save(payload, evil)
    else:
        evil.write_bytes(pickle.dumps(payload))
    for load in (load_network, model_task, zoo.load_model):
        with pytest.raises(ValueError, match="pickle") as error:
            load(str(evil))
        assert "evil.pt" in str(error.value) and "\n" not in str(error.value)
    assert not marker.exists(), "loading the model ran the pickle's code"


def test_files_that_are_not_models_are_refused_in_one_line_naming_the_file(tmp_path):
    """Row 14: random bytes, a checkpoint, an old pickled model, a safetensors file without
    deckland's metadata or an empty file: one ValueError line, the file named, the fix."""
    rng = np.random.default_rng(0)
    cases = {
        "random.safetensors": (rng.integers(0, 256, 4096, np.uint8).tobytes(), "not a deckland"),
        "empty.safetensors": (b"", "not a deckland"),
        "plain.safetensors": (
            safetensors_torch.save({"w": torch.zeros(3)}, metadata={"other": "x"}),
            "without deckland's metadata",
        ),
    }
    for name, (data, _) in cases.items():
        (tmp_path / name).write_bytes(data)
    torch.save({"format": "deckland-checkpoint-4", "online": {}}, tmp_path / "checkpoint.pt")
    cases["checkpoint.pt"] = (None, "training checkpoint, not a model: use .*model.safetensors")
    _legacy_model(tmp_path / "old.pt", QNetwork(5))
    cases["old.pt"] = (None, "old pickled deckland model .*convert-model .*--trust")
    cases["missing.safetensors"] = (None, "does not exist")
    for name, (_, expected) in cases.items():
        with pytest.raises(ValueError, match=expected) as error:
            load_network(tmp_path / name)
        message = str(error.value)
        assert name in message and "\n" not in message, message


def test_a_tampered_model_is_refused(tmp_path):
    """A flipped weight fails the checksum; metadata that does not fit the weights (with a
    matching checksum) is refused before the network is used."""
    path = export_model(QNetwork(5), "detection", tmp_path / "m.safetensors")
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "flipped.safetensors").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="fails its checksum"):
        load_network(tmp_path / "flipped.safetensors")
    with safe_open(str(path), framework="pt") as f:
        meta = json.loads(f.metadata()["deckland"])
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    meta["n_actions"] = 7
    wrong = safetensors_torch.save(tensors, metadata={"deckland": json.dumps(meta)})
    (tmp_path / "wrong.safetensors").write_bytes(wrong)
    with pytest.raises(ValueError, match="does not hold the network"):
        load_network(tmp_path / "wrong.safetensors")
    with pytest.raises(ValueError, match="7 actions but the task has 5"):
        load_network(tmp_path / "wrong.safetensors", n_actions=5)


def test_an_old_model_converts_bit_for_bit_only_when_trusted(tmp_path):
    """``convert_legacy_model`` refuses without trust (writing nothing), warns with it, and
    the new file holds the same fp16 weights, so the same Q-values."""
    network = QNetwork(5, input_norm="frame")
    old, new = tmp_path / "old.pt", tmp_path / "new.safetensors"
    weights = _legacy_model(old, network)
    with pytest.raises(ValueError, match="can run any code.*--trust"):
        convert_legacy_model(old, new)
    assert not new.exists()
    with pytest.warns(UserWarning, match="run code"):
        assert convert_legacy_model(old, new, trust=True) == new
    with safe_open(str(new), framework="pt") as f:
        converted = {k: f.get_tensor(k) for k in f.keys()}
    assert converted.keys() == weights.keys()
    for name, tensor in weights.items():
        assert converted[name].dtype == torch.float16
        assert torch.equal(converted[name].view(torch.int16), tensor.view(torch.int16)), name
    reference = QNetwork(5, input_norm="frame")
    reference.load_state_dict({k: v.float() for k, v in weights.items()})
    with torch.no_grad():
        assert torch.equal(load_network(new, 5)(_frames()), reference.eval()(_frames()))
    assert model_task(new) == "detection"
    with pytest.raises(ValueError, match="already exists"):
        convert_legacy_model(old, new, trust=True)
    with pytest.raises(ValueError, match="already a safetensors"):
        convert_legacy_model(new, tmp_path / "again.safetensors", trust=True)
    with pytest.raises(ValueError, match="NAME.safetensors"):
        convert_legacy_model(old, tmp_path / "new.pt", trust=True)


def test_conversion_never_runs_a_crafted_pickle_even_when_trusted(tmp_path):
    """A trusted conversion still reads the pickle with an unpickler that refuses every
    class and function reference: a crafted file is refused and its code never runs."""
    marker = tmp_path / "code-ran"
    evil = tmp_path / "evil.pt"
    torch.save({"meta": RunsCode(marker), "weights": b""}, evil)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="refused reference"):
            convert_legacy_model(evil, tmp_path / "new.safetensors", trust=True)
    assert not marker.exists() and not (tmp_path / "new.safetensors").exists()
    torch.save({"format": "deckland-checkpoint-4"}, tmp_path / "checkpoint.pt")
    with pytest.raises(ValueError, match="training checkpoint, not a model"):
        convert_legacy_model(tmp_path / "checkpoint.pt", tmp_path / "c.safetensors", trust=True)


SHIPPED_Q_VALUES = {
    "descent-multi": [-0.04537478, -0.04527175, -0.04286386, -0.04545491, -0.04514202],
    "detection-multi": [0.27110055, -0.28392664, -0.16103696, -0.28157902, -0.80242288],
}
"""Each shipped model converted from a pickled ``.pt`` file (deckland-model-1): its
Q-values on ``_frames(18, 1)``, computed from that file before the conversion. (The
marine networks were retrained since, straight into safetensors.)"""


def test_the_shipped_models_are_safetensors_giving_their_old_q_values():
    """The conversion of the shipped models kept their weights: the same Q-values as the
    pickled files gave on a fixed frame, from fp16 safetensors files."""
    frame = _frames(18, 1)
    assert all(zoo.model_path(name).suffix == ".safetensors" for name in zoo.model_names())
    for name, expected in SHIPPED_Q_VALUES.items():
        path = zoo.model_path(name)
        assert path.suffix == ".safetensors"
        with torch.no_grad():
            q = load_network(path)(frame)[0].numpy()
        np.testing.assert_allclose(q, expected, rtol=1e-5, atol=1e-6, err_msg=name)
