"""The continuous landing's short step and the touchdown that follows the deck down: the
env holds each set-point ``hold_seconds`` and keeps its flight-time limit, the hierarchy
flies its steps there as it does on the long step, an agent on the wrong step is refused,
and following the deck at sea state 4 touches down softer than a fixed-rate descent."""

import math

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.heave import DeckFollower, HeaveTimer
from deckland.agents.hierarchy import HierarchicalLandingAgent, SetPointHierarchy
from deckland.envs.base import SensorReadings, agent_view
from deckland.envs.tasks import DescentAction as Descent
from deckland.envs.tasks import DetectionAction as Detection
from deckland.evaluation import run_episode

CONTINUOUS = "deckland/LandingContinuous-v0"
SHORT = {"hold_seconds": 0.5, "settle_seconds": 0.0}
QUIET = {"textures": "single", "drift": False, "command_noise": False}


class Recording:
    """A sub-agent that plays a fixed list of actions (then the last), keeping what it saw."""

    def __init__(self, actions):
        self.actions, self.seen = list(actions), []

    def reset(self):
        self.k = 0

    def act(self, observation):
        self.seen.append(observation.copy())
        self.k += 1
        return self.actions[min(self.k, len(self.actions)) - 1]


def test_a_short_step_holds_its_set_point_that_long_and_keeps_the_flight_time_limit():
    """A step holds its set-point ``hold_seconds``; an episode ends after 320 s of flight
    (80 steps of 2 s and their settle, or 640 of 0.5 s), by the env itself rather than a
    TimeLimit of 80 steps, and a step's reward is its share of a 4-s step's."""
    env = gym.make(CONTINUOUS, **QUIET, **SHORT)
    assert env.spec.max_episode_steps is None
    env.reset(seed=0)
    core = env.unwrapped.core
    _, reward, *_ = env.step(np.zeros(4, np.float32))
    assert core.world.time[0] == pytest.approx(0.5)
    assert reward == pytest.approx(-0.01 / 8)
    assert core.max_steps == 640
    core.steps[0] = 639  # steps taken so far
    assert env.step(np.zeros(4, np.float32))[3]  # the 640th step truncates
    vector = gym.make_vec(CONTINUOUS, num_envs=2, **QUIET, **SHORT)
    assert vector.unwrapped.core.max_steps == 640
    default = gym.make(CONTINUOUS, **QUIET)
    default.reset(seed=0)
    assert default.unwrapped.core.max_steps == 80
    assert default.step(np.zeros(4, np.float32))[1] == pytest.approx(-0.01)
    for bad in (0, -1.0, math.nan, 0.123, 4.0, "0.5", True):
        with pytest.raises(ValueError, match="hold_seconds"):
            gym.make(CONTINUOUS, hold_seconds=bad)


def test_on_the_short_step_the_hierarchy_flies_where_it_flies_on_the_long_step():
    """Each of the hierarchy's steps becomes four held set-points and four hovering ones
    (the settle), and its networks see the frames at the ends of its steps: in a quiet
    world the drone is where the long step leaves it, and the networks see the same
    frames."""
    moves = [Detection.FORWARD, Detection.LEFT, Detection.BACKWARD, Detection.TRIGGER]

    def flight(hold_seconds, env_kwargs):
        detection = Recording(moves)
        hierarchy = HierarchicalLandingAgent(detection, Recording([Descent.DESCEND]))
        agent = SetPointHierarchy(hierarchy, hold_seconds=hold_seconds)
        env = gym.make(CONTINUOUS, **QUIET, **env_kwargs)
        obs, info = env.reset(seed=3)
        agent.reset()
        agent.observe(agent_view(info, agent))
        positions, actions = [], []
        for _ in range(len(moves) * agent.repeats * 2):
            actions.append(agent.act(obs))
            obs, *_, info = env.step(actions[-1])
            agent.observe(agent_view(info, agent))
            positions.append(info["uav_position"])
        return np.array(positions), np.array(actions), detection.seen

    long_positions, long_actions, long_seen = flight(2.0, {})
    short_positions, short_actions, short_seen = flight(0.5, SHORT)
    assert np.allclose(short_positions[7::8], long_positions[:4], atol=1e-6)
    assert np.array_equal(short_actions[:4], np.repeat(long_actions[:1], 4, axis=0))
    assert not np.any(short_actions[4:8])  # the settle: hovering set-points
    assert len(short_seen) == len(long_seen) == len(moves)
    for short, long in zip(short_seen, long_seen, strict=True):
        assert np.array_equal(short, long)


