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


def test_a_flight_reports_its_touchdown_and_flies_a_sea_state():
    result, _ = fly(FlightConfig(scenario="static", max_seconds=60.0), seed=0)
    assert result.landed and result.impact_speed is not None
    # The thesis's algorithm cuts the motors 0.75 m above the marker: a free fall of about
    # 0.6 m, far harder than Landing-v0's 1.0 m/s limit (the docs say so).
    assert result.impact_speed > 2.0 and result.touchdown_tilt == 0.0
    sea, _ = fly(FlightConfig(scenario="usv-sea-state-2", max_seconds=60.0), seed=0)
    assert sea.outcome in ("landed", "missed the deck", "timeout", "never saw the marker")
