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
