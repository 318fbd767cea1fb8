"""The procedural waters' picture statistics, by set: mean grey, grey contrast (std), the
Laplacian's std (fine structure: chop, foam edges) and the foam's share, to compare the
test waters with the training and validation ones without looking at test episodes.

Usage: python scripts/water_statistics.py"""

import cv2
import numpy as np

from deckland.sim.texture_sets import get_texture, texture_names


def statistics(name: str) -> tuple[float, float, float, float]:
    grey = cv2.cvtColor(get_texture(name).image, cv2.COLOR_BGR2GRAY).astype(np.float64)
    return grey.mean(), grey.std(), cv2.Laplacian(grey, cv2.CV_64F).std(), (grey > 220).mean()


def main() -> None:
    print("| set | water | mean grey | grey std | Laplacian std | foam share |")
    print("|---|---|---|---|---|---|")
    for spec in ("water-train", "water-validation", "water-test"):
        for name in texture_names(spec):
            mean, std, fine, foam = statistics(name)
            print(f"| {spec} | {name} | {mean:.0f} | {std:.1f} | {fine:.1f} | {foam:.3f} |")


if __name__ == "__main__":
    main()
