"""The commands a user runs: smoke tests of each, and their shared options."""

import json
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import cv2
import pytest
from PIL import Image

from deckland.cli import build_parser, main

from .helpers import NO_TORCH

COMMANDS = (
    "render",
    "episode",
    "fly",
    "train",
    "eval",
    "marker-study",
    "pad-visibility",
    "bench",
    "play",
    "demo",
    "register-model",
    "bench-models",
    "bench-speed",
    "sea-states",
    "ring-thresholds",
)


def test_render_writes_views_and_contact_sheet(tmp_path):
    assert main(["render", "--out", str(tmp_path)]) == 0
    sheet = cv2.imread(str(tmp_path / "contact_sheet.png"))
    assert sheet is not None and sheet.shape[0] > 500 and sheet.shape[1] > 1000
    views = sorted(p for p in tmp_path.glob("*.png") if p.name != "contact_sheet.png")
    assert len(views) >= 18
    front = [p for p in views if "front" in p.name]
    assert front and cv2.imread(str(front[0])).shape == (360, 640, 3)


def test_episode_writes_a_video(tmp_path, capsys):
    video = tmp_path / "episode.gif"
    code = main(
        [
            "episode",
            "--env",
            "deckland/LandmarkDetection-v0",
            "--agent",
            "random",
            "--video",
            str(video),
            "--seed",
            "3",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    with Image.open(video) as gif:
        # The first view, then at least one frame per macro-step.
        assert gif.n_frames >= summary["steps"] + 1
        assert gif.size[0] > gif.size[1] > 300


def test_episode_mp4(tmp_path):
    video = tmp_path / "episode.mp4"
    assert (
        main(
            [
                "episode",
                "--env",
                "deckland/VerticalDescent-v0",
                "--video",
                str(video),
                "--frame-hz",
                "0",
            ]
        )
        == 0
    )
    capture = cv2.VideoCapture(str(video))
    assert capture.isOpened() and int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) >= 2


def test_unknown_agent_is_an_error(tmp_path, capsys):
    assert main(["episode", "--agent", "genius", "--video", str(tmp_path / "x.gif")]) == 2
    error = capsys.readouterr().err
    assert "genius" in error and "ar-tracker" in error


def test_eval_prints_machine_readable_figures(capsys):
    assert main(["eval", "ar-tracker", "--episodes", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"] == 3 and 0.0 <= result["success_rate"] <= 1.0
    assert sum(1 for _ in result["per_texture"]) >= 1


def test_train_then_eval_a_model_from_the_command_line(tmp_path, capsys):
    pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")
    toml = tmp_path / "tiny.toml"
    toml.write_text(
        "num_envs = 2\nprefill = 8\nbatch_size = 4\neval_every = 1000000\n"
        "checkpoint_every = 16\nreplay_capacities = [50, 50, 200]\n"
    )
    out = tmp_path / "run"
    assert (
        main(
            [
                "train",
                "detection",
                "--out",
                str(out),
                "--steps",
                "16",
                "--config",
                str(toml),
                "--textures",
                "single",
            ]
        )
        == 0
    )
    assert main(["eval", str(out / "model.safetensors"), "--episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.split("model.safetensors\n", 1)[1])
    assert result["episodes"] == 2


def test_fly_writes_plots_metrics_and_video(tmp_path, capsys):
    out = tmp_path / "fly"
    assert main(["fly", "--scenario", "usv-roll", "--seeds", "1", "--out", str(out)]) == 0
    folder = out / "usv-roll"
    for name in ("trajectory.png", "profile.png", "commands.png", "flight.mp4"):
        assert (folder / name).stat().st_size > 1000, name
    summary = (folder / "summary.md").read_text()
    assert "Landed 1 of 1" in summary and "![trajectory](trajectory.png)" in summary
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["summary"]["runs"] == 1 and metrics["runs"][0]["landed"]
    capture = cv2.VideoCapture(str(folder / "flight.mp4"))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) > 10
    assert "usv-roll" in capsys.readouterr().out


def test_fly_rejects_an_unknown_scenario(tmp_path, capsys):
    assert main(["fly", "--scenario", "aircraft-carrier", "--out", str(tmp_path)]) == 2
    assert "usv-roll-pitch" in capsys.readouterr().err


def test_python_m_deckland_help_lists_the_commands():
    done = subprocess.run(
        [sys.executable, "-m", "deckland", "--help"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    for command in COMMANDS:
        assert command in done.stdout, command


def test_world_options_are_shared_by_episode_eval_and_train():
    parser = build_parser()
    world = ["--textures", "grass-1", "--platform", "usv-roll", "--marker", "aruco"]
    for command in (["episode"], ["eval", "random"], ["train", "detection", "--out", "run"]):
        args = parser.parse_args([*command, *world])
        assert (args.textures, args.platform, args.marker) == ("grass-1", "usv-roll", "aruco")


def test_train_takes_the_task_from_the_config_file_or_says_how_to_name_it(
    tmp_path, capsys, monkeypatch
):
    """The task argument may be left to --config's ``task``; with neither, a clear error."""
    pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")
    from deckland.training import loop

    trained = []

    def fake_train(config, out, resume=False, progress=True, force=False):
        trained.append(config)
        return SimpleNamespace(step=0, updates=0, episodes=0)

    monkeypatch.setattr(loop, "train", fake_train)
    tasked = tmp_path / "descent.toml"
    tasked.write_text('task = "descent"\nsteps = 16\n')
    out = str(tmp_path / "run")
    assert main(["train", "--out", out, "--config", str(tasked), "--textures", "single"]) == 0
    assert [(c.task, c.steps, c.textures) for c in trained] == [("descent", 16, "single")]
    # Without --textures the config's own textures stand: the test textures that `eval`
    # defaults to must not leak into training through the shared option.
    assert main(["train", "--out", out, "--config", str(tasked)]) == 0
    assert trained.pop().textures == "train"
    untasked = tmp_path / "untasked.toml"
    untasked.write_text("steps = 16\n")
    capsys.readouterr()
    for config in (["--config", str(untasked)], []):
        assert main(["train", "--out", out, *config]) == 2
        error = capsys.readouterr().err
        assert "name the task" in error and "task = " in error, error
    assert len(trained) == 1


def test_a_command_that_needs_a_missing_extra_says_which_in_one_line():
    script = NO_TORCH + textwrap.dedent(
        """
        from deckland.cli import main

        sys.exit(main(["eval", "detection-multi", "--episodes", "1"]))
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0, done.stderr
    assert "pip install 'deckland[learn]'" in done.stderr


def test_register_model_refuses_bad_notes(tmp_path, capsys):
    assert main(["register-model", "x", str(tmp_path), "--notes", "{not json"]) == 2
    assert "--notes must be a JSON object" in capsys.readouterr().err


def test_bench_runs_resumes_and_starts_over_from_the_command_line(tmp_path, capsys):
    out = str(tmp_path / "bench")
    command = ["bench", "--agents", "random", "--suite", "landing", "--episodes", "1"]
    assert main([*command, "--out", out, "--workers", "1"]) == 0
    assert "report:" in capsys.readouterr().out
    assert main([*command, "--out", out, "--workers", "1"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main([*command, "--out", out, "--workers", "1", "--resume"]) == 0
    assert main([*command, "--out", out, "--workers", "1", "--force"]) == 0
