"""Projective geometry of the renderer, checked against the pinhole model."""

import math

import numpy as np
import pytest

from deckland.sim.geometry import euler_to_matrix
from deckland.sim.markers import PAD_SIZE, mbzirc_pad

from ..helpers import one_drone_world

BACKGROUND = 95.0  # the flat texture and the deck plate's mean grey


def _world(texture_folder, platform="static"):
    return one_drone_world(texture_folder, platform=platform)


def _place(world, position, rpy=(0.0, 0.0, 0.0)):
    world.vehicles.state[0, 0:3] = position
    world.vehicles.state[0, 6:9] = rpy
    return world.image(0).astype(np.float64)


def _pad_weight_fraction():
    art = mbzirc_pad(512).astype(np.float64)
    return (art.mean() - BACKGROUND) / (255.0 - BACKGROUND)


def _pad_width_and_centre(image):
    """Width from the pad's total (filtered) excess brightness, centre from its centroid."""
    excess = (image - BACKGROUND) / (255.0 - BACKGROUND)
    width = math.sqrt(excess.sum() / _pad_weight_fraction())
    weight = np.abs(excess)
    ys, xs = np.mgrid[0 : image.shape[0], 0 : image.shape[1]]
    centre = (float((weight * xs).sum() / weight.sum()), float((weight * ys).sum() / weight.sum()))
    return width, centre


@pytest.mark.parametrize("height", [20.0, 10.0, 5.0])
def test_pad_width_and_centre_from_above(flat_texture_folder, height):
    world = _world(flat_texture_folder)
    pad_z = world.pad_pose()[0][0, 2]
    image = _place(world, (0.0, 0.0, pad_z + height))
    width, (cx, cy) = _pad_width_and_centre(image)
    fov = math.radians(81.0)
    expected = 84 * PAD_SIZE / (2 * height * math.tan(fov / 2))
    assert abs(width - expected) <= 1.0, (width, expected)
    assert abs(cx - 41.5) < 0.5 and abs(cy - 41.5) < 0.5


def test_yaw_quarter_turn_rotates_image(tmp_path):
    import cv2

    folder = tmp_path / "pattern"
    folder.mkdir()
    rng = np.random.default_rng(0)
    pattern = cv2.resize(
        rng.integers(0, 255, (16, 16), dtype=np.uint8), (512, 512), interpolation=cv2.INTER_CUBIC
    )
    cv2.imwrite(str(folder / "pattern-1.png"), cv2.cvtColor(pattern, cv2.COLOR_GRAY2BGR))
    world = _world(folder)
    level = _place(world, (0.0, 0.0, 6.0), (0.0, 0.0, 0.0))
    turned = _place(world, (0.0, 0.0, 6.0), (0.0, 0.0, math.pi / 2))
    # Yawing left by 90°: what was ahead (image top) is now on the right, clockwise.
    clockwise = np.rot90(level, -1)
    assert np.abs(turned - clockwise).mean() < 2.0
    assert np.abs(turned - np.rot90(level, 1)).mean() > 10.0


@pytest.mark.parametrize("pitch", [0.1, 0.2, -0.15])
def test_pitch_shifts_pad_by_f_tan_theta(flat_texture_folder, pitch):
    world = _world(flat_texture_folder)
    pad_z = world.pad_pose()[0][0, 2]
    _, (_, cy0) = _pad_width_and_centre(_place(world, (0.0, 0.0, pad_z + 10.0)))
    _, (_, cy) = _pad_width_and_centre(_place(world, (0.0, 0.0, pad_z + 10.0), (0.0, pitch, 0.0)))
    f = world.cameras["bottom"].fx
    # Nose down (positive pitch) points the camera backwards: the pad moves up the image.
    assert abs((cy0 - cy) - f * math.tan(pitch)) <= 1.0


def _projected_pad(world):
    """Pixel corners of the pad by direct projection of its 3-D corners."""
    pad, rotation = world.pad_pose()
    half = PAD_SIZE / 2
    local = np.array([[half, half, 0], [half, -half, 0], [-half, -half, 0], [-half, half, 0]])
    corners = pad[0] + local @ rotation[0].T
    centre, cam_rotation = world.camera_pose(0)
    cam = (corners - centre) @ cam_rotation
    pix = cam @ world.cameras["bottom"].intrinsics().T
    return pix[:, :2] / pix[:, 2:3], pad[0]


def _polygon_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))


def _set_roll(world, amplitude_deg, t=1.25):
    """Give the vessel a roll of ``amplitude_deg`` at its peak at time ``t``."""
    world.platform.components["roll"] = [(math.radians(amplitude_deg), 0.2)]
    world.platform.phases["roll"] = np.array([[math.pi / 2 - 2 * math.pi * 0.2 * t]])
    world.time[0] = t
    world._pad_cache = None


@pytest.mark.parametrize("roll_deg", [5.0, 20.0])
def test_rolling_deck_moves_and_foreshortens_pad(flat_texture_folder, roll_deg):
    world = _world(flat_texture_folder, platform="usv-roll")
    world.vehicles.state[0, 0:3] = (0.0, 0.0, 4.0)
    _set_roll(world, 0.0)
    level_corners, _ = _projected_pad(world)
    _set_roll(world, roll_deg)
    _, rotation = world.pad_pose()
    assert (
        abs(abs(math.atan2(rotation[0, 2, 1], rotation[0, 2, 2])) - math.radians(roll_deg)) < 1e-9
    )
    corners, pad = _projected_pad(world)
    # Rocking about the centre of gravity (0.5 m below the deck) sways the pad sideways.
    lever = world.platform.shape.deck_height + world.platform.cg_depth
    assert abs(math.hypot(pad[0], pad[1]) - lever * math.sin(math.radians(roll_deg))) < 1e-9
    image = _place(world, (0.0, 0.0, 4.0))
    width, (cx, cy) = _pad_width_and_centre(image)
    # The rendered pad sits where, and is as large as, the pinhole projection says...
    predicted_centre = corners.mean(axis=0)
    assert abs(cx - predicted_centre[0]) < 0.6 and abs(cy - predicted_centre[1]) < 0.6
    assert abs(width**2 - _polygon_area(corners)) / _polygon_area(corners) < 0.05
    if roll_deg >= 20:
        # ...which for a strong roll is visibly displaced and foreshortened.
        assert np.abs(predicted_centre - level_corners.mean(0)).max() > 1.0
        assert _polygon_area(corners) < 0.97 * _polygon_area(level_corners)


def test_checkers_1cm_from_20m_render_uniform_grey(checker_folder):
    world = _world(checker_folder)
    image = _place(world, (30.0, 30.0, 20.0))  # far from the pad: only checkers in view
    assert abs(image.mean() - 127.5) < 8
    assert image.std() < 3.0, "1 cm checkers alias into a moiré pattern"


def test_euler_matrix_is_rotation():
    r = euler_to_matrix(np.array([0.3, -0.2, 1.1]))
    assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
