"""The marine hierarchy's settings on the validation split's sea landings: each variant's
landings over the tests in calm air and 6 m/s at the chosen sea states, and how many
episodes read a lost marker. Used to choose HIERARCHY_SETTINGS["marine"].

Usage: python scripts/hierarchy_variants.py OUT.json EPISODES VARIANTS STATES
  VARIANTS: comma-separated, each "base" or "+"-joined settings among desc=<set>
  (the descent net's set), sym=<symmetry>, above=<m>, lost=<moves>; e.g.
  python scripts/hierarchy_variants.py out.json 20 base,sym=rotations+above=12+lost=14 1,3,5
"""

import json
import sys
import time

import gymnasium as gym

from deckland.agents.hierarchy import HierarchicalLandingAgent, HierarchySettings
from deckland.agents.zoo import load_model
from deckland.bench.suites import SPLITS, split_suites
from deckland.evaluation import run_episode


def variant(spec: str) -> HierarchicalLandingAgent:
    default = HierarchySettings()
    chosen = {"desc": "marine", "sym": default.descent_symmetry, "above": None, "lost": "6"}
    for part in spec.split("+"):
        key, _, value = part.partition("=")
        if key in chosen:
            chosen[key] = value
        elif key != "base":
            raise SystemExit(f"unknown setting {key!r}; use desc, sym, above or lost")
    return HierarchicalLandingAgent(
        load_model("detection-marine"),
        load_model(f"descent-{chosen['desc']}", symmetry=chosen["sym"]),
        detection_centres_above=None if chosen["above"] is None else float(chosen["above"]),
        lost_after=int(chosen["lost"]),
    )


def main(out: str, episodes: int, variants: list[str], states: list[int]) -> None:
    tests = [
        t
        for t in split_suites("validation")["sea-landing"]
        if t.kwargs["wind"] < 10 and int(t.kwargs["platform"].rsplit("-", 1)[1]) in states
    ]
    results = {}
    for spec in variants:
        agent, landed, lost, start = variant(spec), 0, 0, time.time()
        for test in tests:
            env = gym.make(test.env_id, **test.kwargs)
            for k in range(episodes):
                landed += run_episode(agent, env, SPLITS["validation"] + k)["success"]
                lost += any(why == "marker lost" for _, why in agent.events)
        n = episodes * len(tests)
        results[spec] = {"landed": landed / n, "lost_marker": lost / n, "episodes": n}
        print(f"{spec}: landed {landed}/{n} = {landed / n:.3f}, a lost marker in {lost}"
              f" ({time.time() - start:.0f} s)", flush=True)  # fmt: skip
    with open(out, "w") as file:
        json.dump(results, file, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    states = [int(s) for s in sys.argv[4].split(",")]
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3].split(","), states)
