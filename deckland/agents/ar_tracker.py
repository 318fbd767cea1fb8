"""The thesis's "AR-tracker" on the discrete tasks: template matching drives the moves.

It sees what a DQN sees (the last 84 × 84 frame) and turns the pad's image position into
metres with the pinhole model: offsets are pixels × h / f. Image up is body forward,
image right is body right. The height h: in the detection task the task's altitude; in
the descent the range finder (``observe(readings)``, the AR.Drone's ultrasound), which also
fixes the pad's apparent size, so the match searches that size only — the blob template
from above 3 m, the pad's ring (:class:`~deckland.classic.detector.PadRingDetector`) below.
(Searching all sizes and reading the height from the best one's size, the tracker took
small blobs for the pad and misjudged its offsets several times over.)
"""

from __future__ import annotations

import math

import numpy as np

from deckland.agents.base import HeightEstimate
from deckland.classic.detector import PadDetector, PadRingDetector
from deckland.envs.descent import DESCENT_ZONE
from deckland.envs.detection import DETECTION_ZONE
from deckland.envs.tasks import MOVES, TASKS
from deckland.envs.tasks import DetectionAction as Move
from deckland.sim.markers import PAD_SIZE

RING_BELOW = 3.0
"""Below this height (m) the pad's ring is matched; above it the blob template."""


class ARTrackerAgent:
    """``task`` is ``detection`` (trigger above the pad) or ``descent`` (descend onto it)."""

    PLAYS = ("detection", "descent")
    """The tasks it plays (it has no touchdown of its own)."""

    def __init__(
        self,
        task: str,
        hfov_deg: float = 81.0,
        image_size: int = 84,
        pad_size: float = PAD_SIZE,
        margin: float = 0.6,
        altitude: float = 20.0,
        seed: int = 0,
    ) -> None:
        if task not in self.PLAYS:
            raise ValueError(f"unknown task {task!r}; valid: {', '.join(self.PLAYS)}")
        self.task = task
        self.final_action = TASKS[task].final_action
        self.f = (image_size / 2) / math.tan(math.radians(hfov_deg) / 2)
        self.centre = (image_size - 1) / 2
        self.pad_size = pad_size
        zone = DETECTION_ZONE if task == "detection" else DESCENT_ZONE
        self.zone = zone * margin
        self.altitude = altitude
        self._detectors: dict[int, PadDetector] = {}
        self._ring = PadRingDetector(hfov_deg, image_size, pad_size)
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self) -> None:
        self.last_offset: np.ndarray | None = None
        self.height = self.altitude
        self.height_estimate = HeightEstimate()

    def observe(self, readings) -> None:
        """The range finder (the barometer beyond its reach) in the descent; the
        detection flies at the task's altitude."""
        if self.task == "descent":
            self.height = self.height_estimate.update(readings)

    def _blob_detector(self, height: float) -> PadDetector:
        expected = self.f * self.pad_size / height
        key = int(round(expected * 4))
        if key not in self._detectors:
            self._detectors[key] = PadDetector(
                min_size=0.85 * expected, max_size=1.2 * expected, scales=3
            )
        return self._detectors[key]

    def offset(self, frame: np.ndarray) -> np.ndarray | None:
        """Pad minus drone (forward, right) in metres, or None when no pad is found."""
        height = self.height
        if height <= RING_BELOW:
            found = self._ring.offset(frame, height)
            return None if found is None else np.array([found[0], -found[1]])
        found = self._blob_detector(height).detect(frame)
        if found is None:
            return None
        forward = (self.centre - found.centre[1]) * height / self.f
        right = (found.centre[0] - self.centre) * height / self.f
        return np.array([forward, right])

    def act(self, observation: np.ndarray) -> int:
        offset = self.offset(observation[-1])
        if offset is None:
            if self.task == "descent" and self.last_offset is None:
                return self.final_action  # descend until the pad shows
            if self.last_offset is None:
                return int(self.rng.integers(len(MOVES)))  # explore
            offset = self.last_offset
            self.last_offset = None  # act on a stale sighting once only
        else:
            self.last_offset = offset
        if np.all(np.abs(offset) <= self.zone):
            return self.final_action
        if abs(offset[0]) >= abs(offset[1]):
            return Move.FORWARD if offset[0] > 0 else Move.BACKWARD
        return Move.RIGHT if offset[1] > 0 else Move.LEFT