def test_an_agent_flown_on_another_step_than_its_own_is_refused():
    agent = SetPointHierarchy(
        HierarchicalLandingAgent(Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])),
        hold_seconds=0.5,
        follower=DeckFollower(),
    )
    assert agent.control == SHORT
    with pytest.raises(ValueError, match="make the env with hold_seconds=0.5, settle_seconds=0"):
        run_episode(agent, gym.make(CONTINUOUS, **QUIET), seed=0)
    with pytest.raises(ValueError, match="must divide MOVE_SECONDS"):
        SetPointHierarchy(agent.hierarchy, hold_seconds=0.75)
    with pytest.raises(ValueError, match="DeckFollower needs a short step"):
        SetPointHierarchy(agent.hierarchy, follower=DeckFollower())
    # A guard around it flies the same step, and the timer's 4-s waits do not fit it.
    from deckland.agents.factory import make_agent

    assert make_agent("hierarchy-marine-following-guarded", CONTINUOUS).control == SHORT
    with pytest.raises(ValueError, match="use hierarchy-marine-following"):
        make_agent("hierarchy-marine-timed-following", CONTINUOUS)


def _history(times, ranges, climbs):
    return {"range_history": np.column_stack([times, ranges, climbs])}


def test_the_follower_moves_with_the_deck_and_closes_on_it_slowly():
    """Over a deck heaving 0.4 m in 8 s, seen for 30 s from a hover, the climb set-point is
    the deck's speed a little ahead less the closing speed, which grows with the height
    and is capped by the set-point's range; before a fit the deck counts as still."""
    follower = DeckFollower()
    assert follower.climb(height=0.5, hold=0.5) == pytest.approx(-0.3)  # nothing seen yet
    t = np.arange(0.0, 30.0, 0.1)
    deck = 0.4 * np.sin(2 * math.pi * t / 8.0)
    follower.observe(_history(t, 2.0 - deck, np.zeros(len(t))))
    ahead = t[-1] + 0.5 / 2 + follower.lead
    deck_speed = 0.4 * 2 * math.pi / 8.0 * math.cos(2 * math.pi * ahead / 8.0)
    assert follower.deck_speed(0.5) == pytest.approx(deck_speed, abs=0.03)
    assert follower.climb(0.5, 0.5) == pytest.approx(deck_speed - 0.3, abs=0.03)
    assert follower.climb(1.0, 0.5) == pytest.approx(deck_speed - 0.5, abs=0.03)
    assert follower.climb(5.0, 0.5) == -0.5  # capped at the full descent
    # Keeping a height over the deck: its speed, less half of each metre too high.
    assert follower.keep(2.0, 0.5, over=2.5) == pytest.approx(deck_speed + 0.25, abs=0.03)
    assert follower.keep(2.5, 0.5, over=2.5) == pytest.approx(deck_speed, abs=0.03)
    # Descending at a set speed, with the deck.
    assert follower.descend(0.5, speed=0.2) == pytest.approx(deck_speed - 0.2, abs=0.03)
    for bad in ({"closing_speed": 0.0}, {"near": -1.0}, {"lead": math.nan}):
        with pytest.raises(ValueError, match="DeckFollower"):
            DeckFollower(**bad)


