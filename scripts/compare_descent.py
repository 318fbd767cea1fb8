"""Descent networks on the validation split, by the criterion the marine descent is
chosen on: the mean success over the four floating-deck descent tests and the twelve sea
descent tests in calm air and 6 m/s (water-validation, seeds 50000+), each network played
over the frame's four turns.

Usage: python scripts/compare_descent.py OUT.json MODEL [MODEL ...]
(MODEL: a shipped model's name or a model file)."""

import json
import sys
import time

from deckland.agents.zoo import load_model
from deckland.bench.suites import SPLITS, split_suites
from deckland.evaluation import evaluate


def main(out: str, models: list[str]) -> None:
    suites = split_suites("validation")
    tests = [*suites["floating-descent"]]
    tests += [t for t in suites["sea-descent"] if t.kwargs["wind"] < 10]
    results = {}
    for model in models:
        agent = load_model(model, symmetry="rotations")
        rows = []
        for test in tests:
            start = time.time()
            result = evaluate(
                agent, test.env_id, test.episodes, SPLITS["validation"], False, **test.kwargs
            )
            rows.append(
                {"test": test.name, "rate": result["success_rate"], "ci95": result["success_ci95"]}
            )
            print(f"{model}  {test.name}: {result['success_rate']:.2f}"
                  f" ({time.time() - start:.0f} s)", flush=True)  # fmt: skip
        mean = sum(r["rate"] for r in rows) / len(rows)
        results[model] = {"mean": mean, "tests": rows}
        print(f"{model}  mean of {len(rows)} tests: {mean:.3f}", flush=True)
    with open(out, "w") as file:
        json.dump(results, file, indent=1)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: python scripts/compare_descent.py OUT.json MODEL [MODEL ...]")
    main(sys.argv[1], sys.argv[2:])
