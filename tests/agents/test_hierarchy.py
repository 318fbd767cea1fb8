"""The hierarchy's state machine on the real Landing-v0, driven by scripted sub-agents."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.heave import DeckFollower, HeaveTimer
from deckland.agents.hierarchy import HierarchicalLandingAgent
from deckland.envs.base import agent_view
from deckland.envs.tasks import DescentAction as Descent
from deckland.envs.tasks import DetectionAction as Detection
from deckland.envs.tasks import LandingAction as Landing
from deckland.sim.markers import PAD_SIZE


class Scripted:
    """A sub-agent that plays a fixed list of actions, then repeats the last one."""

    def __init__(self, actions):
        self.actions = list(actions)

    def reset(self):
        self.k = 0

    def act(self, observation):
        self.k += 1
        return self.actions[min(self.k, len(self.actions)) - 1]


def _run(agent, env, options, max_steps=80):
    obs, info = env.reset(seed=0, options=options)
    agent.reset()
    agent.observe(agent_view(info, agent))
    trace = []
    for _ in range(max_steps):
        action = agent.act(obs)
        trace.append((agent.phase, action, info["height_above_deck"]))
        obs, _, terminated, truncated, info = env.step(action)
        agent.observe(agent_view(info, agent))
        if terminated or truncated:
            break
    return trace, info, terminated


def _above_pad(env, dx=0.0, height=4.0):
    _, info = env.reset(seed=0)
    pad = info["pad_position"]
    return {"uav_position": (pad[0] + dx, pad[1], pad[2] + height), "uav_yaw": 0.0}


def test_trigger_starts_the_descent_and_2_5_m_starts_the_touchdown():
    env = gym.make("deckland/Landing-v0", textures="single")
    agent = HierarchicalLandingAgent(
        Scripted([Detection.LEFT, Detection.RIGHT, Detection.TRIGGER]),
        Scripted([Descent.DESCEND]),
    )
    trace, info, terminated = _run(agent, env, _above_pad(env))
    phases = [phase for phase, _, _ in trace]
    assert phases[:2] == ["detection", "detection"] and phases[2] == "descent"
    assert trace[2][1] == Landing.DESCEND  # the trigger step already descends
    assert [why for _, why in agent.events][:2] == ["trigger", "touchdown height"]
    first_touchdown = phases.index("touchdown")
    assert trace[first_touchdown][2] <= 2.5 < trace[first_touchdown - 1][2]
    assert trace[-1][1] == Landing.LAND and terminated  # landing ends the episode: touchdown


def test_trigger_looks_hover_and_take_only_a_trigger_repeated_that_many_times():
    env = gym.make("deckland/Landing-v0", textures="single")
    detection = [Detection.TRIGGER, Detection.LEFT, *[Detection.TRIGGER] * 3]
    agent = HierarchicalLandingAgent(
        Scripted(detection), Scripted([Descent.DESCEND]), trigger_looks=2
    )
    trace, _, _ = _run(agent, env, _above_pad(env), max_steps=5)
    # A trigger hovers to look again; the move between resets the count; the third
    # trigger in a row (two looks) starts the descent, and its step already descends.
    assert [action for _, action, _ in trace] == [
        Landing.STOP,
        Landing.LEFT,
        Landing.STOP,
        Landing.STOP,
        Landing.DESCEND,
    ]
    assert [phase for phase, _, _ in trace][-1] == "descent"
    assert agent.events[0] == (5, "trigger")


def test_trigger_looks_start_over_after_a_lost_marker_and_in_a_new_episode():
    env = gym.make("deckland/Landing-v0", textures="single")
    searching = Scripted([Descent.FORWARD, Descent.BACKWARD] * 40)
    agent = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), searching, trigger_looks=1)
    options = _above_pad(env, dx=14.0, height=12.0)
    _run(agent, env, options, max_steps=12)
    events = [(step, why) for step, why in agent.events if why in ("trigger", "marker lost")]
    (first, _), (lost, _), (again, _) = events[:3]
    assert first == 2 and again == lost + 2  # back in detection, the trigger looks once more
    trace, _, _ = _run(agent, env, options, max_steps=1)
    assert trace[0][1] == Landing.STOP  # a new episode looks again too


def test_landing_ending_names_the_touchdown_fault_or_the_phase_and_abort_reason():
    from types import SimpleNamespace

    from deckland.agents.hierarchy import SetPointHierarchy, landing_ending

    hierarchy = SimpleNamespace(phase="abort", events=[(3, "trigger"), (9, "marker lost")])
    hierarchy.events.append((20, "marker not confirmed in the descent"))
    touchdown = {"success": False, "touchdown_on_pad": True, "impact_speed": 1.3}
    assert landing_ending({"success": True}, hierarchy) == "landed"
    assert landing_ending(touchdown, hierarchy) == "touchdown too hard"
    assert landing_ending({**touchdown, "impact_speed": 0.4}, hierarchy) == "touchdown too steep"
    assert landing_ending({**touchdown, "touchdown_on_pad": False}, hierarchy) == (
        "touchdown off the pad"
    )
    assert landing_ending({"success": False}, hierarchy) == (
        "time-out in abort (marker not confirmed in the descent)"
    )
    searching = SimpleNamespace(phase="detection", events=[(3, "trigger")])
    assert landing_ending({"success": False}, searching) == "time-out in detection"
    # After a go-around only the last try's events say why it missed.
    tried = SimpleNamespace(phase="descent", events=[*hierarchy.events, (30, "go-around")])
    assert landing_ending({"success": False}, tried) == "time-out in descent, after 1 go-around"
    tried.events += [(40, "trigger"), (50, "too low to see the pad whole"), (60, "go-around")]
    tried.events += [(70, "marker lost")]
    assert landing_ending({"success": False}, tried) == (
        "time-out in descent (marker lost, after 2 go-arounds)"
    )
    assert landing_ending({"success": False}, object()) == "time-out"  # the expert: no phases
    on_setpoints = SetPointHierarchy(SimpleNamespace(reset=lambda: None, **vars(hierarchy)))
    on_setpoints.final = True  # its closed-loop last descent, not the hierarchy's touchdown
    assert landing_ending({"success": False}, on_setpoints) == (
        "time-out in final descent (marker not confirmed in the descent)"
    )


def test_lost_marker_goes_back_to_detection_then_aborts_without_landing():
    env = gym.make("deckland/Landing-v0", textures="single")
    # A descent network that searches (only lateral moves) has lost the pad.
    searching = Scripted([Descent.FORWARD, Descent.BACKWARD] * 40)
    agent = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), searching, max_reacquisitions=1)
    trace, info, _ = _run(agent, env, _above_pad(env, dx=14.0, height=12.0), max_steps=30)
    reasons = [why for _, why in agent.events]
    assert reasons[:3] == ["trigger", "marker lost", "trigger"]
    assert reasons[3] == "marker lost: re-acquisitions used up"
    assert agent.phase == "abort" and trace[-1][1] == Landing.STOP
    assert all(action != Landing.LAND for _, action, _ in trace)  # it hovers, it never lands
    assert not info["success"]


def test_detection_time_out_aborts():
    env = gym.make("deckland/Landing-v0", textures="single")
    agent = HierarchicalLandingAgent(
        Scripted([Detection.FORWARD, Detection.BACKWARD]),
        Scripted([Descent.DESCEND]),
        max_detection_steps=5,
    )
    trace, _, _ = _run(agent, env, _above_pad(env, height=20.0), max_steps=10)
    assert [p for p, _, _ in trace[:5]] == ["detection"] * 5
    assert agent.phase == "abort" and agent.events[-1][1] == "time out: no trigger"
    assert np.all([a == Landing.STOP for _, a, _ in trace[5:]])


def test_touchdown_measures_the_pad_offset_and_sees_no_pad_over_bare_ground():
    from deckland.agents.expert import body_offsets
    from deckland.classic.detector import PadRingDetector

    env = gym.make("deckland/Landing-v0", textures="test")
    touchdown = PadRingDetector()
    for k, (dx, dy) in enumerate([(0.0, 0.0), (0.6, -0.3), (-0.4, 0.7), (7.0, 6.0)]):
        options = _above_pad(env, height=1.5)
        x, y, z = options["uav_position"]
        options["uav_position"] = (x + dx, y + dy, z)
        obs, info = env.reset(seed=k, options=options)
        found = touchdown.offset(obs[-1], info["height_above_deck"])
        if dx > 5:
            assert found is None, touchdown.score
        else:
            true = body_offsets(info["offset"], info["uav_yaw"])[0]
            assert found is not None and np.all(np.abs(found - true) < 0.1), (found, true)


def test_a_ring_fix_depends_on_its_frame_and_height_alone():
    """Templates are shared by quarter-pixel steps of the pad's size; one built at the size
    of whichever height came first made an episode's fixes depend on the ones before it."""
    from deckland.classic.detector import PadRingDetector

    env = gym.make("deckland/Landing-v0", textures="test")
    obs, _ = env.reset(seed=0, options=_above_pad(env, height=2.0))
    used, fresh = PadRingDetector(), PadRingDetector()
    step = round(used.f * PAD_SIZE / 2.0 * 4)
    # The heights at the two ends of one quarter-pixel step of the pad's size.
    low, high = (used.f * PAD_SIZE / ((step + end) / 4) for end in (0.49, -0.49))
    used.offset(obs[-1], low)
    fix = used.offset(obs[-1], high)
    assert np.array_equal(fix, fresh.offset(obs[-1], high)) and used.score == fresh.score


