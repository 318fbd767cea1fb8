"""Checkpoints: a killed run resumes exactly (weights, pre-training, log), and a corrupt or
mismatched file gives a clear error."""

import json

import pytest

torch = pytest.importorskip("torch", reason="training needs the 'learn' extra")

from deckland.agents.dqn import DQNLearner  # noqa: E402
from deckland.agents.serialization import load_network  # noqa: E402
from deckland.training.checkpoint import decode, load_checkpoint  # noqa: E402
from deckland.training.loop import train  # noqa: E402

from ..helpers import plain_data_problems  # noqa: E402
from .runs import parameters, tiny  # noqa: E402


def test_corrupt_or_mismatched_files_give_clear_errors(tmp_path):
    config = tiny()
    train(config, tmp_path, progress=False)
    with pytest.raises(ValueError, match="7 actions|trained for another task"):
        load_network(tmp_path / "model.safetensors", n_actions=7)
    model = tmp_path / "model.safetensors"
    data = bytearray(model.read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "broken.safetensors").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="corrupt|checksum"):
        load_network(tmp_path / "broken.safetensors")
    (tmp_path / "checkpoint.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path, config)
    train(tiny(lr=1e-3), tmp_path / "other", progress=False)
    with pytest.raises(ValueError, match="made with lr=0.001, the config now gives lr="):
        load_checkpoint(tmp_path / "other", config)


def test_killed_and_resumed_run_equals_an_unbroken_one(tmp_path):
    full = train(tiny(steps=48), tmp_path / "full", progress=False)
    train(tiny(steps=24), tmp_path / "broken", progress=False)  # "killed" at step 24
    resumed = train(tiny(steps=48), tmp_path / "broken", resume=True, progress=False)
    assert resumed.step == full.step and resumed.updates == full.updates
    for a, b in zip(parameters(full), parameters(resumed), strict=True):
        assert torch.equal(a, b)


def test_run_on_a_weighted_texture_list_from_toml_resumes(tmp_path):
    """A TOML list of textures (a hard ground listed twice) trains and resumes: the
    config saved in the checkpoint compares equal to the one read again from TOML."""
    toml = tmp_path / "weighted.toml"
    toml.write_text('textures = ["grass-1", "sand-7", "sand-7"]\n')
    config = tiny(steps=24, toml=str(toml))
    assert config.textures == ("grass-1", "sand-7", "sand-7")
    train(config, tmp_path / "run", progress=False)
    resumed = train(tiny(steps=48, toml=str(toml)), tmp_path / "run", resume=True, progress=False)
    assert resumed.step >= 48
    assert json.loads((tmp_path / "run" / "config.json").read_text())["textures"] == [
        "grass-1",
        "sand-7",
        "sand-7",
    ]


def _train_killed_at_update(monkeypatch, config, out, n):
    """Train into ``out`` until the ``n``-th learner update, which is "killed"."""
    original, calls = DQNLearner.update, []

    def dies(self, batch):
        calls.append(1)
        if len(calls) == n:
            raise KeyboardInterrupt
        return original(self, batch)

    monkeypatch.setattr(DQNLearner, "update", dies)
    with pytest.raises(KeyboardInterrupt):
        train(config, out, progress=False)
    monkeypatch.setattr(DQNLearner, "update", original)


def test_run_killed_in_pretraining_resumes_exactly(tmp_path, monkeypatch):
    config = tiny(steps=24, pretrain_updates=6, checkpoint_every=8)  # a checkpoint / 2
    full = train(config, tmp_path / "full", progress=False)
    _train_killed_at_update(monkeypatch, config, tmp_path / "broken", 5)
    resumed = train(config, tmp_path / "broken", resume=True, progress=False)
    assert resumed.pretrained == full.pretrained == 6
    for a, b in zip(parameters(full), parameters(resumed), strict=True):
        assert torch.equal(a, b)


def test_killed_run_resumes_its_log_without_the_rows_after_the_checkpoint(tmp_path, monkeypatch):
    """A run killed after its checkpoint wrote evaluations the resumed run writes again:
    the log keeps each once, as an unbroken run's; a fresh run starts the log anew."""

    config = tiny(steps=48, eval_every=8, eval_episodes=1, checkpoint_every=24)

    def evaluations(folder, measure="eval/success_rate"):
        lines = (folder / "scalars.csv").read_text().splitlines()
        return [line for line in lines if line.split(",")[1] == measure]

    train(config, tmp_path / "full", progress=False)
    # Killed at the update due at step 44: the evaluations at 32 and 40 are written.
    _train_killed_at_update(monkeypatch, config, tmp_path / "broken", 7)
    assert len(evaluations(tmp_path / "broken")) == 3  # steps 24, 32, 40
    train(config, tmp_path / "broken", resume=True, progress=False)
    assert evaluations(tmp_path / "broken") == evaluations(tmp_path / "full")
    # Each evaluation's clock is kept once too (its value is this machine's, not the run's).
    clocks = evaluations(tmp_path / "broken", "eval/wall_clock_s")
    assert [line.split(",")[0] for line in clocks] == ["24", "32", "40", "48"]
    assert [line.split(",")[0] for line in evaluations(tmp_path / "full")] == [
        "24",
        "32",
        "40",
        "48",
    ]
    train(config, tmp_path / "full", progress=False, force=True)  # from scratch, same folder
    assert len(evaluations(tmp_path / "full")) == 4


def test_checkpoint_keeps_the_envs_state_as_plain_data(tmp_path):
    """The checkpoint holds the envs' ``get_state()`` (plain data), not the pickled envs, and
    a checkpoint of another format is refused with the fix."""
    from deckland.training.checkpoint import CHECKPOINT, CHECKPOINT_FORMAT

    train(tiny(steps=24), tmp_path, progress=False)
    payload = torch.load(tmp_path / CHECKPOINT, weights_only=True)
    assert payload["format"] == CHECKPOINT_FORMAT
    envs = decode(payload["envs"])
    assert not plain_data_problems(envs), plain_data_problems(envs)
    payload["format"] = "deckland-checkpoint-1"
    torch.save(payload, tmp_path / CHECKPOINT)
    with pytest.raises(ValueError, match="without --resume"):
        load_checkpoint(tmp_path, tiny(steps=24))
