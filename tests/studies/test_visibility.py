"""The pad-visibility study: contrast against each ground, and a matched filter that finds the
pad where its contrast is lost."""

import pytest

from deckland.cli import main
from deckland.studies.visibility import (
    LOW_VISIBILITY,
    pad_findability,
    pad_pixels_across,
    pad_visibility,
)


def test_pad_visibility_separates_a_visible_pad_from_a_hidden_one(capsys):
    """The pad stands out over dark asphalt and vanishes into bright sand of its own mean
    brightness; the figure follows the pad's contrast, not the ground alone."""
    assert pad_visibility("asphalt-12") > 5 * LOW_VISIBILITY
    assert pad_visibility("sand-12") < LOW_VISIBILITY
    # From 10 m the pad spans twice the pixels: sand-12 is no longer hopeless.
    assert pad_visibility("sand-12", altitude=10.0) > pad_visibility("sand-12")
    assert 3.5 < pad_pixels_across(20.0, 81.0, 84) < 3.8
    assert main(["pad-visibility", "--textures", "sand-12"]) == 0
    assert "hardly stands out" in capsys.readouterr().out
    with pytest.raises(ValueError, match="unknown texture"):
        pad_visibility("nonsense-3")


def test_a_matched_filter_finds_the_pad_where_its_contrast_is_lost_but_not_everywhere():
    """sand-12 hides the pad's mean brightness, not its ring-and-cross pattern: a filter
    that knows that pattern finds it in most single frames. Over pavement-9's paving
    pattern it does not, so the figure is not a foregone 1.0."""
    assert pad_findability("sand-12", template_views=30, views=40) > 0.8
    assert pad_findability("pavement-9", template_views=30, views=40) < 0.3