def test_a_wider_ring_search_finds_a_pad_nearer_than_the_altimeter_reads():
    """A range finder whose tilted beam reads the water past the deck's edge says the deck
    is further than it is: at the read height the pad is too large for the default ±12 %
    search, and a search of larger sizes finds it, its offset scaled to the distance its
    size gives."""
    from deckland.agents.expert import body_offsets
    from deckland.classic.detector import PadRingDetector

    env = gym.make("deckland/Landing-v0", textures="test")
    narrow, wide = PadRingDetector(), PadRingDetector(scales=(0.88, 1.0, 1.12, 1.25, 1.4))
    for k, (dx, dy) in enumerate([(0.5, -0.3), (-0.4, 0.6)]):
        options = _above_pad(env, height=1.8)
        x, y, z = options["uav_position"]
        options["uav_position"] = (x + dx, y + dy, z)
        obs, info = env.reset(seed=k, options=options)
        read = info["height_above_deck"] + 0.6  # the freeboard and a wave below it
        assert narrow.offset(obs[-1], read) is None, narrow.score
        true = body_offsets(info["offset"], info["uav_yaw"])[0]
        found = wide.offset(obs[-1], read)
        assert found is not None and np.all(np.abs(found - true) < 0.12), (found, true)
    with pytest.raises(ValueError, match="scales"):
        PadRingDetector(scales=(1.0, float("nan")))


def test_a_descent_onto_bare_ground_aborts_instead_of_landing():
    env = gym.make("deckland/Landing-v0", textures="test")
    # A wrong trigger 8 m from the pad, and a descent network that just descends.
    agent = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    trace, info, _ = _run(agent, env, _above_pad(env, dx=8.0, height=5.0))
    reasons = [why for _, why in agent.events]
    assert reasons[0] == "trigger" and reasons[-1].startswith("marker not confirmed")
    assert agent.phase == "abort"
    assert trace[-1][2] > 2.0  # it hovers where the check failed, well above the ground
    assert all(action != Landing.LAND for _, action, _ in trace) and not info["success"]


def _touchdown_from(height: float, last_step_floor, steady_drift=None, must_land=True):
    env = gym.make("deckland/Landing-v0", textures="test")
    agent = HierarchicalLandingAgent(
        Scripted([Detection.TRIGGER]),
        Scripted([Descent.DESCEND]),
        last_step_floor=last_step_floor,
        steady_drift=steady_drift,
    )
    trace, info, terminated = _run(agent, env, _above_pad(env, dx=0.2, height=height))
    if must_land:
        assert terminated and info["success"] and trace[-1][1] == Landing.LAND
    return trace, [why for _, why in agent.events]


def test_the_last_step_down_lands_from_lower_when_it_stays_above_its_floor():
    """Centred at the touchdown height, the hierarchy with a last-step floor descends once
    more, finds the pad again at the lower height and lands from there; where one step would
    end below the floor, or with no floor, it lands from the touchdown height."""
    trace, reasons = _touchdown_from(2.4, last_step_floor=1.2)
    touchdown = [(action, height) for phase, action, height in trace if phase == "touchdown"]
    assert touchdown[0][0] == Landing.DESCEND and "lowered for the touchdown" in reasons
    assert touchdown[-1][1] < 1.7  # the open-loop land starts a step lower
    for height, floor in ((2.4, None), (2.0, 1.2)):
        trace, reasons = _touchdown_from(height, floor)
        assert "lowered for the touchdown" not in reasons
        assert Landing.DESCEND not in [action for phase, action, _ in trace if phase == "touchdown"]
        assert trace[-1][2] > height - 0.3


def test_the_last_step_down_waits_for_the_camera_to_see_the_drone_hold_still():
    """With a drift bound, the step down needs the camera's two last fixes of the pad (at
    the 3 m check and at the touchdown height) to show the drone drifting no faster than
    the bound: in still air over a still pad it drifts a few cm/s, over no bound at all
    and under a generous one, never under a bound of zero. (The floor is set low for the
    test's sake: from 1.8 m the step ends too low to see the pad whole.)"""
    for steady, steps_down in ((None, True), (0.5, True), (0.0, False)):
        _, reasons = _touchdown_from(2.9, 0.8, steady_drift=steady, must_land=False)
        assert ("lowered for the touchdown" in reasons) == steps_down, steady


