"""Evaluation: the Wilson and paired-difference intervals by hand, summarise's figures,
evaluate's same cases for every agent."""

import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.base import RandomAgent
from deckland.envs.tasks import TASKS
from deckland.evaluation import (
    evaluate,
    paired_difference_interval,
    summarise,
    wilson_interval,
)


def test_wilson_interval_matches_hand_computed_values():
    # 83 of 100: centre (0.83 + 1.96²/200) / (1 + 1.96²/100) = 0.8178, half-width 0.0733.
    low, high = wilson_interval(83, 100)
    assert low == pytest.approx(0.7445, abs=5e-4) and high == pytest.approx(0.8911, abs=5e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert 0.0 < wilson_interval(10, 10)[0] < 1.0  # never empty at the edges
    with pytest.raises(ValueError, match="successes <= trials"):
        wilson_interval(5, 4)


def test_paired_difference_interval_matches_hand_computed_values():
    # Differences 0, 1, 0, 1: mean 0.5, sample sd sqrt(1/3), half-width 1.96 sqrt(1/3) / 2.
    mean, low, high = paired_difference_interval([1, 0, 1, 0], [1, 1, 1, 1])
    assert mean == 0.5 and low == pytest.approx(-0.0658, abs=5e-4)
    assert high == pytest.approx(1.0658, abs=5e-4)
    # The known limit: with no episode where the two differ the width is zero.
    assert paired_difference_interval([1, 0, 1], [1, 0, 1]) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="same episodes"):
        paired_difference_interval([1, 0], [1])
    with pytest.raises(ValueError, match="at least two"):
        paired_difference_interval([1], [0])


def test_summarise_by_hand_and_evaluate_repeats_its_cases():
    episodes = [
        {"texture": "grass-1", "success": True, "steps": 4, "off_target": False},
        {"texture": "grass-1", "success": False, "steps": 20, "off_target": False},
        {"texture": "sand-3", "success": True, "steps": 6, "off_target": False},
        {"texture": "sand-3", "success": True, "steps": 8, "off_target": False},
        {"texture": "sand-3", "success": False, "steps": 3, "off_target": True},
    ]
    detection = TASKS["detection"].env_id
    result = summarise(episodes, detection, {"textures": ["grass-1", "sand-3"], "altitude": 20.0})
    assert result["episodes"] == 5 and result["success_rate"] == pytest.approx(0.6)
    assert result["success_ci95"] == pytest.approx(list(wilson_interval(3, 5)))
    assert result["per_texture"] == pytest.approx({"grass-1": 0.5, "sand-3": 2 / 3})
    assert result["std_across_textures"] == pytest.approx(1 / 12)
    assert result["mean_steps_to_success"] == pytest.approx(6.0)
    assert result["off_target_ends"] == 1
    # Env arguments that are not plain numbers or names are written as text.
    assert result["env_kwargs"] == {"textures": "['grass-1', 'sand-3']", "altitude": 20.0}
    with pytest.raises(ValueError, match="no episodes"):
        summarise([], detection)
    n = TASKS["detection"].n_actions
    first = evaluate(RandomAgent(n, seed=1), detection, 3, seed=5, progress=False, textures="test")
    again = evaluate(RandomAgent(n, seed=1), detection, 3, seed=5, progress=False, textures="test")
    assert first == again and first["episodes"] == 3 and first["env"] == detection
    assert first["env_kwargs"] == {"textures": "test"}


def test_summarise_reports_how_the_touchdowns_went():
    episodes = [
        {"texture": "a", "success": True, "steps": 20, "off_target": False},  # no touchdown
        {"texture": "a", "success": True, "steps": 25, "off_target": False,
         "impact_speed": 0.5, "touchdown_tilt": 2.0, "touchdown_error": 0.1,
         "touchdown_on_pad": True},
        {"texture": "b", "success": False, "steps": 30, "off_target": True,
         "impact_speed": 1.5, "touchdown_tilt": 4.0, "touchdown_error": 0.3,
         "touchdown_on_pad": True},
    ]  # fmt: skip
    result = summarise(episodes, "deckland/Landing-v0")
    assert result["touchdowns"] == 2
    assert result["mean_impact_speed"] == pytest.approx(1.0)
    assert result["max_impact_speed"] == pytest.approx(1.5)
    assert result["mean_touchdown_tilt"] == pytest.approx(3.0)
    assert result["mean_touchdown_error"] == pytest.approx(0.2)
    assert (result["off_pad"], result["too_hard_or_steep"]) == (0, 1)  # on the pad, too hard
    none = summarise(episodes[:1], "deckland/Landing-v0")
    assert none["touchdowns"] == 0 and none["mean_impact_speed"] is None


