"""Randomised grounds: each is a pure function of its name, validation grounds are never
drawn in training, the width pulls the spread in, and the sets resolve by name."""

import dataclasses
import hashlib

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
from deckland.sim.texture_sets import texture_names
from deckland.sim.textures import LAND_FAMILIES, TRAIN_INDICES, WATER_VALIDATION_INDICES

DRAWS_DIGEST = "d58d691cd28c2093"
SEA_DRAWS_DIGEST = "71ed7a0a2ac18815"


def test_a_ground_is_the_same_picture_each_time_it_is_made():
    for name in ("wide-7", "wide-1000003", "wide-unseen-2", "wide40-7", "wide-sea-4"):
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
    # The benchmark's test and cluttered grounds are in neither.
    assert not grounds.BENCHMARK_INDICES & (set(TRAIN_INDICES) | set(VALIDATION_INDICES))


def test_sea_grounds_are_water_from_their_own_split_only():
    training = texture_names("wide-sea-train")
    validation = texture_names("wide-sea-validation")
    assert not set(training) & set(validation)
    assert not any(is_validation_ground(n) for n in training)
    assert all(is_validation_ground(n) for n in validation)
    for name in training[:300]:
        for layer in draw_ground(name).layers:
            assert layer.family == "water" and layer.index in TRAIN_INDICES, name
    for name in validation:
        for layer in draw_ground(name).layers:
            assert layer.family == "water" and layer.index in WATER_VALIDATION_INDICES, name
    # Rendered as water (drifting, glinting), unlike a land ground.
    assert wide_ground("wide-sea-3").water and not wide_ground("wide-3").water
    draws = [draw_ground(f"wide-sea-{k}") for k in range(1, 301)]
    assert {d.layout for d in draws} == {"single", "blend"}
    assert np.mean([d.shadows > 0 for d in draws]) > 0.4
    assert all(d.lines == d.lookalikes == 0 and not d.kerbs for d in draws)
    scales = [layer.scale for d in draws for layer in d.layers]
    assert min(scales) < 0.4 and max(scales) > 2.5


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
    assert layer.lattice == (3, 0) and layer.scale == 1.0 and layer.angle == 0.0
    assert layer.hue == 0.0 and layer.gamma == 1.0
    for k in range(1, 60):
        full, half = draw_ground(f"wide-{k}"), draw_ground(f"wide50-{k}")
        assert [(x.family, x.index) for x in half.layers] == [
            (x.family, x.index) for x in full.layers[: len(half.layers)]
        ]
        # Each feature's items come from streams of (seed, feature, item): the narrower
        # ground's are the first of the wider one's, where they were.
        assert half.seed == full.seed
        assert half.lines <= full.lines and half.shadows <= full.shadows
        assert half.lookalikes <= full.lookalikes
        assert abs(np.log(half.layers[0].scale)) <= abs(np.log(full.layers[0].scale)) + 0.35


def test_a_ground_repeats_without_a_seam():
    # The pad sits where the ground's corners meet: a seam there would point at it.
    for name in ("wide-2", "wide-6", "wide-1000002", "wide-unseen-1", "wide-sea-2"):
        image = wide_ground(name).image.astype(np.float32)
        across_edge = np.abs(image[0] - image[-1]).mean()
        inside = np.median([np.abs(image[i] - image[i + 1]).mean() for i in range(0, 1000, 37)])
        assert across_edge < 2.5 * inside + 2, (name, across_edge, inside)
        across_edge = np.abs(image[:, 0] - image[:, -1]).mean()
        inside = np.median(
            [np.abs(image[:, i] - image[:, i + 1]).mean() for i in range(0, 1000, 37)]
        )
        assert across_edge < 2.5 * inside + 2, (name, across_edge, inside)


def test_the_draws_are_those_runs_were_trained_on():
    # Runs and checkpoints store ground names; a change to how a name is drawn would
    # silently give an old run other grounds. Change this digest only with a new split.
    names = ("wide-1", "wide-777", "wide-1000005", "wide-unseen-9")
    assert _digest([draw_ground(n) for n in names]) == DRAWS_DIGEST
    sea = ("wide-sea-1", "wide-sea-777", "wide-sea-1000005", "wide40-sea-9")
    assert _digest([draw_ground(n) for n in sea]) == SEA_DRAWS_DIGEST


def _digest(draws) -> str:
    """The draws' fields, floats to 9 digits (a last-bit difference in a libm is no change)."""

    def flat(value):
        if dataclasses.is_dataclass(value):
            return [flat(v) for v in dataclasses.astuple(value)]
        if isinstance(value, (tuple, list)):
            return [flat(v) for v in value]
        return f"{value:.9g}" if isinstance(value, float) else str(value)

    return hashlib.sha256(repr(flat(draws)).encode()).hexdigest()[:16]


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
        ("wide50-1000001", "validation grounds have one width"),
        ("wide-sea-unseen", "sea grounds have no unseen family"),
        ("wide50-sea-validation", "validation grounds have one width; use wide-sea-validation"),
    ],
)
def test_a_wide_name_out_of_range_is_refused_with_the_rule(spec, problem):
    with pytest.raises(ValueError, match=problem):
        texture_names(spec)
