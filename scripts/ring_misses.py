"""Where the marine hierarchy's ring detector misses the pad at sea, on the validation
split: every call it makes below 3 m over the twelve sea landing tests in calm air and
6 m/s, with the ground truth beside it (the pad's true offset and height, read here for
the diagnosis only; the agent never sees them). Prints, per height band, the calls made
with the pad's centre within 0.9 m, how many missed it and in which wind, and how far the
agent's height (the range finder's) was from the true one.

Usage: python scripts/ring_misses.py OUT.json EPISODES
  e.g. python scripts/ring_misses.py out.json 20
"""

import json
import sys

import gymnasium as gym
import numpy as np

from deckland.agents.expert import body_offsets
from deckland.agents.factory import make_agent
from deckland.bench.suites import SPLITS, split_suites
from deckland.envs.base import agent_view

BANDS = ((1.0, 1.5), (1.5, 2.0), (2.0, 2.5), (2.5, 3.1))


def flown_calls(test, episodes: int) -> list[dict]:
    agent = make_agent("hierarchy-marine", test.env_id)
    env = gym.make(test.env_id, **test.kwargs)
    detector, calls = agent.touchdown, []
    locate = detector.offset
    for k in range(episodes):
        obs, info = env.reset(seed=SPLITS["validation"] + k)
        agent.reset()
        agent.observe(agent_view(info, agent))
        truth = {"info": info}

        def watched(frame, height, truth=truth, k=k):
            found = locate(frame, height)
            seen = truth["info"]
            calls.append({"test": test.name, "episode": k, "found": found is not None,
                          "score": detector.score, "height": float(height),
                          "true_height": float(seen["height_above_deck"]),
                          "true_offset": body_offsets(seen["offset"], seen["uav_yaw"])[0].tolist(),
                          "wind": test.kwargs["wind"]})  # fmt: skip
            return found

        detector.offset = watched
        while True:
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            truth["info"] = info
            agent.observe(agent_view(info, agent))
            if terminated or truncated:
                break
        detector.offset = locate
    return calls


def main(out: str, episodes: int) -> None:
    tests = [t for t in split_suites("validation")["sea-landing"] if t.kwargs["wind"] in (0, 6)]
    calls = [call for test in tests for call in flown_calls(test, episodes)]
    near = [c for c in calls if np.all(np.abs(c["true_offset"]) < 0.9)]
    print("| height read (m) | calls, pad within 0.9 m | missed | of them in 6 m/s |")
    print("|---|---|---|---|")
    for low, high in BANDS:
        band = [c for c in near if low <= c["height"] < high]
        missed = [c for c in band if not c["found"]]
        windy = sum(c["wind"] > 0 for c in missed)
        print(f"| {low:g}–{high:g} | {len(band)} | {len(missed)} | {windy} |")
    for label, group in (("missed", [c for c in near if not c["found"]]), ("all", near)):
        error = np.percentile([c["height"] - c["true_height"] for c in group], [5, 50, 95])
        print(f"height read minus true, {label}: 5/50/95 % {np.round(error, 2).tolist()} m")
    with open(out, "w") as file:
        json.dump(calls, file)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
