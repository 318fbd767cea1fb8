"""The privileged expert: its action from the true offset, and that it solves each task."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.expert import expert_actions, expert_actions_from_infos, expert_setpoints
from deckland.envs.tasks import TASKS, DescentAction, DetectionAction, LandingAction


def test_expert_moves_along_the_larger_body_offset_and_finishes_inside():
    # Yaw 90°: the body x axis points along world +y, body y along world −x.
    yaw = np.full(4, np.pi / 2)
    offset = np.array([[0.0, 5.0, -20], [0.0, -5.0, -20], [-5.0, 0.0, -20], [5.0, 0.0, -20]])
    moves = [
        DetectionAction.FORWARD,
        DetectionAction.BACKWARD,
        DetectionAction.LEFT,
        DetectionAction.RIGHT,
    ]
    assert expert_actions("detection", offset, yaw).tolist() == moves
    assert expert_actions("detection", [[0.5, -0.8, -20]], [0.0]).tolist() == [
        DetectionAction.TRIGGER
    ]
    assert expert_actions("descent", [[0.3, -0.3, -2]], [0.0]).tolist() == [DescentAction.DESCEND]
    assert expert_actions("descent", [[0.8, 0.0, -2]], [0.0]).tolist() == [DescentAction.FORWARD]
    # From 15 m up the descent tolerates 0.08 m per metre of height: 1.2 m.
    assert expert_actions("descent", [[1.0, 0.0, -15]], [0.0]).tolist() == [DescentAction.DESCEND]
    # Landing: descend as in the descent above 1.5 m, land within 0.5 m below it.
    assert expert_actions("landing", [[1.0, 0.0, -15]], [0.0]).tolist() == [LandingAction.DESCEND]
    assert expert_actions("landing", [[0.4, 0.2, -1.2]], [0.0]).tolist() == [LandingAction.LAND]
    assert expert_actions("landing", [[0.7, 0.0, -1.2]], [0.0]).tolist() == [LandingAction.FORWARD]
    with pytest.raises(ValueError, match="no expert for task"):
        expert_actions("hover", offset, yaw)


def test_the_continuous_expert_descends_centred_hovers_near_and_climbs_when_far():
    """Over the pad it descends, a little off it hovers while it centres, and with
    climb_outside, the pad near the camera's edge (beyond that share of the height), it
    climbs back into view as it moves towards it; without, it hovers there too."""
    offsets = np.array([[0.1, 0.0, -4.0], [1.0, 0.0, -4.0], [3.0, 0.0, -4.0]])
    climbing = expert_setpoints(offsets, np.zeros(3), climb_outside=0.6)
    assert climbing[:, 2].tolist() == [-1.0, 0.0, 1.0]
    assert climbing[1, 0] > 0 and climbing[2, 0] > 0  # both move towards the pad
    assert expert_setpoints(offsets, np.zeros(3))[:, 2].tolist() == [-1.0, 0.0, 0.0]
    # Below its ceiling it climbs; above it, where the pad is a few pixels, it hovers.
    high = offsets * 4.0  # 16 m up, the pad as far off for its height
    assert expert_setpoints(high, np.zeros(3), climb_outside=0.6, climb_ceiling=12.0)[2, 2] == 0.0
    assert (
        expert_setpoints(offsets, np.zeros(3), climb_outside=0.6, climb_ceiling=12.0)[2, 2] == 1.0
    )


def test_a_wider_descent_cone_descends_off_centre_high_up_but_not_low_down():
    """A wider descent cone descends 2 m off the pad at 13 m, where the default (0.08 m per
    metre, 1.04 m there) holds its height; below 1.5 m, however wide the cone, it lands
    only within 0.5 m."""
    offsets = np.array([[2.0, 0.0, -13.0], [0.7, 0.0, -1.2]])
    assert expert_setpoints(offsets, np.zeros(2))[:, 2].tolist() == [0.0, 0.0]
    assert expert_setpoints(offsets, np.zeros(2), descent_cone=1.0)[:, 2].tolist() == [-1.0, 0.0]


def test_a_narrower_landing_zone_holds_off_centre_near_the_deck_but_not_high_up():
    """``land_within`` 0.3 holds 0.4 m off the centre at 1.2 m, where the default (0.5 m)
    descends; above 1.5 m it changes nothing."""
    offsets = np.array([[0.4, 0.0, -1.2], [0.4, 0.0, -6.0], [0.2, 0.0, -1.2]])
    assert expert_setpoints(offsets, np.zeros(3))[:, 2].tolist() == [-1.0, -1.0, -1.0]
    narrow = expert_setpoints(offsets, np.zeros(3), land_within=0.3)
    assert narrow[:, 2].tolist() == [0.0, -1.0, -1.0]
    # With recentre_below, the drone off the centre near the deck climbs instead of holding
    # where a crest would meet it; the centred one still lands.
    recentring = expert_setpoints(offsets, np.zeros(3), land_within=0.3, recentre_below=1.5)
    assert recentring[:, 2].tolist() == [1.0, -1.0, -1.0]
    # Above recentre_below it holds off the centre as before.
    higher = expert_setpoints(np.array([[1.0, 0.0, -3.0]]), np.zeros(1), recentre_below=1.5)
    assert higher[0, 2] == 0.0


@pytest.mark.parametrize("task", ["detection", "descent", "landing"])
def test_expert_solves_its_task_from_the_true_offsets(task):
    envs = gym.make_vec(TASKS[task].env_id, num_envs=16, vectorization_mode="vector_entry_point")
    _, infos = envs.reset(seed=3)
    ended = np.zeros(16, bool)
    success = np.zeros(16, bool)
    for _ in range(80):
        _, _, terminated, truncated, infos = envs.step(expert_actions_from_infos(task, infos))
        finished = (terminated | truncated) & ~ended
        success |= finished & infos["success"]
        ended |= finished
        if ended.all():
            break
    # Landing starts up to 15 m off: some runs use up the 80 steps before touching down.
    assert ended.all() and success.mean() >= (0.8 if task == "landing" else 0.9)
