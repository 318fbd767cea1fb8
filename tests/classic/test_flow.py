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
