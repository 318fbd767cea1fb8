"""The benchmark report: the thesis's tables beside ours, per-test tables with intervals,
per-texture tables and charts."""

import json

import pytest

from deckland.bench.report import write_report
from deckland.bench.runner import run_bench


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


def test_a_landing_suite_gets_a_touchdown_table(tmp_path):
    results = run_bench(["random"], ["landing"], episodes=2, progress=False)
    assert all(r["touchdowns"] >= 1 for r in results)  # random lands (off the pad) quickly
    text = write_report(results, 2, tmp_path).read_text()
    assert "### landing: touchdowns" in text
    assert "| static pad | random |" in text


def test_per_texture_table_says_how_few_episodes_it_rests_on_not_about_0_each(tmp_path):
    results = run_bench(["random"], ["detection"], episodes=1, workers=1, progress=False)
    text = write_report(results, 1, tmp_path).read_text()
    assert "about 0 episodes" not in text
    assert "1 episode over 21 grounds: fewer than one each" in text
    results = run_bench(["random"], ["detection"], episodes=42, workers=1, progress=False)
    assert (
        "42 episodes over 21 grounds, about 2 each"
        in write_report(results, 42, tmp_path).read_text()
    )


def test_report_checks_its_folder_first(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("a file")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        write_report([], 1, taken)
