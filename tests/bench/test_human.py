"""The human pilot: scripted key presses give a session the bench can use, and the terminal
image draws two pixel rows per line."""

import json

import numpy as np

from deckland.bench.human import load_sessions, play, terminal_image
from deckland.bench.runner import run_bench


def test_play_with_scripted_keys_saves_a_session_the_bench_can_use(tmp_path):
    keys = "w" * 25 + "x"  # 20 moves truncate episode 1; episode 2 ends on the trigger
    path = play("detection", "uniform textures", episodes=2, out=tmp_path, keys=keys, show=False)
    session = json.loads(path.read_text())
    assert session["agent"] == "human" and len(session["episodes"]) == 2
    assert session["episodes"][0]["steps"] == 20 and not session["episodes"][0]["off_target"]
    assert session["episodes"][1]["steps"] == 6
    [merged] = load_sessions(tmp_path)
    assert merged["episodes"] == 2 and merged["test"] == "uniform textures"
    results = run_bench(["human"], ["detection"], episodes=1, human=tmp_path, progress=False)
    assert [r["agent"] for r in results] == ["human"]


def test_terminal_image_draws_two_pixel_rows_per_line():
    text = terminal_image(np.arange(84 * 84, dtype=np.uint8).reshape(84, 84))
    assert text.count("\n") == 41 and text.count("▀") == 84 * 42
