"""The deck plate's own look in training (issue 16): a shadow cast across part of it, dust
and scuffs, each drawn per episode, a pure function of its draw, and refused when out of
range."""

import math

import numpy as np
import pytest

from deckland.sim.markers import deck_texture
from deckland.sim.render import ImageEffects

PLATE = deck_texture("mbzirc", 1.48, (1.628, 1.628))


def _halves(image):
    half = image.shape[1] // 2
    return image[:, :half].astype(float).mean(), image[:, half:].astype(float).mean()


def test_a_shadow_darkens_the_plate_beyond_its_edge_only():
    # The shadow lies towards +x (the columns' direction) beyond an edge 0.2 m past centre.
    shadowed = ImageEffects(pad_shadow=0.5, pad_shadow_angle=0.0, pad_shadow_edge=0.2)
    look = shadowed.deck_look(PLATE).image.astype(float)
    plain = PLATE.image.astype(float)
    column_of_edge = int((0.2 + PLATE.size[0] / 2) / PLATE.metres_per_texel)
    near, far = column_of_edge - 20, column_of_edge + 20
    assert np.allclose(look[:, :near], plain[:, :near], atol=0.6)
    assert look[:, far:].mean() == pytest.approx(0.5 * plain[:, far:].mean(), rel=0.02)


def test_wear_lowers_the_markers_contrast_more_the_more_worn():
    spreads = [
        ImageEffects(pad_wear=wear, pad_wear_seed=3).deck_look(PLATE).image.std()
        for wear in (0.0, 0.4, 0.8)
    ]
    assert spreads[0] > spreads[1] > spreads[2]


def test_each_look_is_a_pure_function_of_its_draw_and_a_plain_plate_is_left_alone():
    draw = ImageEffects.random_pad_shading(np.random.default_rng(5))
    first = ImageEffects(**draw).deck_look(PLATE).image
    PLATE._looks.clear()  # drawn again, not taken from the cache
    assert np.array_equal(first, ImageEffects(**draw).deck_look(PLATE).image)
    other = ImageEffects(**{**draw, "pad_wear": 0.5, "pad_wear_seed": draw["pad_wear_seed"] + 1})
    assert not np.array_equal(first, other.deck_look(PLATE).image)
    assert ImageEffects().deck_look(PLATE) is PLATE
    assert ImageEffects(pad_gain=0.5).deck_look(PLATE) is PLATE  # shade alone: no redraw


@pytest.mark.parametrize(
    "bad",
    [{"pad_shadow": 1.0}, {"pad_shadow": -0.1}, {"pad_wear": 1.5}, {"pad_shadow_angle": math.nan}],
)
def test_an_out_of_range_look_is_refused(bad):
    with pytest.raises(ValueError, match="ImageEffects"):
        ImageEffects(**bad)