@pytest.mark.parametrize("models", ["multi", "marine"])
def test_shipped_hierarchy_flies_each_set_with_its_own_settings(monkeypatch, models):
    """The benchmark's and the demo's hierarchy: the detection net as shipped (its
    registry symmetry and trigger margin), the descent net with the set's own symmetry
    (HIERARCHY_SETTINGS, measured in the whole landing), asked of ``load_model`` rather
    than set on the agent afterwards; the set's centring height and patience."""
    pytest.importorskip("torch")
    from deckland.agents import zoo
    from deckland.agents.hierarchy import HIERARCHY_SETTINGS, shipped_hierarchy

    asked, load_model = [], zoo.load_model

    def spy(name, *args, **kwargs):
        asked.append((name, kwargs.get("symmetry")))
        return load_model(name, *args, **kwargs)

    monkeypatch.setattr(zoo, "load_model", spy)
    settings = HIERARCHY_SETTINGS[models]
    agent = shipped_hierarchy(models)
    assert asked == [
        (f"detection-{models}", None),
        (f"descent-{models}", settings.descent_symmetry),
    ]
    shipped = zoo.registry()[f"detection-{models}"]
    assert agent.detection.symmetry == shipped.get("symmetry", "none")
    assert agent.detection.final_margin == shipped.get("final_margin", 0.0)
    assert agent.descent.symmetry == settings.descent_symmetry
    assert agent.detection_centres_above == settings.detection_centres_above
    assert agent.lost_after == settings.lost_after
    assert agent.centring is None  # the centring net is the -following form's alone
    assert agent.blind_below is None and agent.max_blind_holds is None  # so is the guard
    # Its -following form asks for the set's centring net as well, played as shipped, and
    # searches the set's ring sizes.
    asked.clear()
    following = shipped_hierarchy(models, following=True)
    centring = [] if settings.following_centring is None else [(settings.following_centring, None)]
    assert asked[2:] == centring
    assert (following.centring is None) == (settings.following_centring is None)
    scales = settings.following_ring_scales or agent.touchdown.scales
    assert following.touchdown.scales == scales
    # Its blind-descent guard is the set's own.
    assert following.blind_below == settings.following_blind_below
    assert following.max_blind_holds == settings.following_max_blind_holds
    # The land set as chosen on its validation landings: the descent net alone.
    assert HIERARCHY_SETTINGS["multi"].descent_symmetry == "none"


def test_above_the_set_height_the_detection_net_centres_the_descent():
    """detection_centres_above: high in the descent the detection net's moves are flown
    and its trigger descends; below, the descent net takes over."""
    env = gym.make("deckland/Landing-v0", textures="single")
    # Trigger, then left / right between descents.
    detection = Scripted(
        [Detection.TRIGGER, Detection.LEFT, Detection.TRIGGER, Detection.RIGHT, Detection.TRIGGER]
    )
    agent = HierarchicalLandingAgent(
        detection, Scripted([Descent.DESCEND]), detection_centres_above=17.0
    )
    trace, _, _ = _run(agent, env, _above_pad(env, height=20.0), max_steps=12)
    descent = [(action, height) for phase, action, height in trace if phase == "descent"]
    high = [action for action, height in descent if height > 17.0]
    low = [action for action, height in descent if height <= 17.0]
    # The trigger step asks the detection net again (a real net answers the same frame the
    # same way, here the script's next action); then the script, its trigger → descend.
    assert high[:4] == [Landing.LEFT, Landing.DESCEND, Landing.RIGHT, Landing.DESCEND]
    assert low and all(action == Landing.DESCEND for action in low)  # the descent script


class Counted(Scripted):
    """A scripted sub-agent that counts its resets."""

    resets = 0

    def reset(self):
        super().reset()
        self.resets += 1


def test_a_centring_net_centres_high_in_the_descent_in_the_detection_nets_place():
    """centring: above detection_centres_above its moves are flown, its descend descends,
    and the detection net is not asked; below, the descent net takes over. It needs the
    height."""
    env = gym.make("deckland/Landing-v0", textures="single")
    detection = Scripted([Detection.TRIGGER, *[Detection.FORWARD] * 20])
    centring = Counted([Descent.LEFT, Descent.DESCEND, Descent.RIGHT, Descent.DESCEND])
    agent = HierarchicalLandingAgent(
        detection, Scripted([Descent.DESCEND]), detection_centres_above=17.0, centring=centring
    )
    trace, _, _ = _run(agent, env, _above_pad(env, height=20.0), max_steps=12)
    descent = [(action, height) for phase, action, height in trace if phase == "descent"]
    high = [action for action, height in descent if height > 17.0]
    low = [action for action, height in descent if height <= 17.0]
    assert high[:4] == [Landing.LEFT, Landing.DESCEND, Landing.RIGHT, Landing.DESCEND]
    assert Landing.FORWARD not in high  # the detection net's moves are never flown there
    assert low and all(action == Landing.DESCEND for action in low)
    assert centring.resets == 3  # at construction, the episode's reset, its one descent
    with pytest.raises(ValueError, match="set that height too"):
        HierarchicalLandingAgent(detection, Scripted([Descent.DESCEND]), centring=centring)


class _CentredPad:
    """A ring detector that always sees the pad under the drone, at a size that does or
    does not agree with the altimeter."""

    def __init__(self, agrees: bool):
        self.altimeter_agrees = agrees

    def offset(self, frame, height):
        return np.zeros(2)


def test_with_land_on_agreement_it_lands_only_where_the_range_finder_sees_the_deck():
    """Centred, a hierarchy that lands on agreement hovers while the pad's size says the
    range finder reads past the deck, and after its waits gives up instead of landing; where
    they agree it lands at once, as one without the check always does."""
    for agrees, check, expected in (
        (False, True, [Landing.STOP] * 4),
        (True, True, [Landing.LAND]),
        (False, False, [Landing.LAND]),
    ):
        agent = HierarchicalLandingAgent(
            Scripted([Detection.TRIGGER]),
            Scripted([Descent.DESCEND]),
            touchdown=_CentredPad(agrees),
            land_on_agreement=check,
            max_waits=3,
        )
        agent.height = 2.4
        agent.enter_touchdown()
        actions = [agent.act(np.zeros((4, 84, 84), np.uint8)) for _ in range(len(expected))]
        assert actions == expected, (agrees, check)
        if expected[-1] == Landing.STOP:
            assert agent.phase == "abort" and agent.events[-1][1] == "range finder off the deck"


def test_on_the_continuous_landing_each_step_goes_where_the_macro_action_goes():
    """``SetPointHierarchy`` flies the moves and the hover as the same set-points that
    Landing-v0's macro-actions hold, so the drone ends where it would there."""
    from deckland.agents.hierarchy import _setpoint_of

    discrete = gym.make("deckland/Landing-v0", textures="single", wind=6.0)
    continuous = gym.make("deckland/LandingContinuous-v0", textures="single", wind=6.0)
    discrete.reset(seed=4)
    continuous.reset(seed=4)
    for action in (Landing.FORWARD, Landing.LEFT, Landing.STOP, Landing.RIGHT):
        *_, a = discrete.step(int(action))
        *_, b = continuous.step(_setpoint_of(action))
        assert np.allclose(a["uav_position"], b["uav_position"])
    # The descend step goes as far down (1 m), in one held set-point of full descent.
    assert _setpoint_of(Landing.DESCEND).tolist() == [0.0, 0.0, -1.0, 0.0]


