"""How a continuous-landing agent's flights end, flight by flight, on the validation split:
for each episode of one sea landing test, how it ended (landed, a touchdown that failed,
or the time-out), its lowest and last height over the deck, its last and closest
distance from the pad, and where on the deck it came down. The time-outs' last ten steps
show where the drone went. With a train-sb3 CONFIG, each failed touchdown's last three
steps show, beside the agent's vertical set-point, the label that CONFIG's expert (timed
to the heave if it says so) would have given there: whether a policy failed its labels
or the labels failed it.

Usage: python scripts/continuous_flights.py AGENT EPISODES TEST [CONFIG]
  e.g. python scripts/continuous_flights.py ppo-marine 25 0   (TEST: the index of the
  sea landing test, 0 = sea state 0 in calm air)
"""

import sys

import gymnasium as gym
import numpy as np

from deckland.agents.factory import make_agent
from deckland.bench.suites import SPLITS, split_suites
from deckland.envs.base import agent_view
from deckland.envs.tasks import TASKS
from deckland.training.sb3 import config_from_file, expert_labels


def main(name: str, episodes: int, test_index: int, config_path: str | None = None) -> None:
    config = config_from_file(config_path) if config_path else None
    env_id = TASKS["continuous"].env_id
    test = split_suites("validation")["sea-landing"][test_index]
    env, agent = gym.make(env_id, **test.kwargs), make_agent(name, env_id)
    print(f"{name} on {test.name} (validation)")
    for k in range(episodes):
        seed = SPLITS["validation"] + k
        obs, info = env.reset(seed=seed)
        agent.reset()
        agent.observe(agent_view(info, agent))
        heights, distances, steps = [], [], []
        while True:
            action = agent.act(obs)
            if config is not None:
                labels = expert_labels(env.unwrapped.core, np.array([0]), **config.expert_settings)
                up = float(labels[0, 2])
                steps.append((round(info["height_above_deck"], 1), round(float(action[2]), 2), up))
            obs, _, terminated, truncated, info = env.step(action)
            agent.observe(agent_view(info, agent))
            heights.append(info["height_above_deck"])
            distances.append(float(np.hypot(*info["offset"][:2])))
            if terminated or truncated:
                break
        ending = "landed" if info["success"] else "touchdown" if terminated else "time-out"
        line = (
            f"{seed} {ending:9s} steps {len(heights):2d}  height lowest {min(heights):4.1f}"
            f" last {heights[-1]:4.1f}  distance closest {min(distances):4.1f}"
            f" last {distances[-1]:4.1f}"
        )
        if ending != "time-out":
            # The deck moves under a drone at rest on it: where it came down is what counts.
            x, y = info["touchdown_offset"]
            line += f"  came down at ({x:+.2f}, {y:+.2f}) m on the deck"
        if ending == "touchdown" and config is not None:
            line += f"  impact {info['impact_speed']:.2f} m/s"
            line += f"  last three (height, agent's up, expert's up) {steps[-3:]}"
        if ending == "time-out":
            line += f"  last ten heights {np.round(heights[-10:], 1).tolist()}"
            line += f" distances {np.round(distances[-10:], 1).tolist()}"
        print(line, flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), *sys.argv[4:5])
