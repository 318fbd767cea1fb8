"""Agents by name: the built-in names, policies from a module, Stable-Baselines3 models."""

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.ar_tracker import ARTrackerAgent
from deckland.agents.base import RandomAgent
from deckland.agents.expert import ExpertAgent
from deckland.agents.factory import CallableAgent, agent_tasks, hierarchy_sets, make_agent
from deckland.agents.heave import DeckFollower
from deckland.agents.sb3 import SB3Agent
from deckland.classic.detector import PadRingDetector
from deckland.envs.tasks import DISCRETE_TASKS, TASKS, DetectionAction

DETECTION = TASKS["detection"].env_id


class _TriggerPolicy:
    """A policy object as ``module:callable`` returns it: it always triggers."""

    def act(self, observation):
        return np.int64(DetectionAction.TRIGGER)


def test_built_in_names_make_agents_for_the_tasks_they_play():
    landing = TASKS["landing"].env_id
    assert isinstance(make_agent("random", DETECTION), RandomAgent)
    assert make_agent("random", landing).n_actions == TASKS["landing"].n_actions
    assert isinstance(make_agent("expert", DETECTION), ExpertAgent)
    assert isinstance(make_agent("ar-tracker", TASKS["descent"].env_id), ARTrackerAgent)
    with pytest.raises(ValueError, match="the ar-tracker plays"):
        make_agent("ar-tracker", landing)
    with pytest.raises(ValueError, match="unknown agent 'genius'.*ar-tracker"):
        make_agent("genius", DETECTION)
    with pytest.raises(ValueError, match="unknown env"):
        make_agent("random", "deckland/Hover-v0")
    assert agent_tasks("random") == agent_tasks("expert") == tuple(TASKS)  # the Box too
    assert agent_tasks("ar-tracker") == ("detection", "descent")
    assert agent_tasks("hierarchy") == agent_tasks("hierarchy-marine") == ("landing",)
    assert agent_tasks("detection-multi") == ("detection",)  # from the registry


def test_module_callable_names_a_policy_factory():
    agent = make_agent(f"{__name__}:_TriggerPolicy", DETECTION)
    assert isinstance(agent, CallableAgent)
    agent.reset()
    assert agent.act(np.zeros((4, 84, 84), np.uint8)) == DetectionAction.TRIGGER
    with pytest.raises(ValueError, match="cannot import policy"):
        make_agent(f"{__name__}:_NoSuchPolicy", DETECTION)


def test_sb3_dqn_cnn_policy_trains_on_landmark_detection(tmp_path):
    """Interoperability: Stable-Baselines3's DQN trains on a deckland task like on any gym
    env, and its saved model plays as ``sb3:PATH.zip``."""
    sb3 = pytest.importorskip(
        "stable_baselines3",
        reason="stable-baselines3 is not installed (pip install 'deckland[sb3]')",
    )
    env = gym.make(DETECTION, textures="single")
    model = sb3.DQN(
        "CnnPolicy",
        env,
        buffer_size=2_000,
        learning_starts=100,
        train_freq=4,
        batch_size=16,
        target_update_interval=100,
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=300)
    assert model.num_timesteps >= 300 and model._n_updates > 0
    model.save(tmp_path / "dqn")
    loaded = sb3.DQN.load(tmp_path / "dqn", device="cpu")
    obs, _ = env.reset(seed=0)
    action, _ = loaded.predict(obs, deterministic=True)
    assert env.action_space.contains(int(np.asarray(action)))
    agent = make_agent(f"sb3:{tmp_path / 'dqn.zip'}", DETECTION)
    assert isinstance(agent, SB3Agent) and agent.act(obs) == int(np.asarray(action))
    with pytest.raises(ValueError, match="not a Stable-Baselines3 zip"):
        make_agent(f"sb3:{tmp_path / 'absent.zip'}", DETECTION)


CONTINUOUS = TASKS["continuous"].env_id
LANDING = TASKS["landing"].env_id