def test_the_continuous_hierarchy_lands_by_descending_and_steering_to_the_pad():
    """Where the hierarchy would ``land``, ``SetPointHierarchy`` descends at full rate one
    set-point at a time, steering towards the pad the ring detector sees: from 2.4 m and
    0.3 m behind the pad it touches down near its centre, every set-point a full descent
    and the first one forward."""
    from deckland.agents.hierarchy import SetPointHierarchy

    env = gym.make("deckland/LandingContinuous-v0", textures="single")
    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    agent = SetPointHierarchy(hierarchy)
    obs, info = env.reset(seed=0, options=_above_pad(env, dx=-0.3, height=2.4))
    agent.reset()
    agent.observe(agent_view(info, agent))
    actions = []
    for _ in range(10):
        actions.append(agent.act(obs))
        obs, _, terminated, _, info = env.step(actions[-1])
        agent.observe(agent_view(info, agent))
        if terminated:
            break
    assert terminated and info["success"]
    assert agent.phase == "final descent" and "land" in [why for _, why in hierarchy.events]
    assert all(a[2] == -1.0 for a in actions)
    # The pad is 0.3 m ahead: forward, about 0.9 of the way in one 2 s set-point at 1 m/s.
    assert actions[0][0] == pytest.approx(0.9 * 0.3 / 2, abs=0.03)
    assert abs(info["touchdown_offset"][0]) < 0.15
    # At half rate (an option tried on validation) the same descent holds half the set-point.
    slower = SetPointHierarchy(
        HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND])),
        descent_setpoint=0.5,
    )
    obs, info = env.reset(seed=0, options=_above_pad(env, dx=-0.3, height=2.4))
    slower.reset()
    slower.observe(agent_view(info, slower))
    assert slower.act(obs)[2] == -0.5


def test_an_abort_on_the_continuous_landing_climbs_clear_of_the_deck_then_hovers():
    """With ``abort_climb_to`` an aborted continuous hierarchy climbs at full rate until its
    altimeter reads that height, then hovers, instead of hovering low where a heaving deck
    can meet it; without it, it hovers where it aborted."""
    from deckland.agents.hierarchy import SetPointHierarchy

    env = gym.make("deckland/LandingContinuous-v0", textures="single")

    def aborted_flight(**kwargs):
        hierarchy = HierarchicalLandingAgent(
            Scripted([Detection.FORWARD, Detection.BACKWARD]),
            Scripted([Descent.DESCEND]),
            max_detection_steps=1,
        )
        agent = SetPointHierarchy(hierarchy, **kwargs)
        obs, info = env.reset(seed=0, options=_above_pad(env, dx=6.0, height=2.0))
        agent.reset()
        agent.observe(agent_view(info, agent))
        actions, heights = [], []
        for _ in range(8):
            actions.append(agent.act(obs))
            obs, _, _, _, info = env.step(actions[-1])
            agent.observe(agent_view(info, agent))
            heights.append(info["height_above_deck"])
        assert hierarchy.phase == "abort"
        return actions, heights

    actions, heights = aborted_flight(abort_climb_to=5.0)
    climbing = [a.tolist() == [0.0, 0.0, 1.0, 0.0] for a in actions[1:]]
    climbed = climbing.index(False)
    assert climbed > 0 and not any(climbing[climbed:])  # a climb, then only hovers
    assert all(a.tolist() == [0.0, 0.0, 0.0, 0.0] for a in actions[1 + climbed :])
    assert 5.0 <= heights[-1] < 7.0
    actions, heights = aborted_flight()
    assert all(a[2] == 0.0 for a in actions[1:]) and max(heights) < 3.0


class RoughDeck(HeaveTimer):
    spread = 0.6  # m: what the timer reads over a sea-state-5 deck


class _ScriptPerTry:
    """A detection sub-agent that plays one script per try at the pad: a reset after it has
    acted (the hierarchy's return to detection) starts the next script."""

    def __init__(self, *scripts):
        self.scripts, self.tries, self.k = scripts, 0, 0
        self.first_frames = {}
        """Each try's first observation."""

    def reset(self):
        self.tries += self.k > 0
        self.k = 0

    def act(self, observation):
        self.first_frames.setdefault(self.tries, observation.copy())
        script = self.scripts[min(self.tries, len(self.scripts) - 1)]
        self.k += 1
        return script[min(self.k, len(script)) - 1]


def _missed_first_try(env, steps: int, **agent_kwargs):
    """A continuous hierarchy whose first trigger comes 6 m off the pad, from 4 m, and
    whose second try moves onto it first; its flight on ``env``."""
    from deckland.agents.hierarchy import SetPointHierarchy

    backward = [Detection.BACKWARD] * 6 + [Detection.TRIGGER]
    hierarchy = HierarchicalLandingAgent(
        _ScriptPerTry([Detection.TRIGGER], backward), Scripted([Descent.DESCEND])
    )
    agent = SetPointHierarchy(hierarchy, **agent_kwargs)
    trace, info, terminated = _run(agent, env, _above_pad(env, dx=6.0, height=4.0), steps)
    return agent, trace, info, terminated


def test_a_go_around_climbs_clear_and_tries_again_from_detection():
    """With ``go_arounds`` the first abort is not final: a continuous hierarchy whose first
    trigger came 6 m off the pad (no pad below it to confirm) climbs at full rate
    to ``go_around_height``, starts over in detection with its counts of the first try
    forgotten, and lands on its second try; the same flight without a go-around hovers
    where it aborted and never lands."""
    from deckland.agents.hierarchy import ABORT_REASONS, CLIMB

    env = gym.make("deckland/LandingContinuous-v0", textures="single")

    def flight(**kwargs):
        steps = 480 if kwargs.get("hold_seconds") == 0.5 else 120
        return _missed_first_try(env, steps, **kwargs)

    agent, trace, info, terminated = flight(go_arounds=1, go_around_height=5.0)
    assert terminated and info["success"] and info["touchdown_on_pad"]
    whys = [why for _, why in agent.events]
    assert whys.count("go-around") == 1
    before = whys[: whys.index("go-around")]
    assert before[0] == "trigger" and before[-1].startswith(ABORT_REASONS)
    assert whys[-1] == "land" and agent.go_arounds_flown == 1
    climbs = [height for phase, action, height in trace if np.array_equal(action, CLIMB)]
    assert climbs and max(climbs) < 5.0  # the climb stops once the altimeter reads 5 m
    agent, trace, info, terminated = flight()
    assert not terminated and agent.phase == "abort"
    assert "go-around" not in [why for _, why in agent.events]
    # On short steps the second try's nets see one frame, as at a reset, not the climb's.
    env = gym.make("deckland/LandingContinuous-v0", textures="single", hold_seconds=0.5,
                   settle_seconds=0.0)  # fmt: skip
    agent, trace, info, terminated = flight(go_arounds=1, go_around_height=5.0, hold_seconds=0.5)
    assert terminated and info["success"] and agent.go_arounds_flown == 1
    second = agent.hierarchy.detection.first_frames[1]
    assert all(np.array_equal(frame, second[-1]) for frame in second)


