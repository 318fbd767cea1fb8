"""The privileged expert: its action from the true offset, and that it solves each task."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.expert import (
    HEAVE_GRID,
    DeckAhead,
    deck_ahead,
    expert_actions,
    expert_actions_from_infos,
    expert_setpoints,
    meets_deck,
)
from deckland.envs.tasks import TASKS, DescentAction, DetectionAction, LandingAction
from deckland.sim.world import LEG_CLEARANCE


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


def heaving_deck(height: float, climb: float, k: int = 1) -> DeckAhead:
    """A deck rising at a steady ``climb`` (m/s) towards a hovering drone ``height`` above
    it (the legs' clearance counted), over a look-ahead of two steps."""
    times = np.arange(1, 161) * HEAVE_GRID
    gap = np.tile(LEG_CLEARANCE - height + climb * times, (k, 1))
    return DeckAhead(
        gap, np.full_like(gap, climb), np.zeros_like(gap), np.zeros(k), np.zeros(k), 2.5
    )


def test_the_deck_is_met_gently_or_hard_as_its_heave_and_the_descent_add_up():
    """A full-rate descent meets a still deck 0.8 m below at about 0.5 m/s, gently; the same
    deck rising at 0.6 m/s is met at about 1.1 m/s, too hard; a hover 3 m above a still
    deck never meets it, and neither does a descent from 1.3 m, which stops short."""
    descend = np.array([-1.0])
    assert [bool(a[0]) for a in meets_deck(heaving_deck(0.8, 0.0), descend)] == [True, True]
    assert [bool(a[0]) for a in meets_deck(heaving_deck(0.8, 0.6), descend)] == [True, False]
    assert not meets_deck(heaving_deck(3.0, 0.0), np.zeros(1))[0][0]
    assert not meets_deck(heaving_deck(1.3, 0.0), descend)[0][0]


def test_heave_timed_labels_hover_for_a_rising_deck_and_climb_from_one_that_meets_a_hover():
    """Timed to the heave, a centred drone 1.2 m above a deck rising at 0.6 m/s hovers
    rather than descend onto it too hard (the rising deck meets the hover gently), and one
    held off the centre climbs, where a touchdown could miss the pad; a deck rising at
    0.9 m/s would meet even the hover too hard, so both climb. Over a still deck the
    labels stay as untimed."""
    offsets = np.array([[0.1, 0.0, -1.2], [0.45, 0.0, -1.2]])
    untimed = expert_setpoints(offsets, np.zeros(2), land_within=0.3)[:, 2]
    assert untimed.tolist() == [-1.0, 0.0]

    def timed(climb):
        ahead = heaving_deck(1.2, climb, 2)
        return expert_setpoints(offsets, np.zeros(2), land_within=0.3, ahead=ahead)[:, 2].tolist()

    assert timed(0.0) == [-1.0, 0.0]
    assert timed(0.6) == [0.0, 1.0]
    assert timed(0.9) == [1.0, 1.0]


def test_the_deck_ahead_starts_where_the_deck_is_now():
    """``deck_ahead`` reads the simulator's own future: its first sample is the pad's height
    and speed now (within one grid step of its heave), over a deck that heaves and tilts,
    and the drone's own climb is its state's."""
    from deckland.envs.continuous import LandingContinuousVectorEnv

    envs = LandingContinuousVectorEnv(2, platform="usv-sea-state-4", textures="water-train")
    envs.reset(seed=4)
    envs.core.step(np.arange(2), np.zeros((2, 4), np.float32))
    world = envs.core.world
    ahead = deck_ahead(world, np.arange(2), envs.core.settle_seconds)
    assert ahead.gap.shape == (2, 160)
    infos = envs.core.infos(np.arange(2))
    now = -infos["height_above_deck"] + LEG_CLEARANCE
    np.testing.assert_allclose(ahead.gap[:, 0] - HEAVE_GRID * ahead.climb[:, 0], now, atol=0.01)
    np.testing.assert_allclose(
        ahead.climb[:, 0], world.platform.velocity(world.time)[:, 2], atol=0.05
    )
    assert np.ptp(ahead.gap, axis=1).min() > 0.1 and ahead.tilt.max() > 0.5
    np.testing.assert_array_equal(ahead.drone_climb, world.vehicles.velocity[:, 2])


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


def test_a_shorter_look_ahead_sees_the_same_future_and_no_further():
    """``deck_ahead(..., look_ahead=2)`` is the first 2 s of the two steps' future, so that
    the timed labels can be limited to what a pilot could predict; a look-ahead outside
    one grid step to the two steps is refused."""
    from deckland.envs.continuous import LandingContinuousVectorEnv

    envs = LandingContinuousVectorEnv(2, platform="usv-sea-state-4", textures="water-train")
    envs.reset(seed=4)
    world, settle = envs.core.world, envs.core.settle_seconds
    full = deck_ahead(world, np.arange(2), settle)
    short = deck_ahead(world, np.arange(2), settle, look_ahead=2.0)
    samples = round(2.0 / HEAVE_GRID)
    assert short.gap.shape == (2, samples)
    for name in ("gap", "climb", "tilt"):
        np.testing.assert_allclose(
            getattr(short, name), getattr(full, name)[:, :samples], atol=1e-9
        )
    for wrong in (0.0, 9.0):
        with pytest.raises(ValueError, match="look_ahead"):
            deck_ahead(world, np.arange(2), settle, look_ahead=wrong)


def test_the_timed_labels_foresee_only_their_look_ahead():
    """Over a sea-state-5 deck the labels timed with the whole two steps' future hover or
    climb where a 0.5 s look-ahead, which foresees fewer contacts, still descends, and
    never the other way round (a contact the short one foresees, the long one does too):
    the look-ahead reaches the labels. Without the timing a look-ahead is refused."""
    from deckland.envs.continuous import LandingContinuousVectorEnv
    from deckland.training.sb3 import expert_labels

    envs = LandingContinuousVectorEnv(
        16, platform="usv-sea-state-5", textures="water-train", altitude=4.0
    )
    envs.reset(seed=3)
    core, every = envs.core, np.arange(16)
    fewer = more = 0
    for _ in range(12):
        full = expert_labels(core, every, heave_timed=True)
        short = expert_labels(core, every, heave_timed=True, look_ahead=0.5)
        more += int(np.sum(full[:, 2] > short[:, 2]))
        fewer += int(np.sum(full[:, 2] < short[:, 2]))
        _, terminated, truncated = core.step(every, full)
        if np.any(terminated | truncated):
            core.reset(np.flatnonzero(terminated | truncated), envs.np_random)
    assert more > 0 and fewer == 0
    with pytest.raises(ValueError, match="set heave_timed too"):
        expert_labels(core, every, look_ahead=2.0)
