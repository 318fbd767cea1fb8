"""How the continuous expert's noisy flights end, as train-sb3 flies them for its
demonstrations: the expert's set-points with Gaussian noise, in a run config's world at
each sea state asked for. A run's clone cannot land more often than the labels it learns
from, so this measures a setting of the labels before a training run spends half an hour
on it.

Usage: python scripts/expert_flights.py CONFIG.toml FLIGHTS SEA_STATE [SEA_STATE ...]
  e.g. python scripts/expert_flights.py configs/sb3-ppo-sea/recipe.toml 48 3 4 5
Env SEED (default 5) seeds the flights and their noise. Env NOISE sets the set-point
noise in place of the config's (0: the expert's own flights). Env LOOK_AHEAD (s) cuts the
future that CONFIG's heave-timed labels see (0: no timing): how far ahead a pilot would
have to predict the deck to time its touchdowns as the expert does, e.g.
  for a in 0 1 2 4 8; do NOISE=0 LOOK_AHEAD=$a python scripts/expert_flights.py \
    configs/sb3-ppo-sea/recipe.toml 48 4 5; done
"""

import dataclasses
import math
import os
import sys

import numpy as np

from deckland.training.sb3 import LandingVecEnv, config_from_file

ENVS = 8


def fly(
    config, sea_state: int, flights: int, seed: int, look_ahead: float | None = None
) -> dict[str, int]:
    """Counts of each ending over ``flights`` noisy expert flights at ``sea_state``, the
    timed labels seeing ``look_ahead`` seconds ahead (None: the two steps)."""
    envs = LandingVecEnv(ENVS, seed, **config.world(sea_state=sea_state))
    envs.reset()
    core, world, every = envs.core, envs.core.world, envs.all
    rng = np.random.default_rng(seed)
    counts = {"landed": 0, "too hard or steep": 0, "off the pad": 0, "time-out": 0}
    flown = 0
    while flown < flights:
        labels = envs.expert(**config.expert_settings, look_ahead=look_ahead)
        noise = rng.normal(0.0, config.demonstration_noise, labels.shape)
        _, terminated, truncated = core.step(every, np.clip(labels + noise, -1.0, 1.0))
        ended = np.flatnonzero(terminated | truncated)
        for i in ended[: flights - flown]:
            if not terminated[i]:
                counts["time-out"] += 1
            elif core.success[i]:
                counts["landed"] += 1
            elif world.touchdown_on_pad[i]:
                counts["too hard or steep"] += 1
            else:
                counts["off the pad"] += 1
        flown += len(ended)
        if len(ended):
            core.reset(ended, envs.batch.np_random)
    return counts


def number_from_env(name: str, low: float) -> float:
    """The number in environment variable ``name``, or a one-line exit that says why not."""
    text = os.environ[name]
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= low):
        sys.exit(f"{name}={text!r} must be a number of at least {low:g}")
    return value


def main(path: str, flights: int, sea_states: list[int]) -> None:
    config = config_from_file(path)
    if "NOISE" in os.environ:
        noise = number_from_env("NOISE", 0.0)
        config = dataclasses.replace(config, demonstration_noise=noise)
    look_ahead = None
    if "LOOK_AHEAD" in os.environ:
        look_ahead = number_from_env("LOOK_AHEAD", 0.0)
        if not look_ahead:
            config = dataclasses.replace(config, heave_timed=False, retimed_weight=1.0)
            look_ahead = None
        elif not config.heave_timed:
            sys.exit(f"LOOK_AHEAD cuts the timed labels' future: {path} has no heave_timed")
    seed = int(os.environ.get("SEED", "5"))
    timing = "untimed"
    if config.heave_timed:
        timing = f"look-ahead {f'{look_ahead:g} s' if look_ahead else 'the two steps'}"
    print(
        f"{path}: {flights} expert flights a sea state, noise {config.demonstration_noise:g},"
        f" {timing}, wind {config.wind:g} m/s"
    )
    for state in sea_states:
        try:
            counts = fly(config, state, flights, seed, look_ahead)
        except ValueError as error:
            sys.exit(f"LOOK_AHEAD: {error}")  # deck_ahead's range, in one line
        print(f"sea state {state}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), [int(s) for s in sys.argv[3:]])