def test_a_go_around_waits_for_a_deck_that_heaves_no_more_than_its_spread():
    """With ``go_around_spread`` an abort goes around only where the follower's heave timer
    measured the deck's spread no larger when the abort came: over a still pad the same
    flight as without it goes around and lands; where the timer reads a rough deck the abort
    stands, and with ``abort_climb_to`` the drone climbs there and hovers."""
    from deckland.agents.hierarchy import SetPointHierarchy

    env = gym.make("deckland/LandingContinuous-v0", textures="single", hold_seconds=0.5,
                   settle_seconds=0.0)  # fmt: skip

    def flight(timer, **kwargs):
        return _missed_first_try(
            env, 480, hold_seconds=0.5, follower=DeckFollower(timer), go_arounds=1,
            go_around_height=5.0, go_around_spread=0.3, **kwargs,
        )  # fmt: skip

    agent, _, info, terminated = flight(HeaveTimer())
    assert terminated and info["success"] and agent.go_arounds_flown == 1
    agent, trace, info, terminated = flight(RoughDeck())
    assert not terminated and agent.phase == "abort" and agent.go_arounds_flown == 0
    assert max(height for *_, height in trace) < 4.5  # it hovered where it aborted
    agent, trace, info, terminated = flight(RoughDeck(), abort_climb_to=5.0)
    assert not terminated and agent.go_arounds_flown == 0
    assert 5.0 <= trace[-1][2] < 7.0  # waved off to 5 m, and no second try from there
    with pytest.raises(ValueError, match="follower"):
        SetPointHierarchy(
            HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND])),
            go_arounds=1,
            go_around_spread=0.3,
        )


def test_a_go_around_starts_a_fresh_try_and_a_new_episode_forgets_the_go_arounds():
    """``go_around`` forgets what the aborted try used up or saw (its corrections,
    re-acquisitions, confirmation, timed touchdown) but keeps the height and the events;
    a reset starts the next episode with every go-around left."""
    from deckland.agents.hierarchy import SetPointHierarchy

    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    agent = SetPointHierarchy(hierarchy, go_arounds=1)
    hierarchy.height = 2.4
    hierarchy.phase = "abort"
    used = {"corrections": 4, "reacquisitions": 2, "unconfirmed": 3, "waits": 5, "unseen": 6}
    for name, value in {**used, "confirmed": True, "lowered": True}.items():
        setattr(hierarchy, name, value)
    hierarchy.go_around()
    assert hierarchy.phase == "detection" and hierarchy.events[-1][1] == "go-around"
    assert all(getattr(hierarchy, name) == 0 for name in used)
    assert not hierarchy.confirmed and not hierarchy.lowered and hierarchy.height == 2.4
    agent.go_arounds_flown, agent.abort_goes_around = 1, True
    agent.reset()
    assert agent.go_arounds_flown == 0 and agent.abort_goes_around is None
    # From the descent: the descent net starts over and plays the new try's first step.
    descending = SetPointHierarchy(hierarchy, go_arounds=1, go_around_phase="descent")
    hierarchy.phase, hierarchy.height, hierarchy.corrections = "abort", 6.0, 4
    hierarchy.descent.k = hierarchy.detection.k = 5
    descending._go_around(np.zeros((4, 84, 84), np.uint8))
    assert hierarchy.phase == "descent" and hierarchy.corrections == 0
    assert hierarchy.events[-1][1] == "go-around" and hierarchy.descent.k == 0
    assert hierarchy.act(np.zeros((4, 84, 84), np.uint8)) == Landing.DESCEND
    assert hierarchy.descent.k == 1 and hierarchy.detection.k == 5


def test_a_go_around_is_refused_a_negative_count_and_needs_an_abort():
    from deckland.agents.hierarchy import SetPointHierarchy

    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    with pytest.raises(ValueError, match="go_arounds"):
        SetPointHierarchy(hierarchy, go_arounds=-1)
    with pytest.raises(ValueError, match="go_around_height"):
        SetPointHierarchy(hierarchy, go_arounds=1, go_around_height=float("nan"))
    with pytest.raises(ValueError, match="give go_arounds=1"):
        SetPointHierarchy(hierarchy, go_around_spread=0.4)
    with pytest.raises(ValueError, match="abort_climb_to"):
        SetPointHierarchy(hierarchy, abort_climb_to=float("nan"))
    with pytest.raises(RuntimeError, match="follows an abort"):
        hierarchy.go_around()
    with pytest.raises(ValueError, match="go_around_phase='touchdown': use one of detection"):
        SetPointHierarchy(hierarchy, go_arounds=1, go_around_phase="touchdown")
    with pytest.raises(ValueError, match="go_around_phase shapes the go-arounds: give go_arounds"):
        SetPointHierarchy(hierarchy, go_around_phase="descent")
    hierarchy.phase = "abort"
    with pytest.raises(ValueError, match="from detection or descent, not 'touchdown'"):
        hierarchy.go_around("touchdown")


class FixesFirst:
    """The ring detector's fix in its first ``calls`` calls only."""

    def __init__(self, detector, calls):
        self.detector, self.left = detector, calls

    def offset(self, frame, height):
        self.left -= 1
        return self.detector.offset(frame, height) if self.left >= 0 else None


def _touchdown_agent(**agent_kwargs):
    """A continuous hierarchy on the short step with a follower, and its env."""
    from deckland.agents.hierarchy import SetPointHierarchy

    env = gym.make("deckland/LandingContinuous-v0", textures="single", hold_seconds=0.5,
                   settle_seconds=0.0)  # fmt: skip
    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    agent_kwargs.setdefault("follower", DeckFollower())
    agent = SetPointHierarchy(hierarchy, hold_seconds=0.5, **agent_kwargs)
    return agent, env


def _touchdown_flight(dx: float, steps: int = 60, **agent_kwargs):
    """That hierarchy's flight from 2.4 m, ``dx`` m behind the pad (at the touchdown height
    at once): the agent, its set-points, the last info and whether it touched down."""
    agent, env = _touchdown_agent(**agent_kwargs)
    trace, info, terminated = _run(agent, env, _above_pad(env, dx=-dx, height=2.4), steps)
    return agent, trace, info, terminated


