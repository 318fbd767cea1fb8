"""How the marine hierarchy's networks steer on the validation split's sea landings: every
step of every episode with the ground truth beside it (the pad's true body-frame offset
and the drone's true height, read here for the diagnosis only; the agent never sees
them). Prints how many triggers fell outside the detection zone (along either body
axis), and, per height band of the descent, how many of its lateral moves went towards
the pad and how many were the privileged expert's own move, in the landings that held and
in the ones that were lost (the step that triggers counts as detection). OUT.json has
every step, for other cuts.

Usage: python scripts/hierarchy_trace.py OUT.json AGENT EPISODES STATES WINDS
  AGENT: a hierarchy of Landing-v0 (hierarchy, hierarchy-marine, hierarchy-marine-timed)
  e.g. python scripts/hierarchy_trace.py trace.json hierarchy-marine 20 0,1,2,3 0,6
"""

import json
import sys

import gymnasium as gym
import numpy as np

from deckland.agents.expert import body_offsets, expert_actions
from deckland.agents.factory import make_agent
from deckland.agents.hierarchy import HierarchicalLandingAgent
from deckland.bench.suites import SPLITS, sea_landing_tests
from deckland.envs.base import agent_view
from deckland.envs.detection import DETECTION_ZONE
from deckland.envs.tasks import LandingAction

BANDS = ((12.0, 21.0), (3.0, 12.0), (0.0, 3.0))
LATERAL = {
    LandingAction.FORWARD: (1, 0),
    LandingAction.BACKWARD: (-1, 0),
    LandingAction.LEFT: (0, 1),
    LandingAction.RIGHT: (0, -1),
}


def traced_episode(agent, env, seed: int) -> dict:
    obs, info = env.reset(seed=seed)
    agent.reset()
    agent.observe(agent_view(info, agent))
    steps = []
    while True:
        phase = agent.phase
        action = int(agent.act(obs))
        offset, yaw = np.asarray(info["offset"], np.float64), info["uav_yaw"]
        steps.append({"phase": phase, "next_phase": agent.phase, "action": action,
                      "height": float(info["height_above_deck"]),
                      "offset": body_offsets(offset, yaw)[0].tolist(),
                      "expert": int(expert_actions("landing", offset, yaw)[0])})  # fmt: skip
        obs, _, terminated, truncated, info = env.step(action)
        agent.observe(agent_view(info, agent))
        if terminated or truncated:
            return {"seed": seed, "success": bool(info["success"]), "steps": steps,
                    "events": [why for _, why in agent.events]}  # fmt: skip


def report(episodes: list[dict]) -> None:
    triggers = [
        float(np.max(np.abs(step["offset"])))
        for episode in episodes
        for step in episode["steps"]
        if step["phase"] == "detection" and step["next_phase"] == "descent"
    ]
    wide = sum(t > DETECTION_ZONE for t in triggers)
    print(f"triggers: {len(triggers)}, beyond the {DETECTION_ZONE:g} m zone: {wide}")
    print("| episodes | height (m) | lateral moves in the descent | to the pad | the expert's |")
    print("|---|---|---|---|---|")
    for held in (True, False):
        for low, high in BANDS:
            moves = [
                step
                for episode in episodes
                if episode["success"] == held
                for step in episode["steps"]
                if step["phase"] == step["next_phase"] == "descent"
                and step["action"] in LATERAL
                and low <= step["height"] < high
            ]
            towards = sum(np.dot(LATERAL[s["action"]], s["offset"][:2]) > 0 for s in moves)
            experts = sum(s["action"] == s["expert"] for s in moves)
            label = "landed" if held else "lost"
            print(f"| {label} | {low:g}–{high:g} | {len(moves)} | {towards} | {experts} |")


def main(out: str, name: str, episodes: int, states: list[int], winds: list[float]) -> None:
    tests = sea_landing_tests("validation", states, winds)
    flown = []
    for test in tests:
        agent, env = make_agent(name, test.env_id), gym.make(test.env_id, **test.kwargs)
        if not isinstance(agent, HierarchicalLandingAgent):
            sys.exit(f"{name!r} is not a hierarchy of Landing-v0; trace hierarchy-marine, say")
        ours = [traced_episode(agent, env, SPLITS["validation"] + k) for k in range(episodes)]
        print(f"{test.name}: landed {sum(e['success'] for e in ours)}/{episodes}", flush=True)
        flown += [{"test": test.name, **episode} for episode in ours]
    report(flown)
    with open(out, "w") as file:
        json.dump(flown, file)


if __name__ == "__main__":
    if len(sys.argv) != 6:
        sys.exit(__doc__)
    states = [int(s) for s in sys.argv[4].split(",")]
    winds = [float(w) for w in sys.argv[5].split(",")]
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), states, winds)
