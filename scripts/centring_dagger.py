"""A centring net for the marine hierarchy's descent above 12 m, trained by DAgger: the
hierarchy flies (its centring by the current net), the privileged expert labels every
centring step with the detection task's action (a move towards the pad, or its trigger,
read as "descend", once within the inner zone), and a copy of the shipped detection net
is fine-tuned on all the labels so far with DQfD's large-margin loss, through the same
eight-view averaging it is played with.

Training only: the flights use the training waters (water-train) at sea states 0-5, in
calm air and 6 m/s, on seeds far from the benchmark's splits. The result is screened with
``scripts/hierarchy_variants.py ... centre=OUT/centring-K.safetensors``.

Usage: python scripts/centring_dagger.py OUT_DIR ROUNDS EPISODES_PER_ROUND
  e.g. python scripts/centring_dagger.py runs/centring 2 300
Round k flies with the net of round k - 1 (round 0 with the shipped detection net) and
writes OUT_DIR/centring-(k+1).safetensors.
"""

import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from hierarchy_variants import (  # this script's folder, first on sys.path when it runs
    OracleHierarchy,
    TaskOracle,
)
from tqdm import tqdm

from deckland.agents.dqn import large_margin_loss
from deckland.agents.serialization import export_model, load_network
from deckland.agents.symmetry import symmetric_q
from deckland.agents.zoo import load_model, model_path
from deckland.bench.suites import sea_landing_tests
from deckland.evaluation import run_episode

CENTRES_ABOVE = 12.0
"""m: the shipped marine hierarchy's hand-over from the centring to the descent net."""
SEED = 900_000
"""Training flights' first seed: far from the test (20,000+) and validation (50,000+) ones."""
SYMMETRY = "dihedral"
MARGIN = 0.8
EPOCHS = 4
BATCH = 64
LEARNING_RATE = 1e-4


class RecordedCentring:
    """The centring net, each of its steps' frames and the expert's label recorded."""

    def __init__(self, centring, expert: TaskOracle, frames: list, labels: list) -> None:
        self.centring, self.expert = centring, expert
        self.frames, self.labels = frames, labels

    def reset(self) -> None:
        self.centring.reset()

    def act(self, observation) -> int:
        self.frames.append(np.asarray(observation).copy())
        self.labels.append(self.expert.act(observation))
        return int(self.centring.act(observation))


def fly(centring_file: str | None, episodes: int, first_seed: int) -> tuple[list, list, float]:
    """One round's flights: the frames and labels of its centring steps, and how often
    the hierarchy landed."""
    frames, labels = [], []
    detection = load_model("detection-marine")
    centring = load_model(centring_file or "detection-marine", symmetry=SYMMETRY)
    expert = TaskOracle("detection")
    agent = OracleHierarchy(
        detection,
        load_model("descent-marine", symmetry="rotations"),
        detection_centres_above=CENTRES_ABOVE,
        lost_after=14,
        centring=RecordedCentring(centring, expert, frames, labels),
    )
    expert.hierarchy = agent
    tests = sea_landing_tests("test", None, [0, 6])  # their worlds, not their waters or seeds
    worlds = [dict(t.kwargs, textures="water-train") for t in tests]
    landed = 0
    per_world = math.ceil(episodes / len(worlds))
    bar = tqdm(total=per_world * len(worlds), desc="flights", unit="ep")
    for w, world in enumerate(worlds):
        env = gym.make("deckland/Landing-v0", **world)
        for k in range(per_world):
            landed += run_episode(agent, env, first_seed + w * per_world + k)["success"]
            bar.update()
    bar.close()
    return frames, labels, landed / (per_world * len(worlds))


def fine_tune(frames: np.ndarray, labels: np.ndarray, out: Path) -> float:
    """A copy of the shipped detection net fine-tuned on ``labels``; returns the share of
    a held-out tenth whose label the averaged net's greedy action matches."""
    rng = np.random.default_rng(0)
    order = rng.permutation(len(labels))
    held = order[: len(order) // 10]
    train = order[len(order) // 10 :]
    network = load_network(model_path("detection-marine"))
    network.train()
    optimiser = torch.optim.Adam(network.parameters(), lr=LEARNING_RATE)
    steps = EPOCHS * math.ceil(len(train) / BATCH)
    bar = tqdm(total=steps, desc="fine-tune", unit="update")
    for _ in range(EPOCHS):
        rng.shuffle(train)
        for start in range(0, len(train), BATCH):
            rows = train[start : start + BATCH]
            q = symmetric_q(network, torch.as_tensor(frames[rows]), SYMMETRY)
            loss = large_margin_loss(q, torch.as_tensor(labels[rows]), MARGIN)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            bar.set_postfix(loss=f"{loss.item():.3f}")
            bar.update()
    bar.close()
    network.eval()
    with torch.no_grad():
        chosen = [
            symmetric_q(network, torch.as_tensor(frames[held[i : i + 256]]), SYMMETRY).argmax(1)
            for i in range(0, len(held), 256)
        ]
    export_model(network, "detection", out)
    return float((torch.cat(chosen).numpy() == labels[held]).mean())


def main(out_dir: str, rounds: int, episodes: int) -> None:
    torch.set_num_threads(2)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    all_frames, all_labels, current = [], [], None
    for r in range(rounds):
        start = time.time()
        frames, labels, landed = fly(current, episodes, SEED + 100_000 * r)
        all_frames += frames
        all_labels += labels
        flown_by = current or "the shipped detection net"
        print(f"round {r}: flights by {flown_by} landed {landed:.3f}; {len(labels)} centring"
              f" steps labelled, {len(all_labels)} in all ({time.time() - start:.0f} s)",
              flush=True)  # fmt: skip
        start = time.time()
        current = str(out / f"centring-{r + 1}.safetensors")
        accuracy = fine_tune(np.stack(all_frames), np.asarray(all_labels), Path(current))
        print(f"  {current}: held-out label accuracy {accuracy:.3f} ({time.time() - start:.0f} s)",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