def test_the_closed_loop_centring_steers_onto_the_pad_at_the_touchdown_height():
    """With ``centre_seconds`` the touchdown's centring is flown one short step at a time:
    0.8 m behind the pad (outside ``land_within``) the drone steers forward while it keeps
    its height, then starts the last descent and lands near the pad's centre; the
    hierarchy's own touchdown instead makes its ~1 m move, a held macro set-point."""
    agent, trace, info, terminated = _touchdown_flight(0.8, centre_seconds=15.0)
    assert terminated and info["success"] and abs(info["touchdown_offset"][0]) < 0.3
    centring = [(action, height) for phase, action, height in trace if phase == "touchdown"]
    assert len(centring) >= 2 and all(a[0] > 0 for a, _ in centring)
    assert all(abs(h - 2.4) < 0.2 for _, h in centring)  # it held the touchdown height
    assert [why for _, why in agent.events].count("land") == 1
    assert agent.events[-1][1] == "land"
    # Centred at once, the hierarchy's own land starts the last descent, as without it.
    centred, *_ = _touchdown_flight(0.2, steps=2, centre_seconds=15.0)
    assert centred.phase == "final descent" and not centred.closed_loop
    assert [why for _, why in centred.events].count("land") == 1
    # Twice the centring rate, twice the first lateral set-point (0.45 of 0.8 m per second).
    assert centring[0][0][0] == pytest.approx(0.45 * 0.8, abs=0.05)
    _, faster, *_ = _touchdown_flight(0.8, steps=1, centre_seconds=15.0, centring_rate=0.9)
    assert faster[0][1][0] == pytest.approx(2 * centring[0][0][0], rel=1e-5)
    forward = agent.setpoints[Landing.FORWARD]
    agent, trace, *_ = _touchdown_flight(0.8, steps=8)
    assert any(np.array_equal(action, forward) for _, action, _ in trace)


def test_the_closed_loop_centring_hands_a_lost_fix_back_and_aborts_past_its_time():
    """The closed loop flies only on a fix: over bare ground the hierarchy's own touchdown
    looks three times and aborts, as without it; a fix lost mid-centring hands the
    touchdown back to the hierarchy's steps (its networks' frames started over); and a
    pad not centred on within ``centre_seconds`` aborts the try."""
    closed, trace, _, terminated = _touchdown_flight(6.0, steps=40, centre_seconds=15.0)
    plain, plain_trace, *_ = _touchdown_flight(6.0, steps=40)
    assert not terminated and closed.phase == "abort"
    assert closed.events == plain.events
    assert closed.events[-1][1] == "marker not confirmed at touchdown"
    pairs = zip(trace, plain_trace, strict=True)
    assert all(np.array_equal(a, b) for (_, a, _), (_, b, _) in pairs)

    agent, env = _touchdown_agent(centre_seconds=15.0)
    agent.hierarchy.touchdown = FixesFirst(agent.hierarchy.touchdown, 2)
    obs, info = env.reset(seed=0, options=_above_pad(env, dx=-0.8, height=2.4))
    agent.reset()
    agent.observe(agent_view(info, agent))
    first = agent.act(obs)  # the hierarchy's fix, and the closed loop's first set-point
    assert agent.closed_loop and first[0] > 0
    obs, *_ = env.step(first)
    assert np.array_equal(agent.act(obs), np.zeros(4, np.float32))  # no fix: handed back
    assert not agent.closed_loop and np.all(agent.stack == obs[-1])
    obs, *_ = env.step(np.zeros(4, np.float32))
    agent.act(obs)  # the hierarchy's own step: its first look without the pad
    assert agent.hierarchy.unconfirmed == 1 and not agent.closed_loop
    closed, _, _, terminated = _touchdown_flight(0.8, steps=10, centre_seconds=0.5)
    assert not terminated and closed.events[-1][1] == "not centred: centring timed out"
    # A go-around's try gets the whole centring time again: one closed-loop set-point each.
    agent, trace, *_ = _touchdown_flight(
        0.8, steps=160, centre_seconds=0.5, go_arounds=1, go_around_height=5.0
    )
    whys = [why for _, why in agent.events]
    assert whys.count("not centred: centring timed out") == 2 and "go-around" in whys
    forward = agent.setpoints[Landing.FORWARD]
    steered = [a for phase, a, _ in trace if phase == "touchdown" and a[0] > 0]
    assert len([a for a in steered if not np.array_equal(a, forward)]) == 2


def test_the_closed_loop_centring_flies_only_over_a_deck_that_heaves_no_more_than_its_spread():
    """With ``centre_spread`` the closed loop takes over only where the follower's heave
    timer reads the deck's spread no larger: over a still pad it centres as without the
    gate; where the timer reads a rough deck the hierarchy's own ~1 m move is flown."""
    calm, trace, *_ = _touchdown_flight(0.8, steps=1, centre_seconds=15.0, centre_spread=0.3)
    _, ungated, *_ = _touchdown_flight(0.8, steps=1, centre_seconds=15.0)
    assert calm.closed_loop and np.array_equal(trace[0][1], ungated[0][1])
    rough, trace, *_ = _touchdown_flight(
        0.8, steps=1, centre_seconds=15.0, centre_spread=0.3, follower=DeckFollower(RoughDeck())
    )
    assert not rough.closed_loop
    assert np.array_equal(trace[0][1], rough.setpoints[Landing.FORWARD])


def test_the_closed_loop_descent_centres_before_it_descends_and_hands_on_to_the_touchdown():
    """With ``closed_descent_below`` the descent below that height is flown closed loop on
    the ring detector's fix: 0.8 m behind the pad at 4 m, the drone steers forward at its
    height, descends once the fix is within ``land_within``, and at the touchdown height
    goes on to the last descent, landing near the pad's centre. Without it the descent
    net's steps come down off the pad's centre and the touchdown's centring moves there.
    Over bare ground it never takes over; a frame without a fix, or the touchdown height,
    hands the descent back to the hierarchy."""
    start = {"centre_seconds": 15.0, "closed_descent_below": 5.0}
    agent, env = _touchdown_agent(**start)
    trace, info, terminated = _run(agent, env, _above_pad(env, dx=-0.8, height=4.0), 60)
    assert terminated and info["success"] and abs(info["touchdown_offset"][0]) < 0.3
    whys = [why for _, why in agent.events]
    assert whys == ["trigger", "closed-loop descent", "touchdown height", "land"]
    assert agent.hierarchy.confirmed  # its fixes below 3 m confirmed the pad
    closed = [(a, h) for phase, a, h in trace if phase == "descent" and a[0] > 0]
    assert abs(closed[0][0][2]) < 0.1 and closed[0][1] > 2.9  # off the pad: it holds
    assert any(a[2] < -0.3 for a, _ in closed)  # centred: it descends, still steering
    plain, env = _touchdown_agent(centre_seconds=15.0)
    plain_trace, *_ = _run(plain, env, _above_pad(env, dx=-0.8, height=4.0), 60)
    steered = [h for _, a, h in plain_trace if a[0] > 0]
    assert steered and max(steered) < 2.6  # only the touchdown's closed loop centred it
    bare, env = _touchdown_agent(**start)
    _run(bare, env, _above_pad(env, dx=6.0, height=4.0), 40)
    assert "closed-loop descent" not in [why for _, why in bare.events]
    lost, env = _touchdown_agent(**start)
    lost.hierarchy.touchdown = FixesFirst(lost.hierarchy.touchdown, 2)
    trace, *_ = _run(lost, env, _above_pad(env, dx=-0.8, height=4.0), 16)
    actions = [a for _, a, _ in trace]
    first = next(k for k, a in enumerate(actions) if a[0] > 0)  # the closed loop's
    descend = lost.setpoints[Landing.DESCEND]
    assert actions[first + 1][0] > 0 and not actions[first + 2].any()  # fixes, then none
    assert np.array_equal(actions[first + 3], descend)  # the descent net's step again
    assert [why for _, why in lost.events].count("closed-loop descent") == 1