def test_a_calm_closing_speed_closes_faster_only_over_a_deck_that_heaves_little():
    """With ``calm_closing_speed`` the follower closes at that speed near the deck where
    its heave timer reads the deck's spread no more than ``calm_spread``, and at
    ``closing_speed`` over a deck that heaves more."""
    t = np.arange(0.0, 30.0, 0.1)
    for amplitude, closing in ((0.05, 0.3), (0.8, 0.15)):
        follower = DeckFollower(closing_speed=0.15, calm_closing_speed=0.3, calm_spread=0.4)
        plain = DeckFollower(closing_speed=0.15)
        deck = amplitude * np.sin(2 * math.pi * t / 8.0)
        for each in (follower, plain):
            each.observe(_history(t, 2.0 - deck, np.zeros(len(t))))
        assert follower.closing_now() == closing
        step = plain.climb(0.5, 0.5) - follower.climb(0.5, 0.5)
        assert step == pytest.approx(closing - 0.15, abs=1e-6)
    with pytest.raises(ValueError, match="DeckFollower calm_closing_speed"):
        DeckFollower(calm_closing_speed=0.0)


def _touchdown(seed: int, follower: DeckFollower | None) -> dict:
    """From 2.4 m over the pad of a sea-state-4 hull, after 20 s of hovering (as after a
    descent through the range finder's reach), the hierarchy's last descent on the short
    step (entered directly): with the follower, or at the fixed full rate."""
    kwargs = {"platform": "usv-sea-state-4", "textures": "water-train", "range_hz": 10.0}
    env = gym.make(CONTINUOUS, **kwargs, **SHORT)
    _, info = env.reset(seed=seed)
    start = info["pad_position"] + np.array([0.0, 0.0, 2.4])
    obs, info = env.reset(seed=seed, options={"uav_position": start, "uav_yaw": 0.0})
    hierarchy = HierarchicalLandingAgent(
        Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])
    )
    agent = SetPointHierarchy(hierarchy, hold_seconds=0.5, follower=follower)
    agent.reset()
    agent.observe(SensorReadings(info))
    for _ in range(40):
        obs, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        agent.observe(SensorReadings(info))
        assert not terminated, f"seed {seed}: the deck rose into the hovering drone"
    agent.enter_final_descent()  # the hierarchy's "land", as centred at the touchdown height
    for _ in range(60):  # 30 s: a descent from 2.4 m takes under 10
        obs, _, terminated, _, info = env.step(agent.act(obs))
        agent.observe(SensorReadings(info))
        if terminated:
            return info
    raise AssertionError(f"seed {seed}: no touchdown in 30 s")


def test_following_the_deck_down_touches_down_softer_than_a_fixed_descent():
    """Issue 16, land in waves: on fixed sea-state-4 cases (seeds 0-9) the last descent that
    follows the deck breaks the 1 m/s limit less often than the same descent at a fixed
    rate, meets the deck slower on average, and comes down on the pad as often."""
    fixed = [_touchdown(seed, None) for seed in range(10)]
    following = [_touchdown(seed, DeckFollower(HeaveTimer())) for seed in range(10)]
    fixed_speeds = np.array([info["impact_speed"] for info in fixed])
    following_speeds = np.array([info["impact_speed"] for info in following])
    assert (fixed_speeds > 1.0).sum() >= 2
    assert (following_speeds > 1.0).sum() < (fixed_speeds > 1.0).sum()
    assert following_speeds.mean() < fixed_speeds.mean() - 0.15
    on_pad = [sum(info["touchdown_on_pad"] for info in runs) for runs in (fixed, following)]
    assert on_pad[1] >= on_pad[0]


