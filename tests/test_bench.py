"""The benchmark protocol, its report, the human pilot and the demo."""

import json

import pytest

from deckland.bench.evaluate import wilson_interval
from deckland.bench.play import load_sessions, play, terminal_image
from deckland.bench.report import write_report
from deckland.bench.suite import SUITES, run_bench


def test_every_agent_meets_the_same_cases_and_reruns_give_the_same_numbers():
    first = run_bench(["random", "expert"], ["detection"], episodes=3, workers=1, progress=False)
    again = run_bench(["random", "expert"], ["detection"], episodes=3, workers=1, progress=False)
    assert first == again
    by_agent = {}
    for r in first:
        by_agent.setdefault(r["agent"], {})[r["test"]] = r
    assert set(by_agent["random"]) == {t.name for t in SUITES["detection"]}
    for test, r in by_agent["random"].items():
        # The same seeds give the same textures (and start poses) to both agents.
        assert r["per_texture"].keys() == by_agent["expert"][test]["per_texture"].keys()
    # The privileged expert solves every case; random triggering does not.
    assert all(r["success_rate"] == 1.0 for r in by_agent["expert"].values())
    assert by_agent["random"]["uniform textures"]["success_rate"] < 1.0


def test_unknown_suite_or_agent_is_refused():
    with pytest.raises(ValueError, match="unknown suite"):
        run_bench(["random"], ["detections"], episodes=1, progress=False)
    with pytest.raises(ValueError, match="unknown agent"):
        run_bench(["randum"], ["detection"], episodes=1, progress=False)


def test_report_has_the_thesis_tables_per_test_tables_and_charts(tmp_path):
    suites = ["detection", "descent", "floating-detection", "floating-descent"]
    results = run_bench(["random", "ar-tracker"], suites, episodes=1, progress=False)
    path = write_report(results, 1, tmp_path)
    text = path.read_text()
    for table in ("Table 5.2", "Table 5.3", "Table 5.5", "Table 5.6"):
        assert table in text
    for suite in suites:
        assert f"## {suite}: per test" in text
        assert (tmp_path / f"{suite}.png").stat().st_size > 1000
    # The thesis's figures beside ours: AR-tracker 0.92 overall (table 5.2), 0.95 on
    # uniform textures, 0.00 with the corrupted marker.
    assert "| ar-tracker |" in text and "| 0.92 |" in text
    assert "(0.95)" in text and "(0.00)" in text
    # Where agents fail: the 21 land test textures get a per-texture table (one episode
    # ran, on sand-12 by the protocol's seed; the others have no figure).
    assert "### detection, uniform textures: per texture" in text
    assert "| sand-13 | – | – |" in text
    # Each per-test figure carries its 95 % interval (1 episode: [0.00–0.79] on a miss).
    assert "[0.00–0.79]" in text
    assert json.loads((tmp_path / "results.json").read_text()) == results


def test_wilson_interval_matches_hand_computed_values():
    # 83 of 100: centre (0.83 + 1.96²/200) / (1 + 1.96²/100) = 0.8178, half-width 0.0733.
    low, high = wilson_interval(83, 100)
    assert low == pytest.approx(0.7445, abs=5e-4) and high == pytest.approx(0.8911, abs=5e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert 0.0 < wilson_interval(10, 10)[0] < 1.0  # never empty at the edges
    with pytest.raises(ValueError, match="successes <= trials"):
        wilson_interval(5, 4)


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
    import numpy as np

    text = terminal_image(np.arange(84 * 84, dtype=np.uint8).reshape(84, 84))
    assert text.count("\n") == 41 and text.count("▀") == 84 * 42


def test_demo_runs_end_to_end_on_a_tiny_budget(tmp_path):
    from deckland.bench.demo import demo

    path = demo(tmp_path, episodes=1, classic_flights=1, progress=False)
    text = path.read_text()
    assert "hierarchy" in text and "classic" in text
    for name in ("hierarchy.mp4", "hierarchy_trajectory.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "classic" / "usv-roll-pitch" / "flight.mp4").is_file()
    result = json.loads((tmp_path / "demo.json").read_text())
    assert result["hierarchy"]["episodes"] == 1 and result["classic"]["runs"] == 1


def test_pad_visibility_separates_a_visible_pad_from_a_hidden_one(capsys):
    """The pad stands out over dark asphalt and vanishes into bright sand of its own mean
    brightness; the figure follows the pad's contrast, not the ground alone."""
    from deckland.bench.visibility import LOW_VISIBILITY, pad_pixels_across, pad_visibility
    from deckland.cli import main

    assert pad_visibility("asphalt-12") > 5 * LOW_VISIBILITY
    assert pad_visibility("sand-12") < LOW_VISIBILITY
    # From 10 m the pad spans twice the pixels: sand-12 is no longer hopeless.
    assert pad_visibility("sand-12", altitude=10.0) > pad_visibility("sand-12")
    assert 3.5 < pad_pixels_across(20.0, 81.0, 84) < 3.8
    assert main(["pad-visibility", "--textures", "sand-12"]) == 0
    assert "hardly stands out" in capsys.readouterr().out
    with pytest.raises(ValueError, match="unknown texture"):
        pad_visibility("nonsense-3")


def test_a_matched_filter_finds_the_pad_where_its_contrast_is_lost_but_not_everywhere():
    """sand-12 hides the pad's mean brightness, not its ring-and-cross pattern: a filter
    that knows that pattern finds it in most single frames. Over pavement-9's paving
    pattern it does not, so the figure is not a foregone 1.0."""
    from deckland.bench.visibility import pad_findability

    assert pad_findability("sand-12", template_views=30, views=40) > 0.8
    assert pad_findability("pavement-9", template_views=30, views=40) < 0.3