def test_a_shorter_descend_settle_brings_the_drone_to_the_touchdown_height_sooner():
    """With ``descend_settle_seconds`` 0 the descent's descend steps are flown back to back,
    without the settle's hovers between them, and the drone reaches the touchdown height
    in fewer of the env's steps; the other steps keep their settle."""

    def descent(**kwargs):
        agent, env = _touchdown_agent(**kwargs)
        trace, *_ = _run(agent, env, _above_pad(env, height=6.0), 60)
        reached = next(k for k, (phase, *_) in enumerate(trace) if phase != "descent")
        return agent, [a for _, a, _ in trace[:reached]]

    settled, slow = descent()
    brisk, fast = descent(descend_settle_seconds=0.0)
    descend = brisk.setpoints[Landing.DESCEND]
    assert len(fast) < len(slow) - 8
    assert all(np.array_equal(a, descend) for a in fast[1:])  # after the trigger's step
    assert sum(not a.any() for a in slow) >= 8 and brisk.hovers == settled.hovers == 4
    with pytest.raises(ValueError, match="descend_settle_seconds=0.7 must be whole short steps"):
        _touchdown_agent(descend_settle_seconds=0.7)


def test_the_shorter_descend_settle_above_a_height_keeps_the_settle_below_it():
    """With ``descend_settle_above`` the descend steps begun above that height are flown
    back to back, and the ones begun lower keep the settle's hovers: from 6 m with the
    cut above 4 m, no hover comes before the altimeter reads 4 m, and the settle's four
    hovers follow each descend step after it."""
    agent, env = _touchdown_agent(descend_settle_seconds=0.0, descend_settle_above=4.0)
    trace, *_ = _run(agent, env, _above_pad(env, height=6.0), 60)
    descent = [(a, h) for phase, a, h in trace if phase == "descent"][1:]  # after the trigger
    high = [a for a, h in descent if h > 4.3]
    assert high and all(a.any() for a in high)
    low = [k for k, (a, h) in enumerate(descent) if h < 3.7]
    steps_low = [k for k in low if descent[k][0].any() and not descent[k + 1][0].any()]
    assert steps_low  # each descend step down there ends in the settle's hovers
    for k in steps_low:
        following = descent[k + 1 : k + 1 + agent.hovers]
        assert len(following) == agent.hovers and not any(a.any() for a, _ in following)
    with pytest.raises(ValueError, match="give descend_settle_seconds too"):
        _touchdown_agent(descend_settle_above=4.0)


def test_a_descend_step_is_cut_where_the_altimeter_reads_the_descend_floor():
    """From 2.9 m a descend step's 1 m carries the drone past the touchdown height, blind
    to the deck below; with ``descend_floor`` 2.5 no descend set-point is flown once the
    altimeter reads 2.5 m or less, the rest of the step keeps the drone there, and the
    touchdown starts from about that height."""
    for floor in (None, 2.5):
        agent, env = _touchdown_agent(descend_floor=floor)
        trace, *_ = _run(agent, env, _above_pad(env, height=2.9), 12)
        descent = [(a, agent_height) for phase, a, agent_height in trace if phase == "descent"]
        low = [a[2] for a, h in descent if h <= 2.5]
        assert low  # the step reaches 2.5 m before it ends
        touchdown = [h for phase, _, h in trace if phase not in ("detection", "descent")]
        if floor is None:
            assert min(low) == -1.0
        else:
            assert min(low) > -0.2 and min(h for _, h in descent) > 2.2, descent
            assert abs(touchdown[0] - floor) < 0.15, touchdown[:3]
    from deckland.agents.hierarchy import SetPointHierarchy

    with pytest.raises(ValueError, match="descend_floor must be"):
        _touchdown_agent(descend_floor=0.0)
    with pytest.raises(ValueError, match="never reaches: give at most 2.5"):
        _touchdown_agent(descend_floor=3.0)
    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    with pytest.raises(ValueError, match="descend_floor cuts a step short"):
        SetPointHierarchy(hierarchy, descend_floor=2.5)


def test_the_reckoned_last_descent_lands_nearer_the_centre_in_gusts():
    """Below about 1.2 m in a gusty 6 m/s the ring detector loses the pad while a gust
    carries the drone off; with ``reckoned_frames`` the last descent steers on the last fix
    carried on by the optical flow, and over a dozen gusts from the pad's centre at 1.6 m
    it touches down nearer the centre than the last descent that steers nowhere."""
    from deckland.agents.hierarchy import SetPointHierarchy

    env = gym.make("deckland/LandingContinuous-v0", textures="single", hold_seconds=0.5,
                   settle_seconds=0.0, wind=6.0, aerodynamics=True, gimbal=True)  # fmt: skip
    errors = {}
    for reckoned in (None, 8):
        hierarchy = HierarchicalLandingAgent(
            Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND])
        )
        agent = SetPointHierarchy(
            hierarchy, hold_seconds=0.5, follower=DeckFollower(), reckoned_frames=reckoned
        )
        errors[reckoned] = []
        for seed in range(12):
            obs, info = env.reset(seed=seed, options=_above_pad(env, height=1.6))
            agent.reset()
            agent.observe(agent_view(info, agent))
            agent.enter_final_descent()
            for _ in range(30):
                obs, _, terminated, _, info = env.step(agent.act(obs))
                agent.observe(agent_view(info, agent))
                if terminated:
                    break
            errors[reckoned].append(np.hypot(*info["touchdown_offset"]))
    assert np.mean(errors[8]) < np.mean(errors[None]) - 0.08, errors


def test_the_last_descent_holds_its_height_while_the_fix_is_off_by_more_than_descent_within():
    """With ``descent_within`` the last descent, entered 0.4 m off the pad (inside
    ``land_within``), first steers there at its height, then descends and lands centred;
    without it, it descends from the first set-point."""
    agent, trace, info, terminated = _touchdown_flight(0.4, descent_within=0.2)
    assert terminated and info["success"] and abs(info["touchdown_offset"][0]) < 0.3
    held = [a for phase, a, _ in trace if phase == "final descent"]
    assert held[0][0] > 0 and abs(held[0][2]) < 0.1 and min(a[2] for a in held) < -0.3
    agent, trace, *_ = _touchdown_flight(0.4, steps=3)
    assert trace[0][1][2] < -0.3


