from pathlib import Path

import cv2
import numpy as np
import pytest


@pytest.fixture
def flat_texture_folder(tmp_path: Path) -> Path:
    """A folder with one uniform grey photograph (grey 95, the deck plate's mean)."""
    folder = tmp_path / "flat"
    folder.mkdir()
    cv2.imwrite(str(folder / "concrete-flat.png"), np.full((64, 64, 3), 95, np.uint8))
    return folder


@pytest.fixture
def checker_folder(tmp_path: Path) -> Path:
    """About 1 cm checkers: a 10 m tile of 1024 × 1024 one-texel squares."""
    folder = tmp_path / "checkers"
    folder.mkdir()
    y, x = np.mgrid[0:1024, 0:1024]
    image = (((x + y) % 2) * 255).astype(np.uint8)
    cv2.imwrite(str(folder / "checkers-1cm.png"), cv2.cvtColor(image, cv2.COLOR_GRAY2BGR))
    return folder
