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


def test_with_the_real_camera_tier_the_facing_study_is_within_30_percent_of_the_thesis():
    # Coarse (0.15 m) and two sizes of the ten; the calibration used 0.05 m and all ten.
    result = marker_study(sizes_cm=(10, 31), step=0.15, progress=False, tier="real",
                          view="facing")  # fmt: skip
    for size, distance in result.items():
        thesis = study.THESIS_TABLE_4_1[size]
        assert 0.7 * thesis <= distance <= 1.3 * thesis, (size, distance, thesis)
    # Clean frames see the same marker much further (the tier is what brings it in).
    clean = marker_study(sizes_cm=(10,), step=0.5, progress=False, view="facing")
    assert clean[10] > 2 * result[10]


def test_the_tier_and_the_view_are_checked_before_the_study(tmp_path, monkeypatch):
    monkeypatch.setattr(study, "largest_distance", lambda *a, **k: pytest.fail("started"))
    with pytest.raises(ValueError, match="camera_tier must be one of off, real"):
        marker_study_report(tmp_path, tier="dslr")
    with pytest.raises(ValueError, match="view must be one of flat, facing"):
        marker_study_report(tmp_path, view="upright")
    with pytest.raises(ValueError, match="frames must be >= 1"):
        marker_study(frames=0, tier="real")
    assert list(tmp_path.iterdir()) == []
