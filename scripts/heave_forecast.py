"""How well the deck can be predicted from the drone's own sensors: the heave timer's
autoregressive forecast (``deckland.agents.heave``, fitted to the range finder's history
and the dead-reckoned height) of the deck's height under the drone 1, 2 and 4 s ahead,
against the simulator's deck plane under the drone, over the noise-free timed expert's
flights in a train-sb3 config's world. Beside it, two forecasts that need no model:
holding the last reading, and the deck's middle height of late (the timer's median of
its last 20 s). With ``scripts/expert_flights.py``'s LOOK_AHEAD rows this says how far
ahead this pilot could time its touchdown from what it senses.

Usage: python scripts/heave_forecast.py CONFIG.toml STEPS SEA_STATE [SEA_STATE ...]
  e.g. python scripts/heave_forecast.py configs/sb3-ppo-sea/recipe.toml 150 4 5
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
    "the hierarchy's": HeaveTimer,
    "a shorter one (2 s memory, 8 s of history first)": lambda: HeaveTimer(
        HeavePredictor(memory=2.0, min_span=8.0)
    ),
}
FORECASTS = ("model", "last reading", "middle of late")


def deck_under(world, drone: int, at: float) -> float:
    """The height of the deck's plane at time ``at`` under the drone's position now."""
    position, rotation = world.platform.deck_matrix(np.array([at]), np.array([drone]))
    normal, centre = rotation[0, :, 2], position[0]
    x, y = world.uav_position[drone, :2]
    return float(
        centre[2] - (normal[0] * (x - centre[0]) + normal[1] * (y - centre[1])) / normal[2]
    )


def errors(config, sea_state: int, steps: int, seed: int, timer) -> tuple[dict, int]:
    """Each forecast's errors (m; FORECASTS, then lead) over ``steps`` macro-steps, and
    how many steps of a drone had a fit to forecast from."""
    envs = LandingVecEnv(ENVS, seed, **config.world(sea_state=sea_state))
    envs.reset()
    core, world, every = envs.core, envs.core.world, envs.all
    timers = [timer() for _ in every]
    found = {kind: {lead: [] for lead in LEADS} for kind in FORECASTS}
    count = 0
    for _ in range(steps):
        labels = envs.expert(**config.expert_settings)
        _, terminated, truncated = core.step(every, labels)
        histories = core.infos(every)["range_history"]
        for i, heave in enumerate(timers):
            heave.observe({"range_history": histories[i]})
            fit = heave.predictor.fit()
            if fit is None:
                continue
            count += 1
            # Each forecast is of the deck relative to the drone now, as the range reads it.
            guesses = {
                "last reading": heave.predictor.heights[-1] - heave.drone_height,
                "middle of late": -heave.height_over_middle,
            }
            for lead in LEADS:
                truth = deck_under(world, i, heave.last_time + lead) - world.uav_position[i, 2]
                guesses["model"] = float(fit.height(heave.last_time + lead)) - heave.drone_height
                for kind in FORECASTS:
                    found[kind][lead].append(guesses[kind] - truth)
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            core.reset(ended, envs.batch.np_random)
            for i in ended:
                timers[i].reset()
    return found, count


def main(path: str, steps: int, sea_states: list[int]) -> None:
    config = dataclasses.replace(config_from_file(path), demonstration_noise=0.0)
    seed = int(os.environ.get("SEED", "5"))
    print(f"{path}: the timed expert's flights, wind {config.wind:g} m/s; errors in m,")
    print(f"median of the absolute error (RMS); the forecasts: {', '.join(FORECASTS)}")
    leads = " | ".join(f"{lead:g} s ahead" for lead in LEADS)
    print(f"| sea state | predictor | fits | {leads} |")
    print("|---" * (3 + len(LEADS)) + "|")
    for state in sea_states:
        for name, timer in PREDICTORS.items():
            found, count = errors(config, state, steps, seed, timer)
            cells = []
            for lead in LEADS:
                parts = []
                for kind in FORECASTS:
                    error = np.asarray(found[kind][lead])
                    if not len(error):
                        parts.append("–")
                        continue
                    parts.append(
                        f"{np.median(np.abs(error)):.2f} ({np.sqrt(np.mean(error**2)):.2f})"
                    )
                cells.append(" / ".join(parts))
            print(f"| {state} | {name} | {count} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), [int(s) for s in sys.argv[3:]])
