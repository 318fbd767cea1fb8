import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.expert import body_offsets
from deckland.classic.detector import PadRingDetector
from deckland.classic.flow import PadFlowTracker


class FirstFixOnly:
    """The ring detector's fix in the first frame alone, as when the pad then overfills
    the frame."""

    def __init__(self):
        self.detector, self.calls = PadRingDetector(), 0
        self.f = self.detector.f

    def offset(self, frame, height):
        self.calls += 1
        return self.detector.offset(frame, height) if self.calls == 1 else None


def _frames(path):
    """Frames and true body-frame offsets from (forward shift, height) places over the
    pad, the drone facing along the world's x axis."""
    env = gym.make("deckland/Landing-v0", textures="single")
    _, info = env.reset(seed=0)
    pad = info["pad_position"]
    for dx, dy, height in path:
        options = {"uav_position": (pad[0] - dx, pad[1] - dy, pad[2] + height), "uav_yaw": 0.0}
        obs, info = env.reset(seed=0, options=options)
        true = body_offsets(info["offset"], info["uav_yaw"])[0][:2]
        yield obs[-1], info["height_above_deck"], true


def test_the_tracker_carries_the_last_fix_by_the_optical_flow_between_frames():
    """From a fix at 1.6 m the drone descends and drifts 0.1-0.2 m a frame while the ring
    detector finds nothing: the flow, the earlier frame zoomed to the new height, follows
    the pad to within a few centimetres. One frame with no usable flow keeps the last
    offset and the next is measured from the frame before it; a gap of two frames, or
    ``max_frames``, ends it."""
    path = [(0.2, 0.1, 1.6), (0.3, 0.0, 1.3), (0.45, -0.1, 1.0), (0.55, -0.25, 0.8)]
    tracker = PadFlowTracker(FirstFixOnly())
    for step, (frame, height, true) in enumerate(_frames(path)):
        estimate = tracker.offset(frame, height, step)
        assert estimate is not None and np.all(np.abs(estimate - true) < 0.05), (step, estimate)
        assert tracker.fixed == (step == 0) and tracker.reckoned == step
    frames = list(_frames(path[:3]))
    bridged = PadFlowTracker(FirstFixOnly())
    first = bridged.offset(*frames[0][:2], 0)
    glare = np.random.default_rng(0).integers(0, 256, frames[0][0].shape).astype(np.uint8)
    assert np.array_equal(bridged.offset(glare, frames[1][1], 1), first)
    later = bridged.offset(*frames[2][:2], 2)
    assert later is not None and np.all(np.abs(later - frames[2][2]) < 0.05), later
    gap = PadFlowTracker(FirstFixOnly())
    gap.offset(*frames[0][:2], 0)
    assert gap.offset(*frames[1][:2], 3) is None  # two frames missed: no flow
    short = PadFlowTracker(FirstFixOnly(), max_frames=1)
    for step, (frame, height, _) in enumerate(frames):
        estimate = short.offset(frame, height, step)
    assert estimate is None and short.reckoned == 0


def test_the_tracker_options_are_checked():
    with pytest.raises(ValueError, match="max_frames"):
        PadFlowTracker(max_frames=0)
    with pytest.raises(ValueError, match="at most 1"):
        PadFlowTracker(min_response=1.5)
    with pytest.raises(ValueError, match="min_response"):
        PadFlowTracker(min_response=float("nan"))


