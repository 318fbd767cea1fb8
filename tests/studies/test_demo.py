"""The landing demo runs end to end on a tiny budget: report, videos, trajectory plot."""

import json

import pytest


def test_demo_runs_end_to_end_on_a_tiny_budget(tmp_path):
    pytest.importorskip("torch", reason="the demo flies the shipped models")
    from deckland.studies.demo import demo

    path = demo(tmp_path, episodes=1, classic_flights=1, progress=False)
    text = path.read_text()
    assert "hierarchy" in text and "classic" in text
    for name in ("hierarchy.mp4", "hierarchy_trajectory.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "classic" / "usv-roll-pitch" / "flight.mp4").is_file()
    result = json.loads((tmp_path / "demo.json").read_text())
    assert result["hierarchy"]["episodes"] == 1 and result["classic"]["runs"] == 1
