"""What a training run writes as it goes: scalars (CSV, TensorBoard) and a progress bar."""

from __future__ import annotations

import csv
from pathlib import Path

from tqdm import tqdm

SCALARS = "scalars.csv"
"""A run's scalars: one row (step, name, value) per logged figure."""


class ScalarLog:
    """Namespaced scalars to ``scalars.csv`` (and TensorBoard when it is installed)."""

    def __init__(self, out: Path, resumed_at: tuple[int, int] | None = None) -> None:
        """A fresh run starts the file again. A resumed run (``resumed_at``: the
        checkpoint's step and pre-training updates) keeps the rows up to there and drops
        the ones a killed run wrote after it, which the resumed run writes again."""
        self.path = out / SCALARS
        kept = []
        if resumed_at is not None and self.path.is_file():
            step, pretrained = resumed_at
            with self.path.open(newline="") as old:
                for row in list(csv.reader(old))[1:]:
                    limit = pretrained if row[1].startswith("pretrain/") else step
                    if int(row[0]) <= limit:
                        kept.append(row)
        self.file = self.path.open("w", newline="")
        self.writer = csv.writer(self.file)
        self.writer.writerows([["step", "name", "value"], *kept])
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(out / "tensorboard"))
        except Exception:  # tensorboard is optional
            self.tb = None

    def add(self, name: str, value: float, step: int) -> None:
        self.writer.writerow([step, name, f"{value:.6g}"])
        self.file.flush()  # readable while the run goes on, and complete if it is killed
        if self.tb is not None:
            self.tb.add_scalar(name, value, step)

    def close(self) -> None:
        self.file.close()
        if self.tb is not None:
            self.tb.close()


def progress_bar(total: int, initial: int, desc: str, unit: str, show: bool) -> tqdm:
    """A tqdm bar with rate and ETA, resumed at ``initial``."""
    return tqdm(
        total=total, initial=initial, desc=desc, unit=unit, disable=not show, dynamic_ncols=True
    )


def log_losses(log: ScalarLog, config, stats, prefix: str, x: int) -> None:
    """One update's losses as ``prefix/NAME``; the auxiliary ones only when weighted."""
    log.add(f"{prefix}/td_loss", stats.loss, x)
    log.add(f"{prefix}/q_max", stats.q_max, x)
    for name, weight in (
        ("expert_loss", config.expert_weight),
        ("pad_loss", config.pad_weight),
        ("offset_loss", config.offset_weight),
    ):
        if weight > 0:
            log.add(f"{prefix}/{name}", getattr(stats, name), x)