def test_the_close_range_detector_finds_the_pad_where_it_overfills_the_frame():
    """From 0.5 m down the pad overfills the frame and the ring detector finds nothing;
    matched inside the pad's own image near a guess 0.1 m off, the frame gives the pad's
    offset to within a few centimetres at each of three turns of the drone. Over the bare
    plate, and where the pad lies beyond the window around the guess, it gives none."""
    from deckland.classic.detector import PadCloseRangeDetector

    env = gym.make("deckland/Landing-v0", textures="single")
    _, info = env.reset(seed=0)
    pad = info["pad_position"]
    ring, close = PadRingDetector(), PadCloseRangeDetector()
    places = [(0.2, -0.15, 0.5, 0.0), (-0.1, 0.25, 0.35, 0.7), (0.05, 0.1, 0.25, 2.0)]
    for dx, dy, height, yaw in places:
        options = {"uav_position": (pad[0] - dx, pad[1] - dy, pad[2] + height), "uav_yaw": yaw}
        obs, info = env.reset(seed=0, options=options)
        true = body_offsets(info["offset"], info["uav_yaw"])[0][:2]
        h = info["height_above_deck"]
        assert ring.offset(obs[-1], h) is None
        close.reset()
        found = close.offset(obs[-1], h, near=true + np.array([0.1, -0.1]))
        assert found is not None and np.all(np.abs(found - true) < 0.04), (found, true)
        assert close.offset(obs[-1], h, near=true + np.array([0.8, 0.0])) is None
    options = {"uav_position": (pad[0] - 2.5, pad[1], pad[2] + 0.4), "uav_yaw": 0.0}
    obs, info = env.reset(seed=0, options=options)
    close.reset()
    assert close.offset(obs[-1], info["height_above_deck"], near=np.array([0.0, 0.0])) is None
    assert close.score < close.threshold  # searched over the pad, and no match there


def test_the_tracker_measures_the_offset_afresh_close_to_the_deck():
    """Down from a ring fix at 1.0 m in big steps to 0.2 m the flow loses the pad; with
    the close-range detector below ``close_below`` each frame is a fresh measurement, so
    the estimate follows the pad and the reckoning never starts."""
    from deckland.classic.detector import PadCloseRangeDetector

    path = [(0.1, 0.05, 1.0), (0.25, -0.1, 0.6), (0.1, 0.05, 0.35), (-0.05, 0.2, 0.2)]
    frames = list(_frames(path))
    tracker = PadFlowTracker(FirstFixOnly(), close_range=PadCloseRangeDetector(), close_below=0.7)
    flow_only = PadFlowTracker(FirstFixOnly())
    errors = []
    for step, (frame, height, true) in enumerate(frames):
        estimate = tracker.offset(frame, height, step)
        assert tracker.matched == (step > 0) and tracker.reckoned == 0
        errors.append(np.abs(estimate - true).max())
        reckoned = flow_only.offset(frame, height, step)
    assert max(errors) < 0.04, errors
    assert reckoned is None or np.abs(reckoned - frames[-1][2]).max() > 0.1
    high = PadFlowTracker(FirstFixOnly(), close_range=PadCloseRangeDetector(), close_below=0.3)
    for step, (frame, height, _) in enumerate(frames[:3]):
        high.offset(frame, height, step)
        assert not high.matched  # 1.0, 0.6 and 0.35 m: above close_below
    gap = PadFlowTracker(FirstFixOnly(), close_range=PadCloseRangeDetector(), close_below=0.7)
    gap.offset(*frames[0][:2], 0)
    assert gap.offset(*frames[1][:2], 3) is None and not gap.matched  # two frames missed
    assert gap.close_range.turn is None  # the next match searches every turn


def test_the_close_range_options_are_checked():
    from deckland.classic.detector import PadCloseRangeDetector

    with pytest.raises(ValueError, match="reduce=5 must divide image_size=84"):
        PadCloseRangeDetector(reduce=5)
    with pytest.raises(ValueError, match="turn_step=0 must be in"):
        PadCloseRangeDetector(turn_step=0)
    with pytest.raises(ValueError, match="threshold=2 is a correlation score"):
        PadCloseRangeDetector(threshold=2)
    with pytest.raises(ValueError, match="reduce must be >= 1"):
        PadCloseRangeDetector(reduce=0)
    with pytest.raises(ValueError, match="close_below shapes the close-range match"):
        PadFlowTracker(close_below=0.8)
    with pytest.raises(ValueError, match="close_below"):
        PadFlowTracker(close_range=PadCloseRangeDetector(), close_below=float("nan"))
