"""Randomised grounds: each is a pure function of its name, validation grounds are never
drawn in training, the width pulls the spread in, and the sets resolve by name."""

import numpy as np
import pytest

from deckland.sim import grounds
from deckland.sim.grounds import (
    UNSEEN_FAMILY,
    VALIDATION_INDICES,
    draw_ground,
    is_validation_ground,
    render_ground,
    wide_ground,
)
from deckland.sim.textures import LAND_FAMILIES, TEST_INDICES, TRAIN_INDICES, texture_names


def test_a_ground_is_the_same_picture_each_time_it_is_made():
    for name in ("wide-7", "wide-1000003", "wide-unseen-2", "wide40-7"):
        first = render_ground(draw_ground(name))
        again = render_ground(draw_ground(name))
        assert np.array_equal(first, again), name
    assert not np.array_equal(render_ground(draw_ground("wide-7")), wide_ground("wide-8").image)


def test_validation_grounds_never_appear_in_training():
    training = texture_names("wide-train")
    validation = texture_names("wide-validation") + texture_names("wide-unseen")
    assert not set(training) & set(validation)
    assert not any(is_validation_ground(n) for n in training)
    assert all(is_validation_ground(n) for n in validation)
    # What they are made of: training from the families' training indices alone;
    # validation from held-out indices, or the family no training ground holds.
    for name in training:
        for layer in draw_ground(name).layers:
            assert layer.family in LAND_FAMILIES and layer.index in TRAIN_INDICES, name
    for name in texture_names("wide-validation"):
        for layer in draw_ground(name).layers:
            assert layer.family in LAND_FAMILIES and layer.index in VALIDATION_INDICES, name
    for name in texture_names("wide-unseen"):
        assert {layer.family for layer in draw_ground(name).layers} == {UNSEEN_FAMILY}
    # The benchmark's test grounds are in neither.
    assert not set(TEST_INDICES) & (set(TRAIN_INDICES) | set(VALIDATION_INDICES))


def test_the_training_grounds_span_the_whole_width():
    draws = [draw_ground(f"wide-{k}") for k in range(1, 401)]
    layouts = {d.layout for d in draws}
    assert layouts == {"single", "blend", "mosaic"}
    scales = [layer.scale for d in draws for layer in d.layers]
    assert min(scales) < 0.4 and max(scales) > 2.5
    assert np.mean([d.shadows > 0 for d in draws]) > 0.4
    assert np.mean([d.lookalikes > 0 for d in draws]) > 0.6
    assert {layer.family for d in draws for layer in d.layers} == set(LAND_FAMILIES)


def test_width_zero_is_a_plain_family_tile_and_a_narrower_ground_the_same_one():
    plain = draw_ground("wide0-11")
    assert plain.layout == "single" and plain.lines == plain.shadows == plain.lookalikes == 0
    (layer,) = plain.layers
    assert layer.scale == 1.0 and layer.angle == 0.0 and layer.hue == 0.0
    full, half = draw_ground("wide-11"), draw_ground("wide50-11")
    assert [(x.family, x.index) for x in half.layers] == [
        (x.family, x.index) for x in full.layers[: len(half.layers)]
    ]
    assert abs(np.log(half.layers[0].scale)) == pytest.approx(abs(np.log(full.layers[0].scale)) / 2)


def test_a_ground_covers_its_side_at_its_texel_size():
    texture = wide_ground("wide-3")
    assert texture.image.shape == (grounds.GROUND_PIXELS, grounds.GROUND_PIXELS, 3)
    assert texture.metres_per_texel * grounds.GROUND_PIXELS == pytest.approx(grounds.GROUND_METRES)


@pytest.mark.parametrize(
    "spec, problem",
    [
        ("wide50-validation", "validation grounds have one width"),
        ("wide101-train", "the width is 0-100 %"),
        ("wide-0", "the ground number >= 1"),
    ],
)
def test_a_wide_name_out_of_range_is_refused_with_the_rule(spec, problem):
    with pytest.raises(ValueError, match=problem):
        texture_names(spec)
