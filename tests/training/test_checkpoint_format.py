"""The checkpoint format (4): tensors and plain data read with ``weights_only=True``, so a
crafted checkpoint runs no code; numpy values, generators and the replay come back
exactly; older formats and changed configs are refused with the fix."""

import io
import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="training needs the 'learn' extra")

from deckland.agents.replay import PartitionedReplay, ReplayBuffer  # noqa: E402
from deckland.training.checkpoint import (  # noqa: E402
    CHECKPOINT,
    CHECKPOINT_FORMAT,
    decode,
    encode,
    load_checkpoint,
)
from deckland.training.loop import train  # noqa: E402

from .runs import tiny  # noqa: E402


class RunsCode:
    """Unpickled, it creates ``marker``: the marker's existence shows the file's code ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _round_trip(value):
    """``value`` through a checkpoint's encoding and a tensor-only ``torch.load``."""
    buffer = io.BytesIO()
    torch.save(encode(value), buffer)
    buffer.seek(0)
    return decode(torch.load(buffer, weights_only=True))


def test_a_crafted_checkpoint_is_refused_and_its_code_never_runs(tmp_path):
    """Row 3 for checkpoints: ``--resume`` on a crafted file ran its code."""
    marker = tmp_path / "code-ran"
    torch.save({"format": CHECKPOINT_FORMAT, "rest": RunsCode(marker)}, tmp_path / CHECKPOINT)
    with pytest.raises(ValueError, match="Python objects .* never has") as error:
        load_checkpoint(tmp_path, tiny())
    assert "\n" not in str(error.value)
    assert not marker.exists(), "loading the checkpoint ran the pickle's code"


def test_a_run_checkpoint_reads_with_the_tensor_only_loader(tmp_path):
    """The whole checkpoint of a real run loads with ``weights_only=True``: no pickled
    objects, no pickle inside a bytes field."""
    train(tiny(steps=24), tmp_path, progress=False)
    payload = torch.load(tmp_path / CHECKPOINT, weights_only=True)
    assert payload["format"] == CHECKPOINT_FORMAT == "deckland-checkpoint-4"
    rest = decode(payload["rest"])
    assert isinstance(rest["rng"], np.random.Generator)
    assert rest["obs"].dtype == np.uint8 and rest["obs"].shape[0] == 4
    assert not any(isinstance(v, bytes) for v in payload.values())


def test_numpy_values_and_generators_come_back_exactly():
    values = {
        "uint8": np.arange(24, dtype=np.uint8).reshape(2, 3, 4),
        "uint64": np.array([2**64 - 1], np.uint64),
        "bool": np.array([True, False]),
        "float32_scalar": np.float32(0.1),
        "int64_scalar": np.int64(-3),
        "empty": np.zeros((0, 2), np.float32),
        "strided": np.arange(10.0)[::3],
        "nan": np.array([np.nan, 1.5]),
        "plain": [(1.5, True), None, "x", 2**70],
    }
    back = _round_trip(values)
    for name, value in values.items():
        if isinstance(value, (np.ndarray, np.generic)):
            assert type(back[name]) is type(value) and back[name].dtype == value.dtype, name
            np.testing.assert_array_equal(back[name], value, err_msg=name)
        else:
            assert back[name] == value
    for generator in (np.random.default_rng(7), np.random.Generator(np.random.MT19937(7))):
        generator.random(5)
        restored = _round_trip(generator)
        assert np.array_equal(restored.random(8), generator.random(8))
    with pytest.raises(TypeError, match="cannot hold"):
        encode({"x": np.array([object()])})
    with pytest.raises(TypeError, match="cannot hold"):
        encode({"x": RunsCode("never")})


def _fill(replay, rng, n=300):
    episode_start = True
    for _ in range(n):
        obs = rng.integers(0, 256, (4, 84, 84), np.uint8)
        reward = float(rng.choice([1.0, -1.0, -0.01], p=[0.1, 0.1, 0.8]))
        done = bool(rng.random() < 0.1)
        replay.add(obs, int(rng.integers(5)), reward, obs, done, episode_start)
        episode_start = done


def _sample(replay, seed):
    return replay.sample(np.random.default_rng(seed), 32)


@pytest.mark.parametrize("kind", ["uniform", "partitioned"])
def test_a_replay_restored_from_its_state_samples_the_same_batches(kind):
    def make():
        if kind == "uniform":
            return ReplayBuffer(120)
        return PartitionedReplay((20, 20, 100), (0.25, 0.25, 0.5))

    replay = make()
    _fill(replay, np.random.default_rng(3))
    restored = make()
    restored.set_state(_round_trip(replay)["state"])
    a, b = (
        replay.sample(np.random.default_rng(9), 32),
        restored.sample(np.random.default_rng(9), 32),
    )
    for field in ("obs", "actions", "rewards", "next_obs", "dones", "expert_actions"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    _fill(replay, np.random.default_rng(4), 50)  # both go on alike after the restore
    _fill(restored, np.random.default_rng(4), 50)
    a, b = (
        replay.sample(np.random.default_rng(5), 32),
        restored.sample(np.random.default_rng(5), 32),
    )
    np.testing.assert_array_equal(a.obs, b.obs)
    with pytest.raises(ValueError, match="same settings"):
        (ReplayBuffer(60) if kind == "uniform" else PartitionedReplay((20, 20, 50))).set_state(
            replay.get_state()
        )
    clone = pickle.loads(pickle.dumps(replay))  # pickling (for worker processes) still works
    np.testing.assert_array_equal(
        clone.sample(np.random.default_rng(1), 8).obs,
        replay.sample(np.random.default_rng(1), 8).obs,
    )


def test_an_older_checkpoint_is_refused_with_the_message_to_start_again(tmp_path):
    """A format-3 checkpoint (numpy objects and a pickled ``rest``) is not unpickled: one
    line says to start again."""
    torch.save(
        {
            "format": "deckland-checkpoint-3",
            "envs": {"autoreset": np.zeros(4, bool)},
            "rest": pickle.dumps({"step": 24}),
        },
        tmp_path / CHECKPOINT,
    )
    with pytest.raises(ValueError, match="deckland-checkpoint-3.*without --resume") as error:
        load_checkpoint(tmp_path, tiny())
    assert "\n" not in str(error.value)


def test_a_resume_with_another_config_names_each_differing_field(tmp_path):
    """Row 14: the error names the fields and both values, and --steps may still change."""
    train(tiny(steps=24, lr=1e-4, gamma=0.9), tmp_path, progress=False)
    with pytest.raises(ValueError) as error:
        load_checkpoint(tmp_path, tiny(steps=48, lr=3e-4, gamma=0.9, batch_size=16))
    message = str(error.value)
    assert "made with lr=0.0001, batch_size=8, the config now gives lr=0.0003, batch_size=16" in (
        message
    )
    assert "only --steps may change" in message and "gamma" not in message
    assert load_checkpoint(tmp_path, tiny(steps=48, lr=1e-4, gamma=0.9)).step == 24