def test_the_expert_made_for_the_long_step_is_refused_on_the_short_one():
    """The continuous expert covers a share of the offset in one 2-s hold: flown or asked
    for training labels on 0.5-s steps it would overshoot, so both are refused."""
    from deckland.agents.expert import ExpertAgent
    from deckland.envs.continuous import LandingContinuousVectorEnv
    from deckland.training.sb3 import expert_labels

    with pytest.raises(ValueError, match="make the env with hold_seconds=2, settle_seconds=2"):
        run_episode(ExpertAgent("continuous"), gym.make(CONTINUOUS, **QUIET, **SHORT), seed=0)
    envs = LandingContinuousVectorEnv(2, **QUIET, **SHORT)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="train with hold_seconds=2"):
        expert_labels(envs.core, np.arange(2))


def test_the_gated_follower_closes_only_while_the_deck_is_predicted_quiet():
    """With ``quiet_rise``, the close waits at ``standoff`` over a deck predicted to rise
    faster than that within the close (climbing back to it from below), and is the ungated
    close over a slow one; a moving deck not yet fitted is not quiet, a calm one is."""
    gated = DeckFollower(quiet_rise=0.3, standoff=1.5)
    plain = DeckFollower()
    assert gated.close_seconds(0.6) == pytest.approx(2.0)  # 0.6 m at 0.3 m/s
    # Above `near` the speed grows 0.5 m/s per metre: dh/dt = -(0.3 + 0.5 (h - 0.6)).
    assert gated.close_seconds(1.6) == pytest.approx(2.0 + math.log(1 + 0.5 / 0.3) / 0.5)
    t = np.arange(0.0, 10.0, 0.1)
    gated.observe(_history(t, 2.0 + 0.2 * np.sin(t), np.zeros(len(t))))  # 20 cm, no fit
    assert gated.timer.moving and not gated.quiet(1.0, 0.5)
    calm = DeckFollower(quiet_rise=0.3)
    calm.observe(_history(t, np.full(len(t), 2.0), np.zeros(len(t))))
    assert calm.quiet(1.0, 0.5) and calm.climb(1.0, 0.5) == plain.climb(1.0, 0.5)
    t = np.arange(0.0, 30.0, 0.1)
    fast, slow = (DeckFollower(quiet_rise=0.3, standoff=1.5) for _ in range(2))
    for follower, amplitude in ((fast, 0.8), (slow, 0.1)):  # peak speeds 0.63 and 0.08 m/s
        plain_twin = DeckFollower(follower.timer)  # the same deck seen, no gate (resets it)
        deck = amplitude * np.sin(2 * math.pi * t / 8.0)
        follower.observe(_history(t, 2.0 - deck, np.zeros(len(t))))
        for height in (0.4, 1.0, 2.5):
            ungated = plain_twin.climb(height, 0.5)
            if follower is slow:
                assert follower.quiet(height, 0.5)
                assert follower.climb(height, 0.5) == ungated
            else:
                assert not follower.quiet(height, 0.5)
                # Towards the standoff: up from below it, down from above, at 0.5 m/s per m.
                wanted = follower.deck_speed(0.5) - 0.5 * (height - 1.5)
                assert follower.climb(height, 0.5) == pytest.approx(np.clip(wanted, -0.5, 0.5))
    assert fast.climb(0.4, 0.5) > fast.deck_speed(0.5)  # it climbs away from the deck
    with pytest.raises(ValueError, match="DeckFollower standoff"):
        DeckFollower(standoff=0.0)


