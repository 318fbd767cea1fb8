"""``deckland fly``: its progress bar counts every landing, and its output folder and
counts are checked before the first flight."""

import json

import pytest

from deckland.studies import flights
from deckland.studies.flights import run_flights


@pytest.mark.parametrize("workers", [1, 2])
def test_the_progress_bar_counts_every_landing_of_a_scenario(tmp_path, capsys, workers):
    table = run_flights(["static"], 3, tmp_path, workers=workers, video=False)
    assert table["static"]["runs"] == 3
    bar = capsys.readouterr().err
    assert "fly static: 100%" in bar and "| 3/3 [" in bar, bar
    metrics = json.loads((tmp_path / "static" / "metrics.json").read_text())
    assert [run["seed"] for run in metrics["runs"]] == [0, 1, 2]


def test_fly_checks_its_output_folder_and_counts_before_flying(tmp_path, monkeypatch):
    monkeypatch.setattr(flights, "fly", lambda *args, **kwargs: pytest.fail("a flight started"))
    taken = tmp_path / "taken"
    taken.write_text("a file")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        run_flights(["static"], 1, taken)
    with pytest.raises(ValueError, match="cannot be made"):
        run_flights(["static"], 1, taken / "fly")
    with pytest.raises(ValueError, match="--seeds must be >= 1, got 0"):
        run_flights(["static"], 0, tmp_path)
    with pytest.raises(ValueError, match="--workers must be >= 1, got 0"):
        run_flights(["static"], 2, tmp_path, workers=0)


def test_each_scenario_says_the_codec_of_its_video(tmp_path, monkeypatch):
    from deckland.viz import video

    monkeypatch.setattr(video, "h264_encoder", lambda: None)
    table = run_flights(["static"], 1, tmp_path, workers=1, progress=False)
    assert table["static"]["video_codec"] == "mp4v"
    assert (tmp_path / "static" / "flight.mp4").stat().st_size > 1000


def test_the_table_says_why_the_flights_that_did_not_land_missed():
    from deckland.classic.scenario import FlightResult
    from deckland.studies.flights import flights_table, summarise_flights

    def flight(outcome, landed, impact):
        return FlightResult("static", 0, landed, 0.1, 20.0, 3.0, 1.0, outcome, impact, 0.0)

    results = [flight("landed", True, 0.5), flight("too hard", False, 1.5)]
    results.append(flight("timeout", False, None))
    summary = summarise_flights(results)
    # The impact speed is over every touchdown, the hard one included.
    assert summary["mean_impact_speed"] == pytest.approx(1.0)
    row = flights_table({"static": {**summary, "thesis_landing_time_s": 37.0}}).splitlines()[-1]
    assert row.startswith("| static | 1/3 |") and row.endswith("| 1.00 | 1 timeout, 1 too hard |")