class _FivePolicy:
    """A ``module:callable`` policy that says it plays five actions."""

    action_space = gym.spaces.Discrete(5)

    def act(self, observation):
        return 0


class _SevenPolicy:
    n_actions = 7

    def act(self, observation):
        return 0


class _SetPointPolicy:
    action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)

    def act(self, observation):
        return np.zeros(4, np.float32)


class _FloatPolicy:
    """Says nothing about its actions, and answers 3.9: the env must see 3.9, not 3."""

    def act(self, observation):
        return np.float64(3.9)


def test_random_and_expert_agents_play_the_continuous_env():
    """Issue 18, row 7: ``'Box' object has no attribute 'n'`` / no expert for it."""
    random = make_agent("random", CONTINUOUS, seed=3)
    action = random.act(np.zeros((4, 84, 84), np.uint8))
    assert action.shape == (4,) and action.dtype == np.float32
    assert np.all(np.abs(action) <= 1.0)
    assert np.array_equal(make_agent("random", CONTINUOUS, seed=3).act(None), action)
    expert = make_agent("expert", CONTINUOUS)
    assert isinstance(expert, ExpertAgent) and expert.task == "continuous"
    assert agent_tasks("expert") == agent_tasks("random")


def test_a_hierarchy_flies_over_each_shipped_pair_of_networks_and_no_other():
    from deckland.agents.hierarchy import HIERARCHY_SETTINGS, HierarchicalLandingAgent

    assert {"multi", "marine"} <= set(hierarchy_sets())
    landing = TASKS["landing"].env_id
    assert isinstance(make_agent("hierarchy-marine", landing), HierarchicalLandingAgent)
    with pytest.raises(ValueError, match="no shipped detection-lake and descent-lake.*marine"):
        make_agent("hierarchy-lake", landing)
    # Each set also flies with its touchdown timed to the heave, on its own networks.
    for name, models in (("hierarchy-timed", "multi"), ("hierarchy-marine-timed", "marine")):
        timed, untimed = make_agent(name, landing), make_agent(name.removesuffix("-timed"), landing)
        assert timed.heave is not None and untimed.heave is None
        settings = HIERARCHY_SETTINGS[models]
        assert timed.lost_after == untimed.lost_after == settings.lost_after
    with pytest.raises(ValueError, match="no shipped detection-lake"):
        make_agent("hierarchy-lake-timed", landing)
    # And on the continuous landing, with its final descent closed loop.
    from deckland.agents.hierarchy import SetPointHierarchy

    for name in ("hierarchy-marine-continuous", "hierarchy-marine-timed-continuous"):
        agent = make_agent(name, CONTINUOUS)
        assert isinstance(agent, SetPointHierarchy) and agent_tasks(name) == ("continuous",)
        assert (agent.hierarchy.heave is not None) == ("timed" in name)
    with pytest.raises(ValueError, match=f"plays {CONTINUOUS}, not {landing}"):
        make_agent("hierarchy-marine-continuous", landing)
    # -following: the same on the short step, its last descent following the deck.
    following = make_agent("hierarchy-marine-following", CONTINUOUS)
    assert agent_tasks("hierarchy-marine-following") == ("continuous",)
    assert following.follower is not None and following.repeats == 4
    assert following.control == {"hold_seconds": 0.5, "settle_seconds": 0.0}
    # Its aborts climb clear, and over a deck heaving no more than at sea state 5 they go around.
    from deckland.agents import hierarchy as flown

    assert following.go_arounds == flown.FOLLOWING_GO_AROUNDS > 0
    assert following.go_around_spread == flown.FOLLOWING_GO_AROUND_SPREAD
    # It goes around over decks up to sea state 5's, and centres closed loop over calmer ones.
    assert flown.FOLLOWING_CENTRE_SPREAD < flown.FOLLOWING_GO_AROUND_SPREAD == 0.9
    assert following.abort_climb_to == following.go_around_height
    assert following.go_around_height == flown.FOLLOWING_GO_AROUND_HEIGHT
    # Over a deck that heaves little its touchdown is centred closed loop.
    assert following.centre_seconds == flown.FOLLOWING_CENTRE_SECONDS
    assert following.centring_rate == flown.FOLLOWING_CENTRING_RATE > flown.CENTRING_RATE
    assert following.centre_spread == flown.FOLLOWING_CENTRE_SPREAD
    # Where the ring is lost its last descent steers on the flow-carried last fix.
    assert following.reckoned_frames == flown.FOLLOWING_RECKONED_FRAMES
    # Its last descent closes on the deck more slowly than the follower's default.
    default_closing = DeckFollower().closing_speed
    assert following.follower.closing_speed == flown.FOLLOWING_CLOSING_SPEED < default_closing
    assert following.tracker.detector is following.hierarchy.touchdown
    assert following.closed_descent_below is None and following.go_around_phase == "detection"
    # Over a rough deck it closes at the crests, and climbs back where it has no fix there.
    assert following.follower.crest_spread == flown.FOLLOWING_CREST_SPREAD
    assert following.relocate_lost
    # Over a calm deck it closes fast, and only over one calmer than the centring's gate.
    assert following.follower.calm_closing_speed == flown.FOLLOWING_CALM_CLOSING_SPEED == 0.5
    assert following.follower.calm_spread == flown.FOLLOWING_CALM_SPREAD == 0.2
    assert flown.FOLLOWING_CALM_SPREAD < flown.FOLLOWING_CENTRE_SPREAD
    # Its too-low check reads the follower's deck middle; the closed-loop form has none.
    assert following.low_over_middle and following.hierarchy.deck_timer is following.follower.timer
    # Above 5 m the shipped centring net centres it, in the detection net's place, and its
    # ring search reaches larger pads; the other hierarchies keep the detection net from 12 m.
    settings = HIERARCHY_SETTINGS["marine"]
    assert following.hierarchy.detection_centres_above == settings.following_centres_above == 5.0
    # Under 5 m it descends only over a range finder echo, and climbs clear after 5 blind steps.
    assert following.hierarchy.blind_below == settings.following_blind_below == 5.0
    assert following.hierarchy.max_blind_holds == settings.following_max_blind_holds == 5
    centring = following.hierarchy.centring
    assert centring is not None and centring is not following.hierarchy.detection
    assert settings.following_centring == "centring-marine" and centring.task == "descent"
    assert centring.symmetry == "dihedral"
    assert following.hierarchy.touchdown.scales == settings.following_ring_scales
    assert max(settings.following_ring_scales) > max(PadRingDetector().scales)
    continuous = make_agent("hierarchy-marine-continuous", CONTINUOUS)
    assert continuous.follower is None and continuous.hierarchy.centring is None
    assert continuous.hierarchy.detection_centres_above == settings.detection_centres_above == 12
    assert continuous.hierarchy.deck_timer is None
    assert continuous.hierarchy.blind_below is None and continuous.hierarchy.max_blind_holds is None
    assert continuous.hierarchy.touchdown.scales == PadRingDetector().scales
    with pytest.raises(ValueError, match=f"plays {CONTINUOUS}, not {landing}"):
        make_agent("hierarchy-marine-following", landing)


