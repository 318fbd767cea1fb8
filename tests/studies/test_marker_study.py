"""``deckland marker-study``: a progress bar through its minutes of work, and its output
folder checked before it starts."""

import json

import pytest

from deckland.studies import marker_study as study
from deckland.studies.marker_study import marker_study, marker_study_report


def test_the_study_shows_progress_with_its_rate_and_time_left(capsys):
    result = marker_study(sizes_cm=(31,), step=1.0)
    assert list(result) == [31] and result[31] > 0
    bar = capsys.readouterr().err
    # 14 distances (1 m to 14 m) of one marker; tqdm shows the rate and the time left.
    assert "marker-study: 100%" in bar and "| 14/14 [" in bar and "view/s]" in bar, bar
    assert "<" in bar.rsplit("[", 1)[1]  # elapsed<remaining


def test_the_report_is_written_and_its_folder_checked_before_the_study(tmp_path, monkeypatch):
    result = marker_study_report(tmp_path, sizes_cm=(31,), step=1.0, progress=False)
    assert json.loads((tmp_path / "marker_study.json").read_text()) == {"31": result[31]}
    assert "| 31 |" in (tmp_path / "marker_study.md").read_text()
    assert (tmp_path / "marker_study.png").stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "marker_study.json",
        "marker_study.md",
        "marker_study.png",
    ]
    monkeypatch.setattr(study, "largest_distance", lambda *a: pytest.fail("the study started"))
    taken = tmp_path / "marker_study.md"
    with pytest.raises(ValueError, match="is a file, not a folder"):
        marker_study_report(taken)
    with pytest.raises(ValueError, match="cannot be made"):
        marker_study_report(taken / "study")