def test_the_closed_loop_touchdown_options_are_checked():
    from deckland.agents.hierarchy import SetPointHierarchy

    hierarchy = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]))
    with pytest.raises(ValueError, match="short step"):
        SetPointHierarchy(hierarchy, centre_seconds=15.0)
    for bad in ({"centre_seconds": 0.0}, {"centring_rate": float("nan")},
                {"descent_within": -0.1}):  # fmt: skip
        with pytest.raises(ValueError, match=next(iter(bad))):
            SetPointHierarchy(hierarchy, hold_seconds=0.5, **bad)
    with pytest.raises(ValueError, match="overshoots the pad: give at most 2"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, centring_rate=3.0)
    with pytest.raises(ValueError, match="land_within=0.5 m; give less"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, descent_within=0.5)
    with pytest.raises(ValueError, match="give centre_seconds too"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, centre_spread=0.3)
    with pytest.raises(ValueError, match="give follower=DeckFollower"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, centre_seconds=15.0, centre_spread=0.3)
    with pytest.raises(ValueError, match="closed_descent_below.*give centre_seconds too"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, closed_descent_below=5.0)
    with pytest.raises(ValueError, match="reckoned_frames follows the pad from frame to frame"):
        SetPointHierarchy(hierarchy, reckoned_frames=8)
    with pytest.raises(ValueError, match="reckoned_frames must be >= 1"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, reckoned_frames=0)
    with pytest.raises(ValueError, match="close_range_below measures the reckoned offset afresh"):
        SetPointHierarchy(hierarchy, hold_seconds=0.5, close_range_below=1.0)
    closer = SetPointHierarchy(
        hierarchy, hold_seconds=0.5, reckoned_frames=8, close_range_below=0.8
    )
    assert closer.tracker.close_range is not None and closer.tracker.close_below == 0.8
    closed = {"hold_seconds": 0.5, "centre_seconds": 15.0}
    with pytest.raises(ValueError, match="flies no descent: the touchdown starts at 2.5 m"):
        SetPointHierarchy(hierarchy, closed_descent_below=2.5, **closed)
    with pytest.raises(ValueError, match="closed_descent_below"):
        SetPointHierarchy(hierarchy, closed_descent_below=float("nan"), **closed)
    hierarchy.abort("a test")
    with pytest.raises(RuntimeError, match="already aborted"):
        hierarchy.abort("a test")


def _readings(height: float, echoes: int, rows: int = 80) -> dict:
    """Sensor readings at ``height`` with the range finder's last ``echoes`` of ``rows``
    10-Hz readings echoing and the rest without an echo."""
    ranges = np.full(rows, np.inf)
    ranges[rows - echoes :] = height
    history = np.column_stack([np.arange(rows) * 0.1, ranges, np.zeros(rows)])
    return {"range": ranges[-1], "baro_altitude": height, "range_history": history}


def _first_descent_action(height: float, echoes: int, descent=Descent.DESCEND, **kwargs):
    agent = HierarchicalLandingAgent(Scripted([Detection.TRIGGER]), Scripted([descent]), **kwargs)
    agent.reset()
    agent.observe(_readings(height, echoes))
    action = agent.act(np.zeros((4, 8, 8), dtype=np.uint8))
    assert agent.phase == "descent"
    return action


def test_below_blind_below_a_descent_with_no_echo_beneath_it_hovers_instead():
    # 4 m by the barometer with no echo: a drone tilted hard into the wind over the waves.
    assert _first_descent_action(4.0, 0, blind_below=5.0) == Landing.STOP
    # An echo now and then (3 of the last 2 s's 21 readings) is not enough ...
    assert _first_descent_action(4.0, 3, blind_below=5.0) == Landing.STOP
    # ... a range finder that echoes in most of them is, and the descent goes on.
    assert _first_descent_action(4.0, 15, blind_below=5.0) == Landing.DESCEND
    # Above the guard's height no echo is the range finder's reach, not a blind descent.
    assert _first_descent_action(7.0, 0, blind_below=5.0) == Landing.DESCEND
    # The guard holds descend steps only: the descent net still centres, and off it descends.
    assert _first_descent_action(4.0, 0, descent=Descent.LEFT, blind_below=5.0) == Landing.LEFT
    assert _first_descent_action(4.0, 0) == Landing.DESCEND
    with pytest.raises(ValueError, match="blind_below"):
        HierarchicalLandingAgent(Scripted([0]), Scripted([0]), blind_below=float("nan"))
    # Under the touchdown height the descent is over: a guard there would guard nothing.
    with pytest.raises(ValueError, match="blind_below=2.0 guards the descent.*set it higher"):
        HierarchicalLandingAgent(Scripted([0]), Scripted([0]), blind_below=2.0)


def test_the_blind_descent_guard_counts_no_reading_yet_as_no_echo_and_lets_go_on_an_echo():
    agent = HierarchicalLandingAgent(
        Scripted([Detection.TRIGGER]), Scripted([Descent.DESCEND]), blind_below=5.0
    )
    agent.reset()
    readings = _readings(4.0, 0)
    readings["range_history"][:] = (-np.inf, np.inf, 0.0)  # rows before any reading
    agent.observe(readings)
    assert agent.echo_share == 0.0
    frame = np.zeros((4, 8, 8), dtype=np.uint8)
    assert agent.act(frame) == Landing.STOP
    # The hover is no latch: with the echoes back the same descent descends.
    agent.observe(_readings(4.0, 80))
    assert agent.echo_share == 1.0 and agent.act(frame) == Landing.DESCEND


def test_after_max_blind_holds_blind_steps_in_a_row_the_descent_aborts_to_climb_clear():
    agent = HierarchicalLandingAgent(
        Scripted([Detection.TRIGGER]),
        Scripted([Descent.DESCEND]),
        blind_below=5.0,
        max_blind_holds=3,
    )
    agent.reset()
    frame = np.zeros((4, 8, 8), dtype=np.uint8)
    agent.observe(_readings(4.0, 0))
    assert [agent.act(frame) for _ in range(2)] == [Landing.STOP] * 2
    # An echoed step between starts the count over: holds in a row, not in all.
    agent.observe(_readings(4.0, 80))
    assert agent.act(frame) == Landing.DESCEND
    agent.observe(_readings(4.0, 0))
    assert [agent.act(frame) for _ in range(2)] == [Landing.STOP] * 2
    assert agent.phase == "descent"
    assert agent.act(frame) == Landing.STOP and agent.phase == "abort"
    # The descent net's moves between held descends count too: blind steps, not holds.
    moving = HierarchicalLandingAgent(
        Scripted([Detection.TRIGGER]),
        Scripted([Descent.LEFT, Descent.DESCEND] * 3),
        blind_below=5.0,
        max_blind_holds=3,
    )
    moving.reset()
    moving.observe(_readings(4.0, 0))
    assert [moving.act(frame) for _ in range(3)] == [Landing.LEFT, Landing.STOP, Landing.STOP]
    assert moving.phase == "abort"
    assert agent.events[-1][1] == "range finder blind"
    with pytest.raises(ValueError, match="max_blind_holds counts blind_below's holds"):
        HierarchicalLandingAgent(Scripted([0]), Scripted([0]), max_blind_holds=3)