class _Peeker:
    """An agent that reads ground truth: evaluation must not let it."""

    def __init__(self, key):
        self.key = key

    def reset(self):
        pass

    def observe(self, readings):
        self.seen = readings[self.key]

    def act(self, observation):
        return 0


def test_evaluation_hands_agents_their_sensors_not_the_ground_truth():
    env_id = TASKS["descent"].env_id
    for truth in ("height_above_deck", "offset", "pad_position", "uav_position"):
        with pytest.raises(KeyError, match="ground truth"):
            evaluate(_Peeker(truth), env_id, 1, progress=False, textures="single")
    for sensor in ("range", "baro_altitude", "range_history"):
        evaluate(_Peeker(sensor), env_id, 1, progress=False, textures="single")
    privileged = _Peeker("offset")
    privileged.privileged = True  # an upper reference, as the expert
    evaluate(privileged, env_id, 1, progress=False, textures="single")


def test_sensor_readings_do_not_hand_out_ground_truth_by_get_either():
    from deckland.envs.base import SensorReadings

    history = [[0.0, 2.0, 0.0]]
    info = {"range": 2.0, "baro_altitude": 2.1, "range_history": history, "offset": [1, 2, 3]}
    readings = SensorReadings(info)
    assert readings.get("range") == 2.0 and "range" in readings
    assert "offset" not in readings
    assert list(readings) == ["range", "baro_altitude", "range_history"]
    with pytest.raises(KeyError, match="ground truth"):
        readings.get("offset")


def test_the_continuous_env_is_evaluated_with_the_random_and_expert_agents():
    """Issue 18, row 7: the fourth env works with the same evaluation as the others; the
    privileged expert lands from 20 m."""
    from deckland.agents.factory import make_agent

    env_id = TASKS["continuous"].env_id
    expert = evaluate(make_agent("expert", env_id), env_id, 4, progress=False, textures="test")
    assert expert["success_rate"] >= 0.75, expert
    assert expert["touchdowns"] == 4 and expert["max_impact_speed"] <= 1.0
    random = evaluate(make_agent("random", env_id, seed=1), env_id, 2, progress=False)
    assert random["episodes"] == 2


class _CountingAgent(RandomAgent):
    """A random agent that counts its moves: none may be made by a mismatched agent."""

    acted = 0

    def act(self, observation):
        type(self).acted += 1
        return super().act(observation)


def test_an_agent_with_other_actions_is_refused_before_its_first_episode():
    """A 5-action agent on the 7-action landing flew and scored 0; a 7-action one on the
    5-action detection ran until it picked action 5."""
    landing, detection = TASKS["landing"].env_id, TASKS["detection"].env_id
    with pytest.raises(ValueError, match=r"has 5 actions.*Landing-v0 has 7 actions"):
        evaluate(_CountingAgent(5), landing, 2, progress=False, textures="single")
    with pytest.raises(ValueError, match=r"has 7 actions.*LandmarkDetection-v0 has 5"):
        evaluate(_CountingAgent(7), detection, 2, progress=False, textures="single")
    assert _CountingAgent.acted == 0


@pytest.mark.parametrize(
    "kwargs, says",
    [({"episodes": 0}, "episodes must be >= 1"), ({"seed": -1}, "seed must be >= 0")],
)
def test_evaluate_checks_its_arguments_before_any_work(kwargs, says):
    n = TASKS["detection"].n_actions
    with pytest.raises(ValueError, match=says):
        evaluate(RandomAgent(n), TASKS["detection"].env_id, **{"episodes": 1, **kwargs})
