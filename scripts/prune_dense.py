"""A trained Q-network's dense layer without the units that never fire: a smaller file
that gives the same Q-values.

Most of a trained net's 512 dense units end dead (a ReLU that no frame lifts above 0),
and that layer holds nearly all of a model file's bytes. A unit is kept if any frame
lifts it above 0. The frames come from the network's own flights in its recipe's world
and stage on its training textures (seeds apart from both splits), its actions averaged
over the frame's eight symmetries as the hierarchy flies it, with a share ``EPSILON`` of
random actions so that the states beside its path count too; each frame is taken in all
eight views. A unit that none of those frames lifts could still fire on another frame, so
the script also reports how far the two nets' Q-values part on the frames of a quarter as
many flights more, which chose nothing, and evaluates both as training evaluates a run (on
the recipe's evaluation textures from training's validation seeds), alone and averaged.
On the further flights' frames it also counts how often the two agents act alike when
played with the model's symmetry averaging and final margin (a shipped name's, from
``MODELS.json``; a model file's: none and 0).
The recipe's training-only draws (``randomize_images``, ``pad_shading``) are left out.

With HIERARCHY (the shipped hierarchy over a shipped MODEL, e.g. hierarchy-marine), the
frames that MODEL is shown while the hierarchy flies EPISODES // 50 landings of each
landing test, on the test textures' training set and from seeds apart from both
splits, count too.

Usage: python scripts/prune_dense.py MODEL RECIPE.toml OUT.safetensors EPISODES [HIERARCHY]
  MODEL: a model file, or a shipped name (played with its MODELS.json symmetry and margin)
  e.g. python scripts/prune_dense.py runs/s18/centring-J/model.safetensors
         configs/centring-marine/recipe.toml runs/s19/J-pruned.safetensors 1500
"""

import sys
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm

from deckland.agents.dqn import DQNAgent, QNetwork, keep_units
from deckland.agents.factory import hierarchy_sets, make_agent
from deckland.agents.serialization import export_model
from deckland.agents.symmetry import SYMMETRIES, transform_frames
from deckland.agents.zoo import load_model
from deckland.bench.suites import SUITES
from deckland.evaluation import evaluate
from deckland.training.config import VALIDATION_SEED, config_from

FLIGHT_SEED = 3_000_000
"""The network's flights: seeds apart from the test split's, the validation split's and
training's own."""
EPSILON = 0.2
SYMMETRY = "dihedral"
LANDING_SUITES = ("landing", "sea-landing")
"""The suites whose landings a hierarchy's frames come from."""
TRAINING_TEXTURES = {"test": "train", "water-test": "water-train"}
"""Each test texture set's training set: the hierarchy's landings stay off both splits'
textures (the validation split's waters are held out)."""


def flights(network: QNetwork, config, episodes: int, first: int = 0) -> np.ndarray:
    """The frames (n, 4, 84, 84) uint8 of ``episodes`` flights of ``network`` from the
    ``first``-th seed on, its actions on its Q-values averaged over SYMMETRY, with random
    actions at a rate of EPSILON."""
    world = dict(config.evaluation_kwargs(), textures=config.training_textures())
    env = gym.make(config.env_id, **world)
    pilot = DQNAgent(
        network, config.task, epsilon=EPSILON, seed=FLIGHT_SEED + first, symmetry=SYMMETRY
    )
    frames = []
    for k in tqdm(range(episodes), desc="flights", unit="ep"):
        obs, _ = env.reset(seed=FLIGHT_SEED + first + k)
        done = False
        while not done:
            frames.append(obs)
            obs, _, terminated, truncated, _ = env.step(pilot.act(obs))
            done = terminated or truncated
    return np.stack(frames)


def hierarchy_over(model: str) -> tuple[str, ...]:
    """The shipped hierarchies whose nets include shipped model ``model``."""
    _, _, models = model.partition("-")
    if models not in hierarchy_sets():
        return ()
    return ("hierarchy",) if models == "multi" else (f"hierarchy-{models}",)


