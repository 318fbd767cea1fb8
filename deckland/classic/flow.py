"""The pad's offset between ring fixes, carried on by the bottom camera's optical flow.

Below about 1 m the pad overfills the 84-px frame and the ring detector
(:class:`~deckland.classic.detector.PadRingDetector`) finds no ring, yet the pad's own
markings still fill the view. The image shift between consecutive frames, found by phase
correlation (``cv2.phaseCorrelate``) after the earlier frame is zoomed by the ratio of the
two heights, is how far the pad moved relative to the drone, as a downward-looking
optical-flow sensor measures it. Added to the last fix it dead-reckons the offset through
the frames without one: a gust, or the deck's sway, shows up in it as it happens. Close to
the deck, where the flow's correlation weakens, a
:class:`~deckland.classic.detector.PadCloseRangeDetector` can match each frame inside the
pad's own image near the offset last known, and so measure it afresh.
"""

from __future__ import annotations

import cv2
import numpy as np

from deckland import checks
from deckland.classic.detector import PadCloseRangeDetector, PadRingDetector


class PadFlowTracker:
    """The pad's offset from the drone (forward, left; m), frame by frame: the ring
    detector's fix where it has one; else the last offset moved by the optical flow since
    the last frame it was known in, for at most ``max_frames`` frames in a row; else None.
    A flow counts where the phase correlation's response (its peak's share of the
    correlation) is at least ``min_response``. One frame missed, with too weak a flow (a
    gust's jolt, a glint) or skipped by the caller (``step`` counts the frames), keeps the
    last offset, and the next frame's flow is measured from the one before it; a second
    in a row ends the reckoning. With ``close_range``, a frame without a ring fix taken at
    most ``close_below`` m (1 by default) over the deck, while the offset is still followed,
    is first matched inside the pad's image within ``close_within`` m (0.3 by default) of
    the last offset; a match is a measurement, so the reckoning starts again from it."""

    def __init__(
        self,
        detector: PadRingDetector | None = None,
        max_frames: int = 8,
        min_response: float = 0.5,
        close_range: PadCloseRangeDetector | None = None,
        close_below: float | None = None,
        close_within: float | None = None,
    ) -> None:
        self.detector = detector or PadRingDetector()
        self.max_frames = checks.integer("PadFlowTracker max_frames", max_frames, minimum=1)
        self.min_response = checks.number("PadFlowTracker min_response", min_response, minimum=0.0)
        if self.min_response > 1.0:
            raise ValueError(
                f"PadFlowTracker min_response={min_response!r} is a phase correlation's"
                " response, at most 1: give a share, e.g. 0.5"
            )
        self.close_range = close_range
        for name, value in (("close_below", close_below), ("close_within", close_within)):
            if value is not None and close_range is None:
                raise ValueError(
                    f"PadFlowTracker {name} shapes the close-range match: give close_range"
                    " (a PadCloseRangeDetector) too"
                )
        self.close_below = checks.positive_number(
            "PadFlowTracker close_below", 1.0 if close_below is None else close_below
        )
        self.close_within = checks.positive_number(
            "PadFlowTracker close_within", 0.3 if close_within is None else close_within
        )
        self.reset()

    def reset(self) -> None:
        if self.close_range is not None:
            self.close_range.reset()
        self.matched = False
        """Whether the last estimate is the close-range match's."""
        self.estimate: np.ndarray | None = None
        self.fixed = False
        """Whether the last estimate is the ring detector's own fix."""
        self.reckoned = 0
        """Frames in a row the estimate has been carried by the flow alone."""
        self.response = 0.0
        """The last flow's phase-correlation response (for diagnostics)."""
        self._known: tuple[np.ndarray, float, int] | None = None
        """The last frame the offset was known in: its image, height and step."""
        self._window: np.ndarray | None = None

    def offset(self, frame: np.ndarray, height: float, step: int) -> np.ndarray | None:
        """The offset in ``frame``, taken ``height`` m over the deck at the caller's
        frame count ``step``."""
        image = frame.astype(np.float32)
        fix = self.detector.offset(frame, height)
        self.fixed = fix is not None
        # Frames missed since the offset was last known; past one the flow spans too far.
        missed = step - self._known[2] - 1 if self._known is not None else None
        followed = self.estimate is not None and missed is not None and missed <= 1
        self.matched = False
        if fix is None and self.close_range is not None and followed:
            if height <= self.close_below:
                fix = self.close_range.offset(frame, height, self.estimate, self.close_within)
                self.matched = fix is not None
        if fix is not None:
            self.estimate, self.reckoned = fix, 0
            self._known = (image, height, step)
            return self.estimate
        if not followed or self.reckoned >= self.max_frames:
            self._lose()
            return None
        flow = self._flow(image, height)
        self.reckoned += 1
        if flow is not None:
            self.estimate = self.estimate + flow
            self._known = (image, height, step)
        elif missed:
            self._lose()
        return self.estimate

    def _lose(self) -> None:
        """The offset is no longer followed; a later close-range match searches every turn."""
        self.estimate, self.reckoned, self._known = None, 0, None
        if self.close_range is not None:
            self.close_range.reset()

    def _flow(self, image: np.ndarray, height: float) -> np.ndarray | None:
        """How far the pad moved relative to the drone (forward, left; m) since the last
        frame it was known in, or None with too weak a correlation."""
        before, before_height, _ = self._known
        size = image.shape[1], image.shape[0]
        centre = ((size[0] - 1) / 2, (size[1] - 1) / 2)
        # The earlier frame seen from the new height: the descent's zoom would otherwise
        # swamp the shift.
        zoom = cv2.getRotationMatrix2D(centre, 0.0, before_height / max(height, 0.05))
        before = cv2.warpAffine(before, zoom, size, borderMode=cv2.BORDER_REFLECT)
        if self._window is None or self._window.shape != image.shape:
            self._window = cv2.createHanningWindow(size, cv2.CV_32F)
        (dx, dy), self.response = cv2.phaseCorrelate(before, image, self._window)
        if self.response < self.min_response:
            return None
        # Image right is body right and image down body back (as the ring detector's).
        return np.array([-dy, -dx]) * height / self.detector.f
