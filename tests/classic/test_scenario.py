"""The classic landing loop: full landings on a static and a rolling pad, unknown scenarios."""

import numpy as np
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
    # From 0.75 m above the marker the power is reduced progressively (thesis ch. 4): a
    # steady 0.5 m/s descent, inside Landing-v0's 1.0 m/s limit (a motor cut would fall
    # at about 3.5 m/s).
    assert 0.3 < result.impact_speed < 0.7 and result.touchdown_tilt == 0.0
    # A sea-state scenario flies over a deck that heaves and rolls (8 s are enough to see
    # it; the sea flights' outcomes are the classic-sea figure's).
    sea, log = fly(FlightConfig(scenario="usv-sea-state-2", max_seconds=8.0), seed=0)
    pad = np.array(log.pad)
    assert sea.scenario == "usv-sea-state-2" and len(pad) > 20
    assert np.ptp(pad[:, 2]) > 0.05 and np.ptp(pad[:, 3]) > 0.01  # heave and roll


def test_a_touchdown_faster_than_the_limit_is_not_a_landing():
    gentle, _ = fly(FlightConfig(scenario="static", max_seconds=60.0), seed=0)
    strict, _ = fly(FlightConfig(scenario="static", max_seconds=60.0, max_impact_speed=0.3), seed=0)
    assert gentle.landed and gentle.impact_speed > 0.3
    assert not strict.landed and strict.outcome == "too hard"
    assert strict.impact_speed == gentle.impact_speed
    with pytest.raises(ValueError, match="max_impact_speed"):
        FlightConfig(max_impact_speed=-1.0)


def test_offset_starts_put_the_marker_to_the_side_but_in_the_front_cameras_view():
    import math

    from deckland.classic.scenario import start_pose
    from deckland.sim.world import World, WorldConfig

    world = World(1, WorldConfig(platform="static", marker="aruco", camera="ardrone"))
    rng = np.random.default_rng(0)
    world.reset(np.array([0]), rng, np.zeros((1, 3)), np.zeros(1), ["asphalt-12"], [None])
    pad = world.pad_pose(np.array([0]))[0][0]
    front = world.cameras["front"]
    half_view = math.atan(front.width / 2 / front.fx)
    sides = {"aligned": [], "offset": []}
    for start in sides:
        for _ in range(200):
            position, yaw = start_pose(world, rng, start)
            to_pad = pad[:2] - position[:2]
            bearing = math.remainder(math.atan2(to_pad[1], to_pad[0]) - yaw, math.tau)
            assert abs(bearing) < half_view  # the marker can be seen from the start
            sides[start].append(abs(math.sin(bearing)) * np.hypot(*to_pad))
    assert max(sides["aligned"]) < 1.0 < max(sides["offset"])


def test_wind_blows_a_flight_off_its_calm_path_and_a_bad_wind_is_refused():
    _, calm = fly(FlightConfig("static", max_seconds=8.0), seed=3)
    _, windy = fly(FlightConfig("static", max_seconds=8.0, wind=6.0), seed=3)
    _, again = fly(FlightConfig("static", max_seconds=8.0, wind=6.0), seed=3)
    apart = np.abs(np.array(windy.uav)[:, :2] - np.array(calm.uav)[:, :2]).max()
    assert apart > 0.1  # 8 s of a 6 m/s wind move the drone off the calm flight's path
    assert np.array_equal(np.array(windy.uav), np.array(again.uav))  # same seed, same wind
    with pytest.raises(ValueError, match="wind must be >= 0"):
        FlightConfig("static", wind=-1.0)
    with pytest.raises(ValueError, match="unknown start 'sideways'"):
        FlightConfig("static", start="sideways")