def hierarchy_frames(stage: str, hierarchy: str, landings: int) -> np.ndarray:
    """The frames (n, 4, 84, 84) uint8 that ``hierarchy``'s ``stage`` net is asked about
    while it flies ``landings`` landings of each landing test in the training world (its
    test textures' training set), from seed FLIGHT_SEED on: a hierarchy shows its nets
    frames that their own stage does not."""
    frames = []
    tests = [
        replace(t, kwargs={**t.kwargs, "textures": TRAINING_TEXTURES[t.kwargs["textures"]]})
        for suite in LANDING_SUITES
        for t in SUITES[suite]
        if t.kwargs.get("textures") in TRAINING_TEXTURES
    ]
    for test in tqdm(tests, desc="landing tests"):
        agent = make_agent(hierarchy, test.env_id)
        sub_agent = getattr(agent, stage)
        act = sub_agent.act

        def recording(observation, act=act):
            frames.append(observation)
            return act(observation)

        sub_agent.act = recording
        evaluate(agent, test.env_id, landings, seed=FLIGHT_SEED, progress=False, **test.kwargs)
    return np.stack(frames)


def views(frames: np.ndarray, batch: int = 128):
    """Batches of ``frames`` under every SYMMETRY view."""
    for start in tqdm(range(0, len(frames), batch), desc="frames", unit="batch"):
        chunk = torch.as_tensor(frames[start : start + batch])
        yield torch.cat([transform_frames(chunk, t) for t in SYMMETRIES[SYMMETRY]])


def live_units(network: QNetwork, frames: np.ndarray) -> torch.Tensor:
    """The dense units that some view of some frame lifts above 0."""
    dense = network.head[1]
    live = torch.zeros(dense.out_features, dtype=torch.bool)
    with torch.no_grad():
        for batch in views(frames):
            live |= (dense(network.feature_maps(batch).flatten(1)) > 0).any(0)
    return live.nonzero()[:, 0]


def main(model_file: str, recipe: str, out: str, episodes: int, hierarchy: str | None) -> None:
    start = time.time()
    config = config_from("cpu", recipe)
    if hierarchy is not None and hierarchy not in hierarchy_over(model_file):
        sys.exit(
            f"{hierarchy!r} does not fly {model_file!r}: give the shipped hierarchy over it"
            f" ({', '.join(hierarchy_over(model_file)) or 'none'})"
        )
    shipped = load_model(model_file)  # a shipped name plays with its margin and averaging
    network = shipped.network.eval()
    frames = flights(network, config, episodes)
    if hierarchy is not None:
        landings = hierarchy_frames(shipped.task, hierarchy, max(1, episodes // 50))
        print(f"{len(landings)} frames of {hierarchy}'s landings beside {len(frames)} of the"
              " net's own flights")  # fmt: skip
        frames = np.concatenate([frames, landings])
    keep = live_units(network, frames)
    smaller = keep_units(network, keep)
    unseen = flights(network, config, max(1, episodes // 4), first=episodes)
    parted, same = 0.0, 0
    with torch.no_grad():
        for batch in views(unseen):
            q, q_pruned = network(batch), smaller(batch)
            parted = max(parted, float((q - q_pruned).abs().max()))
            same += int((q.argmax(1) == q_pruned.argmax(1)).sum())
    # The decision the agent flies: Q averaged over its views, its final action's margin.
    pruned_agent = DQNAgent(
        smaller, config.task, final_margin=shipped.final_margin, symmetry=shipped.symmetry
    )
    decided = sum(shipped.act(frame) == pruned_agent.act(frame) for frame in unseen)
    path = export_model(smaller, config.task, out)
    print(f"{len(frames)} frames, each in {len(SYMMETRIES[SYMMETRY])} views: {len(keep)} of"
          f" {network.hidden} dense units fire. On {len(unseen)} frames of other flights, in"
          f" every view: the Q-values part by at most {parted:.2g}, and the best action is the"
          f" same in {same} of {len(unseen) * len(SYMMETRIES[SYMMETRY])} views; played with"
          f" symmetry {shipped.symmetry} and margin {shipped.final_margin:g}, both"
          f" take the same action on {decided} of {len(unseen)} frames. {out}:"
          f" {path.stat().st_size / 1e6:.2f} MB")  # fmt: skip
    print(f"validation over {config.eval_episodes} episodes, as training evaluates:")
    for name, net in (("the network", network), ("pruned", smaller)):
        for symmetry in ("none", SYMMETRY):
            result = evaluate(
                DQNAgent(net, config.task, symmetry=symmetry),
                config.env_id,
                config.eval_episodes,
                seed=VALIDATION_SEED,
                progress=False,
                **config.evaluation_kwargs(),
            )
            print(f"  {name}, symmetry {symmetry}: {result['success_rate']:.3f}", flush=True)
    print(f"({time.time() - start:.0f} s)")


if __name__ == "__main__":
    if len(sys.argv) not in (5, 6):
        sys.exit(__doc__)
    main(*sys.argv[1:4], int(sys.argv[4]), sys.argv[5] if len(sys.argv) == 6 else None)
