"""A run folder is never overwritten by accident, a failed start leaves nothing, and a run
stopped by SIGINT, SIGTERM or SIGKILL at any moment resumes to an unbroken run's weights."""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

torch = pytest.importorskip("torch", reason="training needs the 'learn' extra")

from deckland.agents.dqn import DQNLearner  # noqa: E402
from deckland.files import Interrupted  # noqa: E402
from deckland.training.checkpoint import CHECKPOINT, load_checkpoint  # noqa: E402
from deckland.training.loop import train  # noqa: E402

from .runs import parameters, tiny  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def test_a_folder_that_holds_a_run_is_refused_and_left_whole(tmp_path):
    train(tiny(steps=24), tmp_path, progress=False)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    with pytest.raises(ValueError, match="holds a run; use --resume .* or --force"):
        train(tiny(steps=16), tmp_path, progress=False)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


def test_force_starts_over_and_keeps_files_that_are_not_the_runs(tmp_path):
    train(tiny(steps=24), tmp_path, progress=False)
    (tmp_path / "notes.txt").write_text("mine")
    state = train(tiny(steps=16), tmp_path, progress=False, force=True)
    assert state.step == 16
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert load_checkpoint(tmp_path, tiny(steps=16)).step == 16


def test_a_failed_start_leaves_no_folder_behind(tmp_path):
    with pytest.raises(ValueError, match="init_from"):
        train(tiny(init_from=str(tmp_path / "missing.safetensors")), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def _interrupt_at_update(monkeypatch, n, signum):
    """The ``n``-th learner update sends this process ``signum``, as a user's Ctrl-C or a
    scheduler's SIGTERM would arrive in the middle of the work."""
    original, calls = DQNLearner.update, []

    def update(self, batch):
        calls.append(1)
        if len(calls) == n:
            os.kill(os.getpid(), signum)
        return original(self, batch)

    monkeypatch.setattr(DQNLearner, "update", update)
    return original


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_at_a_random_update_saves_a_checkpoint_that_resumes_exactly(
    tmp_path, monkeypatch, signum
):
    config = tiny(steps=64, checkpoint_every=10**9)  # no periodic checkpoint to fall back on
    full = train(config, tmp_path / "full", progress=False)
    at = random.Random(signum).randint(1, full.updates - 1)
    original = _interrupt_at_update(monkeypatch, at, signum)
    with pytest.raises(Interrupted, match="checkpoint saved .* --resume"):
        train(config, tmp_path / "broken", progress=False)
    monkeypatch.setattr(DQNLearner, "update", original)
    stopped = load_checkpoint(tmp_path / "broken", config)
    assert 0 < stopped.step < config.steps
    resumed = train(config, tmp_path / "broken", resume=True, progress=False)
    assert (resumed.step, resumed.updates) == (full.step, full.updates)
    for a, b in zip(parameters(full), parameters(resumed), strict=True):
        assert torch.equal(a, b)


def _cli(toml: Path, out: Path, *extra: str) -> subprocess.Popen:
    command = [sys.executable, "-m", "deckland", "train", "--config", str(toml), "--out", str(out)]
    return subprocess.Popen(
        [*command, *extra], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


TINY_TOML = """task = "detection"
textures = "single"
steps = 400
num_envs = 4
prefill = 16
batch_size = 8
update_every = 4
target_sync = 16
eval_every = 1000000000
checkpoint_every = 40
replay_capacities = [100, 100, 400]
torch_threads = 1
"""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGKILL])
def test_the_train_command_stopped_at_a_random_moment_resumes_to_the_same_weights(tmp_path, signum):
    """SIGINT: the command saves and says so in one line; SIGKILL: nothing can be saved, the
    last periodic checkpoint is resumed. Either way the final weights are an unbroken run's."""
    toml = tmp_path / "tiny.toml"
    toml.write_text(TINY_TOML)
    unbroken = _cli(toml, tmp_path / "full")
    assert unbroken.wait(timeout=120) == 0, unbroken.stderr.read()
    broken = _cli(toml, tmp_path / "broken")
    deadline = time.monotonic() + 60
    while not (tmp_path / "broken" / CHECKPOINT).is_file() and broken.poll() is None:
        assert time.monotonic() < deadline, "no checkpoint within a minute"
        time.sleep(0.02)
    time.sleep(random.Random(int(signum)).uniform(0.0, 0.5))
    broken.send_signal(signum)
    code = broken.wait(timeout=60)
    stderr = broken.stderr.read()
    if code == 0:
        pytest.skip("the run finished before the signal arrived (a very fast machine)")
    if signum == signal.SIGINT:
        assert code == 130, stderr
        last = stderr.strip().splitlines()[-1]
        assert "SIGINT at step" in last and "--resume" in last and "Traceback" not in stderr
    resumed = _cli(toml, tmp_path / "broken", "--resume")
    assert resumed.wait(timeout=120) == 0, resumed.stderr.read()
    from deckland.training.config import config_from

    config = config_from("cpu", str(toml))
    full, again = (
        load_checkpoint(tmp_path / "full", config),
        load_checkpoint(tmp_path / "broken", config),
    )
    assert again.step == full.step == 400
    for a, b in zip(parameters(full), parameters(again), strict=True):
        assert torch.equal(a, b)
