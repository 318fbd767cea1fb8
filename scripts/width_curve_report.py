"""The width curve's table and plots from the runs that ``scripts/width_curve.sh`` left in
runs/experiments/width/W<width>/ (each laid out as a recipe's run): per width, the trunk's
held-out accuracy, the run's minutes and best periodic validation, and the detection rate
(with its 95 % Wilson interval) on grounds no training draws; one plot of those rates
against the width, one of each width's validation curve. The periodic validation, which
picks the run's model, flies ``wide-validation`` too, so that column is a little
optimistic; ``wide-unseen`` chose nothing.

Usage: python scripts/width_curve_report.py [OUT_FOLDER]   (default: runs/experiments/width)
"""

import json
import sys
from pathlib import Path

from deckland.studies.recipes import figure_text, plot_curves, recipe_record
from deckland.viz.plots import pyplot, rate_axes, save

ROOT = Path(__file__).resolve().parents[1] / "runs" / "experiments" / "width"
GROUNDS = {"wide-validation": "held-out seeds", "wide-unseen": "an unseen family"}


def widths() -> list[int]:
    """The widths whose trunk, run and both scores are on disk, in order."""
    done = []
    for folder in ROOT.glob("W*"):
        needed = [f"{grounds}.json" for grounds in GROUNDS] + ["trunk.json", "run/summary.json"]
        if folder.name[1:].isdigit() and all((folder / name).is_file() for name in needed):
            done.append(int(folder.name[1:]))
    return sorted(done)


def scores(width: int) -> dict[str, tuple[float, float, float]]:
    """Each ground's success rate and its 95 % interval."""
    found = {}
    for grounds in GROUNDS:
        scored = json.loads((ROOT / f"W{width}" / f"{grounds}.json").read_text())
        found[grounds] = (scored["success_rate"], *scored["success_ci95"])
    return found


def table(records: list[dict], scored: list[dict]) -> str:
    header = " | ".join(f"`{g}` ({d})" for g, d in GROUNDS.items())
    lines = [
        "| width W | trunk: pad's cell in held-out frames of its width | minutes (trunk + run)"
        f" | best periodic validation (step) | {header} |",
        "|---" * (4 + len(GROUNDS)) + "|",
    ]
    for record, score in zip(records, scored, strict=True):
        cells = [f"{r:.2f} [{lo:.2f}–{hi:.2f}]" for r, lo, hi in score.values()]
        lines.append(
            f"| {record['model'][1:]} | {figure_text(record['trunk_accuracy'])}"
            f" | {record['trunk_s'] / 60:.1f} + {record['train_s'] / 60:.1f}"
            f" | {figure_text(record['best'])} ({record['best_step']:,}) | "
            + " | ".join(cells)
            + " |"
        )
    return "\n".join(lines)


def plot_rates(done: list[int], scored: list[dict], path: Path) -> Path:
    plt = pyplot()
    figure, axes = plt.subplots(figsize=(6, 4))
    for grounds, described in GROUNDS.items():
        rates = [score[grounds] for score in scored]
        below = [rate - low for rate, low, _ in rates]
        above = [high - rate for rate, _, high in rates]
        middle = [rate for rate, _, _ in rates]
        axes.errorbar(done, middle, yerr=[below, above], marker="o", capsize=4, label=described)
    rate_axes(axes, "randomisation width W (%)", "detection success (95 % interval)")
    return save(plt, figure, path)


def main() -> None:
    done = widths()
    if not done:
        sys.exit(f"no scored width in {ROOT}: run bash scripts/width_curve.sh first")
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT
    records = [recipe_record(f"W{width}", ROOT) for width in done]
    scored = [scores(width) for width in done]
    print(table(records, scored))
    print(f"plots: {plot_rates(done, scored, out / 'curve.png')},"
          f" {plot_curves(records, out / 'validation.png')}")  # fmt: skip


if __name__ == "__main__":
    main()
