"""Where the hierarchies' sea landings are lost, on the validation split: for each agent,
how its episodes ended (a landing, how a touchdown failed, or the phase the time-out
found it in and the abort's reason), over the sea landing tests of the chosen winds.

Usage: python scripts/landing_phases.py OUT.json AGENTS EPISODES WINDS
  e.g. python scripts/landing_phases.py out.json hierarchy-marine,hierarchy 20 0,6
  (``expert``, the privileged teacher, gives the same endings without phases)
"""

import collections
import json
import sys

import gymnasium as gym

from deckland.agents.factory import agent_tasks, make_agent
from deckland.agents.hierarchy import landing_ending
from deckland.bench.suites import SPLITS, sea_landing_tests
from deckland.evaluation import run_episode

TOUCHDOWN = ("impact_speed", "touchdown_tilt", "touchdown_error", "steps")


def main(out: str, agents: list[str], episodes: int, winds: list[float]) -> None:
    tests = sea_landing_tests("validation", winds=winds)
    rows = []
    for name in agents:
        for test in tests:
            flown = test.flown_by(agent_tasks(name))  # a -continuous agent: set-points
            agent = make_agent(name, flown.env_id)
            flown = flown.with_control(agent)
            env = gym.make(flown.env_id, **flown.kwargs)
            hierarchy = getattr(agent, "hierarchy", agent)
            for k in range(episodes):
                record = run_episode(agent, env, SPLITS["validation"] + k)
                rows.append({"agent": name, "test": test.name, "seed": record["seed"],
                             "ending": landing_ending(record, hierarchy),
                             "events": [why for _, why in getattr(hierarchy, "events", [])],
                             **{k: record[k] for k in TOUCHDOWN if k in record}})  # fmt: skip
        endings = collections.Counter(r["ending"] for r in rows if r["agent"] == name)
        print(f"{name}, {episodes * len(tests)} episodes:")
        for why, count in endings.most_common():
            print(f"  {count:4d}  {why}")
        ours = [r for r in rows if r["agent"] == name]
        if not hasattr(hierarchy, "events"):  # only a hierarchy can lose a marker
            continue
        relost = sum("no trigger" in r["ending"] and "marker lost" in r["events"] for r in ours)
        lost = sum("marker lost" in r["events"] for r in ours)
        print(f"  a lost marker in {lost}; no trigger after one in {relost}", flush=True)
    with open(out, "w") as file:
        json.dump(rows, file, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    winds = [float(w) for w in sys.argv[4].split(",")]
    main(sys.argv[1], sys.argv[2].split(","), int(sys.argv[3]), winds)