def test_dqn_models_and_the_hierarchy_are_refused_on_the_continuous_env():
    with pytest.raises(ValueError, match=r"trained for detection.*discrete tasks only"):
        make_agent("detection-multi", CONTINUOUS)
    with pytest.raises(ValueError, match="hierarchy plays deckland/Landing-v0, not " + CONTINUOUS):
        make_agent("hierarchy", CONTINUOUS)


def test_every_agent_kind_is_checked_against_the_task_before_it_plays():
    """Issue 18, rows 10 and 13: the hierarchy ran part of a detection episode before
    "action 5 is not in Discrete(5)"; a 5-action model flew the 7-action landing."""
    with pytest.raises(ValueError, match=f"hierarchy plays deckland/Landing-v0, not {DETECTION}"):
        make_agent("hierarchy", DETECTION)
    with pytest.raises(ValueError, match="hierarchy-marine plays deckland/Landing-v0"):
        make_agent("hierarchy-marine", TASKS["descent"].env_id)
    with pytest.raises(ValueError, match="trained for descent"):
        make_agent("descent-multi", DETECTION)
    with pytest.raises(ValueError, match=r"has 5 actions \(Discrete\(5\)\), but deckland/Landing"):
        make_agent(f"{__name__}:_FivePolicy", LANDING)
    with pytest.raises(ValueError, match=r"has 7 actions.*LandmarkDetection-v0 has 5 actions"):
        make_agent(f"{__name__}:_SevenPolicy", DETECTION)
    with pytest.raises(ValueError, match="has continuous actions"):
        make_agent(f"{__name__}:_SetPointPolicy", LANDING)
    assert make_agent(f"{__name__}:_SevenPolicy", LANDING).act(None) == 0
    assert make_agent(f"{__name__}:_SetPointPolicy", CONTINUOUS).act(None).shape == (4,)
    assert make_agent(f"{__name__}:_FloatPolicy", LANDING).act(None) == 3.9  # not truncated
    # The benchmark runs a policy that declares its actions on the tasks that have them.
    assert agent_tasks(f"{__name__}:_FivePolicy") == ("detection", "descent")
    assert agent_tasks(f"{__name__}:_SetPointPolicy") == ("continuous",)
    assert agent_tasks(f"{__name__}:_FloatPolicy") == DISCRETE_TASKS


