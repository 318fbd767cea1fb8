"""The continuous hierarchy's final descent at several rates, on the validation split's
sea landings in calm air and 6 m/s: landings, touchdowns off the pad and too hard.

Usage: python scripts/final_descent_screen.py OUT.json RATES EPISODES
  e.g. python scripts/final_descent_screen.py out.json 0.5,1.0 20
RATES: the final descent's set-point as a share of full descent (1.0: 0.5 m/s).
"""

import json
import sys

from deckland.agents.hierarchy import SetPointHierarchy, shipped_hierarchy
from deckland.bench.suites import SPLITS, split_suites
from deckland.envs.tasks import TASKS
from deckland.evaluation import evaluate


def main(out: str, rates: list[float], episodes: int) -> None:
    env_id = TASKS["continuous"].env_id
    tests = [t for t in split_suites("validation")["sea-landing"] if t.kwargs["wind"] in (0, 6)]
    rows = []
    for rate in rates:
        for test in tests:
            agent = SetPointHierarchy(shipped_hierarchy("marine"), descent_setpoint=rate)
            r = evaluate(agent, env_id, episodes, SPLITS["validation"], False, **test.kwargs)
            landed = round(r["success_rate"] * episodes)
            rows.append({"rate": rate, "test": test.name, "landed": landed,
                         "off_pad": r["off_pad"], "too_hard": r["too_hard_or_steep"]})  # fmt: skip
        ours = [row for row in rows if row["rate"] == rate]
        print(f"rate {rate:g}: " + ", ".join(
            f"{key} {sum(row[key] for row in ours)}" for key in ("landed", "off_pad", "too_hard")
        ), flush=True)  # fmt: skip
    with open(out, "w") as file:
        json.dump(rows, file, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], [float(r) for r in sys.argv[2].split(",")], int(sys.argv[3]))
