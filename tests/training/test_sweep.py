"""``deckland sweep``: a grid of settings × seeds as Ray Tune trials, each a run folder as
``deckland train`` writes it, with a summary; bad parameters are refused by name."""

import json
import sys

import pytest

from deckland.training.sweep import parse_params, trials

from .runs import tiny


def test_params_are_read_as_toml_and_checked_by_name():
    assert parse_params(["lr=1e-4,3e-4", "double=true,false"]) == {
        "lr": [1e-4, 3e-4],
        "double": [True, False],
    }
    with pytest.raises(ValueError, match="'speed' is no training setting"):
        parse_params(["speed=1,2"])
    with pytest.raises(ValueError, match="write NAME=VALUE"):
        parse_params(["lr"])
    with pytest.raises(ValueError, match="batch_size"):
        trials(tiny(), {"batch_size": [0]}, 1)  # TrainConfig's own check names the field


def test_trials_are_the_grid_times_the_seeds():
    configs = trials(tiny(), {"lr": [1e-4, 3e-4]}, 2)
    assert list(configs) == [
        "lr-0.0001_seed-0", "lr-0.0001_seed-1", "lr-0.0003_seed-0", "lr-0.0003_seed-1",
    ]  # fmt: skip
    assert [(c.lr, c.seed) for c in configs.values()] == [
        (1e-4, 0), (1e-4, 1), (3e-4, 0), (3e-4, 1),
    ]  # fmt: skip


def test_a_two_trial_sweep_on_local_ray_writes_both_runs_and_the_summary(tmp_path):
    pytest.importorskip("ray", reason="the ray extra (scripts/test.sh installs it)")
    from deckland.training.sweep import run_sweep

    base = tiny(steps=200, eval_every=100, eval_episodes=2, checkpoint_every=100)
    rows = run_sweep(base, {"lr": [1e-4, 3e-4]}, 1, tmp_path / "sweep")
    assert [r["trial"] for r in rows] == ["lr-0.0001_seed-0", "lr-0.0003_seed-0"]
    for r in rows:
        run = tmp_path / "sweep" / r["trial"]
        assert (run / "config.json").is_file() and (run / "checkpoint.pt").is_file()
        assert json.loads((run / "config.json").read_text())["lr"] == r["lr"]
        assert r["evaluations"] >= 1 and r["error"] is None
    summary = json.loads((tmp_path / "sweep" / "summary.json").read_text())
    assert summary == rows
    assert "| trial | lr | seed |" in (tmp_path / "sweep" / "summary.md").read_text()
    with pytest.raises(ValueError, match="already holds trial"):
        run_sweep(base, {"lr": [1e-4]}, 1, tmp_path / "sweep")


def test_without_ray_a_sweep_says_how_to_install_it_and_leaves_nothing(tmp_path, monkeypatch):
    from deckland.training.sweep import run_sweep

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(ValueError, match=r"--ray needs Ray, which is not installed: pip install"):
        run_sweep(tiny(), {"lr": [1e-4]}, 1, tmp_path / "sweep")
    assert not (tmp_path / "sweep").exists()
