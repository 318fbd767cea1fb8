"""How well the deck can be predicted from the drone's own sensors: the heave timer's
autoregressive forecast (``deckland.agents.heave``, fitted to the range finder's history
and the dead-reckoned height) of the deck's height 1, 2 and 4 s ahead, against the
simulator's, over the noise-free timed expert's flights in a train-sb3 config's world.
Beside it, in brackets, holding the last reading (persistence). With
``scripts/expert_flights.py``'s LOOK_AHEAD rows this says how far ahead a pilot could time
its touchdown from what it senses.

Usage: python scripts/heave_forecast.py CONFIG.toml STEPS SEA_STATE [SEA_STATE ...]
  e.g. python scripts/heave_forecast.py configs/sb3-ppo-sea/recipe.toml 400 4 5
STEPS: macro-steps of the 8 flights at a time. Env SEED (default 5) seeds them.
"""

import dataclasses
import os
import sys

import numpy as np

from deckland.agents.heave import HeavePredictor, HeaveTimer
from deckland.training.sb3 import LandingVecEnv, config_from_file

ENVS = 8
LEADS = (1.0, 2.0, 4.0)
PREDICTORS = {
    "the hierarchy's (3 s memory, 20 s of history first)": dict(memory=3.0, min_span=20.0),
    "a shorter one (2 s memory, 8 s of history first)": dict(memory=2.0, min_span=8.0),
}


def errors(config, sea_state: int, steps: int, seed: int, predictor: dict) -> dict:
    """Forecast and persistence errors (m) at each lead over ``steps`` macro-steps, and
    how many forecasts there were."""
    envs = LandingVecEnv(ENVS, seed, **config.world(sea_state=sea_state))
    envs.reset()
    core, world, every = envs.core, envs.core.world, envs.all
    timers = [HeaveTimer(HeavePredictor(**predictor)) for _ in every]
    found = {"forecast": {lead: [] for lead in LEADS}, "persistence": {lead: [] for lead in LEADS}}
    found["count"] = 0
    for _ in range(steps):
        labels = envs.expert(**config.expert_settings)
        _, terminated, truncated = core.step(every, labels)
        histories = core.infos(every)["range_history"]
        for i, timer in enumerate(timers):
            timer.observe({"range_history": histories[i]})
            fit = timer.predictor.fit()
            if fit is None:
                continue
            now = world.time[i]
            found["count"] += 1
            last = timer.predictor.heights[-1] - timer.drone_height
            for lead in LEADS:
                at = np.array([now + lead])
                truth = world.platform.deck_matrix(at, np.array([i]))[0][0, 2]
                truth -= world.uav_position[i, 2]
                predicted = float(fit.height(timer.last_time + lead)) - timer.drone_height
                found["forecast"][lead].append(predicted - truth)
                found["persistence"][lead].append(last - truth)
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            core.reset(ended, envs.batch.np_random)
            for i in ended:
                timers[i].reset()
    return found


def main(path: str, steps: int, sea_states: list[int]) -> None:
    config = dataclasses.replace(config_from_file(path), demonstration_noise=0.0)
    seed = int(os.environ.get("SEED", "5"))
    print(f"{path}: the timed expert's flights, wind {config.wind:g} m/s; errors in m")
    print(
        "| sea state | predictor | forecasts | "
        + " | ".join(f"{lead:g} s ahead: RMS / median" for lead in LEADS)
        + " |"
    )
    print("|---" * (3 + len(LEADS)) + "|")
    for state in sea_states:
        for name, predictor in PREDICTORS.items():
            found = errors(config, state, steps, seed, predictor)
            count = found["count"]
            if not count:
                print(f"| {state} | {name} | 0 | " + " | ".join("–" for _ in LEADS) + " |")
                continue
            cells = []
            for lead in LEADS:
                pair = []
                for kind in ("forecast", "persistence"):
                    error = np.asarray(found[kind][lead])
                    rms, median = np.sqrt(np.mean(error**2)), np.median(np.abs(error))
                    pair.append(f"{rms:.2f} / {median:.2f}")
                cells.append(" (held: ".join(pair) + ")")
            print(f"| {state} | {name} | {count} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), [int(s) for s in sys.argv[3:]])
