"""The classic landing loop: full landings on a static and a rolling pad, unknown scenarios."""

import pytest

from deckland.classic.scenario import FlightConfig, fly


def test_unknown_scenario():
    with pytest.raises(ValueError, match="usv-roll-pitch"):
        FlightConfig(scenario="aircraft-carrier")


@pytest.mark.parametrize("scenario", ["static", "usv-roll-pitch"])
def test_full_landing(scenario):
    result, log = fly(FlightConfig(scenario=scenario, max_seconds=90), seed=1)
    assert result.landed, result
    assert result.touchdown_error < 0.3
    assert "bottom" in log.camera and log.camera[0] == "front"
    assert log.phase[-1] == "touchdown"
