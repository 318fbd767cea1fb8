"""``deckland render``: its output folder is checked before the first view is rendered."""

import pytest

from deckland.studies import gallery
from deckland.studies.gallery import View, render_gallery


def test_render_checks_its_output_folder_before_rendering(tmp_path, monkeypatch):
    monkeypatch.setattr(gallery, "render_view", lambda *a: pytest.fail("a view was rendered"))
    taken = tmp_path / "taken.png"
    taken.write_bytes(b"a file")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        render_gallery(taken)
    with pytest.raises(ValueError, match="cannot be made"):
        render_gallery(taken / "render")


def test_render_writes_whole_pngs(tmp_path, monkeypatch):
    import cv2

    monkeypatch.setattr(gallery, "WIDE_SHEET_ROWS", (("training", ["wide0-1", "wide-2"]),))
    sheet = render_gallery(tmp_path, [View("grass from 10 m", "grass-11", (0.5, 0.2, 10.0))])
    assert cv2.imread(str(sheet)) is not None
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [
        "00_grass_from_10_m.png",
        "contact_sheet.png",
        "textures.png",
        "wide_grounds.png",
    ]
