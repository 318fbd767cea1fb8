"""Smoke tests of the commands a user runs."""

import json

import cv2
from PIL import Image

from deckland.cli import main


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
    import pytest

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
    assert main(["eval", str(out / "model.pt"), "--episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.split("model.pt\n", 1)[1])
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
