"""The AR-tracker agent: it triggers above the pad and measures offsets with the altimeter."""

import gymnasium as gym
import numpy as np

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.ar_tracker import ARTrackerAgent
from deckland.agents.expert import body_offsets
from deckland.envs.base import agent_view
from deckland.envs.tasks import DetectionAction


def test_ar_tracker_triggers_above_the_pad():
    env = gym.make(
        "deckland/LandmarkDetection-v0", textures=["grass-12"], drift=False, command_noise=False
    )
    agent = ARTrackerAgent("detection")
    obs, _ = env.reset(seed=0, options={"uav_position": [0.2, -0.3, 20.01], "uav_yaw": 0.0})
    assert agent.act(obs) == DetectionAction.TRIGGER
    obs, _ = env.reset(seed=0, options={"uav_position": [3.0, 1.0, 20.01], "uav_yaw": 0.0})
    assert agent.act(obs) == DetectionAction.BACKWARD  # the pad is behind


def test_ar_tracker_descent_measures_offsets_with_the_range_finder():
    env = gym.make("deckland/VerticalDescent-v0", textures=["grass-12"], drift=False)
    agent = ARTrackerAgent("descent")
    for height, dx in ((2.4, 0.6), (8.0, 1.5)):
        obs, info = env.reset(seed=0, options={"uav_position": [dx, 0.3, height], "uav_yaw": 0.0})
        agent.reset()
        agent.observe(agent_view(info, agent))
        measured = agent.offset(obs[-1])
        true = body_offsets(info["offset"], info["uav_yaw"])[0] * [1, -1]  # (forward, right)
        # Within a pixel's ground footprint plus a little (0.04 m at 2.4 m, 0.14 m at 8 m).
        assert measured is not None and np.all(np.abs(measured - true) < 0.25), (measured, true)