def test_with_a_rise_window_the_follower_reacts_to_a_deck_already_rising_under_it():
    """With ``rise_window`` the deck's speed is no slower upward than the range readings'
    own over that window: over a deck heaving 0.4 m in 8 s that rises 0.8 m/s faster in
    its last half second, where the fit predicts it falling, the close at 1 m turns into a
    climb; where the fit predicts the deck no slower upward than measured (here a deck
    falling as fitted), the fit's speed stands."""
    t = np.arange(0.0, 30.0, 0.1)
    heave = 0.4 * np.sin(2 * math.pi * (t + 4.0) / 8.0)
    surge = np.where(t > t[-1] - 0.5, 0.8 * (t - (t[-1] - 0.5)), 0.0)
    windowed, plain = DeckFollower(rise_window=0.3), DeckFollower()
    for follower in (windowed, plain):
        follower.observe(_history(t, 2.0 - heave - surge, np.zeros(len(t))))
    assert plain.measured_deck_speed() is None and plain.deck_speed(0.5) < 0.0
    measured = windowed.measured_deck_speed()
    assert 0.7 < measured < 1.0  # the surge and the heave's own slow rise
    assert windowed.deck_speed(0.5) == measured
    assert windowed.climb(1.0, 0.5) == pytest.approx(measured - 0.5)  # 0.5 m/s closing at 1 m
    assert plain.climb(1.0, 0.5) == -0.5
    falling = DeckFollower(rise_window=0.3)
    unwindowed = DeckFollower(falling.timer)  # the same deck seen (made first: it resets it)
    falling.observe(
        _history(t, 2.0 - 0.4 * np.sin(2 * math.pi * (t + 6.0) / 8.0), np.zeros(len(t)))
    )
    assert falling.measured_deck_speed() < -0.25
    assert falling.deck_speed(0.5) == unwindowed.deck_speed(0.5)
    with pytest.raises(ValueError, match="DeckFollower rise_window"):
        DeckFollower(rise_window=0.0)


def _rough_deck(shift: float, t: np.ndarray) -> np.ndarray:
    """A deck heaving 1 m in 8 s, ``shift`` seconds on in its phase (at the end of 30 s of
    readings falling fastest with 6.1, rising fastest with 2.1)."""
    return np.sin(2 * math.pi * (t + shift) / 8.0)