def test_a_model_file_with_the_wrong_action_count_is_refused(tmp_path):
    pytest.importorskip("torch", reason="model files need the learn extra")
    from deckland.agents.dqn import QNetwork
    from deckland.agents.serialization import export_model

    path = export_model(QNetwork(5), "landing", tmp_path / "five.safetensors")
    with pytest.raises(ValueError, match=r"5 actions.*7"):
        make_agent(str(path), LANDING)
    detection = export_model(QNetwork(5), "detection", tmp_path / "detection.safetensors")
    with pytest.raises(ValueError, match=f"trained for detection.*not {LANDING}"):
        make_agent(str(detection), LANDING)


def _sb3_model(sb3, env_id, path, algorithm="DQN"):
    """An untrained SB3 model for ``env_id`` (its action space is all these tests read)."""
    env = gym.make(env_id, textures="single")
    if algorithm == "DQN":
        model = sb3.DQN("CnnPolicy", env, buffer_size=100, seed=0, device="cpu")
    else:
        model = sb3.PPO("CnnPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu")
    model.save(path)
    return f"sb3:{path}.zip"


def test_an_sb3_model_with_other_actions_is_refused(tmp_path):
    """Issue 18, row 13: ``bench --agents sb3:detection.zip --suite landing``."""
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
    name = _sb3_model(sb3, DETECTION, tmp_path / "detection")
    with pytest.raises(
        ValueError, match=r"has 5 actions \(Discrete\(5\)\), but .*Landing-v0 has 7"
    ):
        make_agent(name, LANDING)
    with pytest.raises(ValueError, match="has continuous actions"):
        make_agent(name, CONTINUOUS)
    assert agent_tasks(name) == ("detection", "descent")


def test_an_sb3_model_plays_the_continuous_env(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
    name = _sb3_model(sb3, CONTINUOUS, tmp_path / "ppo", algorithm="PPO")
    agent = make_agent(name, CONTINUOUS)
    env = gym.make(CONTINUOUS, textures="single")
    obs, _ = env.reset(seed=0)
    action = agent.act(obs)
    assert action.shape == (4,) and action.dtype == np.float32
    env.step(np.clip(action, -1, 1))
    assert agent_tasks(name) == ("continuous",)
    with pytest.raises(ValueError, match="has continuous actions"):
        make_agent(name, DETECTION)