def test_over_a_rough_deck_the_close_at_the_crests_holds_their_level_and_rises_with_the_deck():
    """With ``crest_spread`` the close over a deck heaving 1 m does not follow it down: at
    the highest deck height of the last 20 s it hovers over a falling deck, where the plain
    follower descends, and from above or below it goes to it (within the set-point's
    range); it rises with a deck that comes up fast, at any height; its level sinks by
    ``crest_sink`` per second of the close, a later close starts afresh, and a reset clears
    both; over a deck heaving 5 cm it is the plain close; before the readings span 19 s its
    level is the drone's own height, and with no heave fit it hovers."""
    t = np.arange(0.0, 30.0, 0.1)
    for shift in (6.1, 2.1):
        crest = DeckFollower(crest_spread=0.4)
        plain = DeckFollower(crest.timer)  # the same deck seen (made first: it resets it)
        crest.observe(_history(t, 1.0 - _rough_deck(shift, t), 0 * t))  # drone at the crests
        assert crest.closes_at_crests() and crest.crest_level() == pytest.approx(0.0, abs=0.01)
        if shift == 6.1:
            assert plain.climb(1.2, 0.5) == -0.5
            assert crest.climb(1.2, 0.5) == pytest.approx(0.0, abs=0.01)
            high = DeckFollower(crest_spread=0.4)  # 0.6 m over the crests: down at 0.5 per m
            high.observe(_history(t, 1.6 - _rough_deck(shift, t), 0 * t))
            assert high.crest_level() == pytest.approx(-0.6, abs=0.01)
            assert high.climb(1.8, 0.5) == pytest.approx(-0.3, abs=0.01)
            higher = DeckFollower(crest_spread=0.4)  # 3 m over: the set-point's range caps it
            higher.observe(_history(t, 4.0 - _rough_deck(shift, t), 0 * t))
            assert higher.climb(4.2, 0.5) == -0.5
            low = DeckFollower(crest_spread=0.4)  # 0.4 m under the crests: up to them
            low.observe(_history(t, 0.6 - _rough_deck(shift, t), 0 * t))
            assert low.climb(0.8, 0.5) == pytest.approx(0.2, abs=0.01)
        else:
            speed = crest.deck_speed(0.5)
            assert speed > 0.6
            assert crest.climb(0.8, 0.5) == pytest.approx(min(speed - 0.3, 0.5))
            assert plain.climb(0.8, 0.5) < crest.climb(0.8, 0.5)  # the plain one closes
            assert crest.climb(3.0, 0.5) == crest.climb(0.8, 0.5)  # at any height
    waiting = DeckFollower(crest_spread=0.4, crest_sink=0.1)
    waiting.observe(_history(t, 1.0 - _rough_deck(6.1, t), 0 * t))
    assert waiting.climb(1.2, 0.5) == pytest.approx(0.0, abs=0.01)
    later = t[-1] + np.arange(0.1, 3.55, 0.1)
    ranges = 1.0 - _rough_deck(6.1, later)
    for k in range(4):  # 2 s of set-points every 0.5 s, the deck falling to its trough
        waiting.observe(_history(later[5 * k : 5 * k + 5], ranges[5 * k : 5 * k + 5], 0 * t[:5]))
        waiting.climb(1.2, 0.5)
    assert waiting.crest_level() == pytest.approx(-0.2, abs=0.01)
    waiting.observe(_history(later[20:], ranges[20:], 0 * later[20:]))  # 1.5 s, no set-point
    waiting.climb(1.2, 0.5)
    assert waiting.crest_level() == pytest.approx(0.0, abs=0.01)  # a new close
    waiting.climb(1.2, 0.5)
    waiting.reset()
    assert waiting.crest_close_start is None and waiting.crest_last_setpoint is None
    calm, plain = DeckFollower(crest_spread=0.4), DeckFollower()
    for each in (calm, plain):
        each.observe(_history(t, 2.0 - 0.05 * _rough_deck(0.0, t), 0 * t))
    assert not calm.closes_at_crests() and calm.climb(1.0, 0.5) == plain.climb(1.0, 0.5)
    short = DeckFollower(crest_spread=0.4)
    short.timer.drone_height = 0.7
    short.observe(_history(t[:100], 2.0 - _rough_deck(0.0, t[:100]), 0 * t[:100]))  # 10 s
    assert short.closes_at_crests() and short.crest_level() == 0.7
    assert short.climb(2.5, 0.5) == 0.0  # no heave fit yet either: the deck counts as still
    for bad in ({"crest_spread": -1.0}, {"crest_sink": math.nan}):
        with pytest.raises(ValueError, match="DeckFollower crest"):
            DeckFollower(**bad)
    with pytest.raises(ValueError, match="crest_spread needs closing_per_metre > 0"):
        DeckFollower(crest_spread=0.4, closing_per_metre=0.0)
    with pytest.raises(ValueError, match="crest_spread and quiet_rise .* give one of them"):
        DeckFollower(crest_spread=0.4, quiet_rise=1.0)
    with pytest.raises(ValueError, match="recent 15 s, under the 19 s its level needs"):
        DeckFollower(HeaveTimer(recent=15.0), crest_spread=0.4)


def test_relocating_climbs_back_to_the_touchdown_height_on_a_frame_with_no_fix():
    """With ``relocate_lost``, a last descent 1.2 m over a deck heaving 1 m, at its crest,
    climbs back to the touchdown height over the deck on a frame where the ring detector
    finds no pad, where without it the close goes down to its level; with a fix, or over
    a deck heaving 5 cm, it is the close as before. It needs a follower."""
    t = np.arange(0.0, 30.0, 0.1)
    blank = np.zeros((4, 84, 84), np.uint8)  # no pad in view: no fix
    setpoints = {}
    for amplitude in (1.0, 0.05):
        for relocate in (True, False):
            hierarchy = HierarchicalLandingAgent(
                Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])
            )
            agent = SetPointHierarchy(
                hierarchy,
                hold_seconds=0.5,
                follower=DeckFollower(crest_spread=0.4),
                relocate_lost=relocate,
            )
            history = _history(t, 1.2 - amplitude * _rough_deck(4.0, t), 0 * t)  # at a crest
            agent.observe({"range": 1.2, "baro_altitude": 5.0, **history})
            agent.enter_final_descent()
            setpoints[amplitude, relocate] = agent.act(blank)[2]
            keep = agent._keep(1.2, hierarchy.touchdown_height)
            if amplitude == 1.0 and relocate:
                assert setpoints[amplitude, relocate] == pytest.approx(keep)
                agent._fix = lambda observation, reckoned=False: np.zeros(2)  # a fix
                follower_climb = agent.follower.climb(1.2, 0.5) / 0.5
                assert agent.act(blank)[2] == pytest.approx(follower_climb)
    assert setpoints[1.0, True] > 0 > setpoints[1.0, False]  # up, where it would go down
    assert setpoints[0.05, True] == setpoints[0.05, False]  # a calm deck: no crest close
    with pytest.raises(ValueError, match="relocate_lost climbs back"):
        SetPointHierarchy(
            HierarchicalLandingAgent(Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])),
            hold_seconds=0.5,
            relocate_lost=True,
        )


def test_over_the_decks_middle_a_passing_crest_is_no_drifting_hover():
    """With ``low_over_middle``, a drone at the touchdown phase 2 m over the middle of a
    deck heaving 1.2 m, with a crest 0.8 m under it, goes on with its touchdown, where the
    range reading alone aborts the try as too low to see the pad whole; 0.8 m over a
    still deck, both abort; a reset keeps it, and a hierarchy wrapped again without it
    reads the range alone. It needs a follower, and refuses the hierarchy's own heave
    timer."""
    t = np.arange(0.0, 30.0, 0.1)
    blank = np.zeros((4, 84, 84), np.uint8)
    for amplitude in (1.2, 0.0):
        ranges = 2.0 - amplitude * _rough_deck(4.0, t) if amplitude else 0.8 + 0 * t
        for over_middle in (True, False):
            hierarchy = HierarchicalLandingAgent(
                Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])
            )
            agent = SetPointHierarchy(
                hierarchy, hold_seconds=0.5, follower=DeckFollower(), low_over_middle=over_middle
            )
            readings = {"range": float(ranges[-1]), "baro_altitude": 5.0}
            agent.observe({**readings, **_history(t, ranges, 0 * t)})
            assert hierarchy.height == pytest.approx(0.8, abs=0.01)
            hierarchy.enter_touchdown()
            hierarchy.act(blank)
            too_low = hierarchy.events[-1] == (hierarchy.steps, "too low to see the pad whole")
            assert too_low == (not (amplitude and over_middle)), (amplitude, over_middle)
            assert (hierarchy.phase == "abort") == too_low
            # After a reset the hierarchy still reads the follower's timer, fed afresh.
            agent.reset()
            agent.observe({**readings, **_history(t, ranges, 0 * t)})
            hierarchy.enter_touchdown()
            hierarchy.act(blank)
            assert (hierarchy.phase == "abort") == too_low
            # Wrapped again without the option, it reads the range alone.
            SetPointHierarchy(hierarchy, hold_seconds=0.5, follower=DeckFollower())
            assert hierarchy.deck_timer is None
    with pytest.raises(ValueError, match="low_over_middle measures over the deck's middle"):
        SetPointHierarchy(
            HierarchicalLandingAgent(Recording([Detection.TRIGGER]), Recording([Descent.DESCEND])),
            hold_seconds=0.5,
            low_over_middle=True,
        )
    with pytest.raises(ValueError, match="own heave timer already does"):
        SetPointHierarchy(
            HierarchicalLandingAgent(
                Recording([Detection.TRIGGER]), Recording([Descent.DESCEND]), heave=HeaveTimer()
            ),
            hold_seconds=0.5,
            follower=DeckFollower(),
            low_over_middle=True,
        )
