"""A touchdown guard for any agent of the continuous landing: low down, the drone
descends only while its camera sees the pad beneath it.

A policy that has lost the pad in a gust still commands its descent, and comes down beside
the deck. Within ``below`` metres of what lies under it (the range finder's height) and
above ``floor``, the guard lets a descending set-point through only when the ring detector
of the touchdown (``PadRingDetector``) finds the pad within ``within`` metres of the
drone's centre; otherwise the set-point's vertical part is held at zero, a hover, and the
agent's lateral set-points go on steering. Below ``floor`` the pad overfills the frame and
the detector no longer finds it: a descent goes on there only if the last look above it
found the pad centred, and otherwise the drone climbs back to look again (a hover does not
hold its height, and one set-point can carry the drone through the band unseen).

With a ``heave`` timer (:class:`~deckland.agents.heave.HeaveTimer`, the hierarchy's) the
guard also times the touchdown: over a deck that it sees heave, a descent in the band over
the pad it has found is held, at most ``max_waits`` steps, while a touchdown started now is
predicted harder than one started later. The agent's lateral set-points go on steering
while it waits, so the drone holds its place over the pad, which the hierarchy's timed
hover, a stop, does not. It waits only while it is ``crest_clearance`` standard
deviations of the deck's heights (at least ``floor``) above the deck's middle height, so
that no crest meets it.
"""

from __future__ import annotations

import numpy as np

from deckland.agents.base import HeightEstimate
from deckland.agents.heave import HeaveTimer
from deckland.classic.detector import PadRingDetector

DOWN = 2
"""The continuous landing's vertical set-point (``deckland/LandingContinuous-v0``'s box:
forward, left, down-negative climb, yaw)."""


class PadGuard:
    """``agent`` (an agent of ``deckland/LandingContinuous-v0``) with the touchdown guard
    (see the module docstring); ``held`` counts the steps whose descent it stopped."""

    def __init__(
        self,
        agent,
        below: float = 2.0,
        floor: float = 1.0,
        within: float = 0.75,
        detector: PadRingDetector | None = None,
        heave: HeaveTimer | None = None,
        max_waits: int = 5,
        crest_clearance: float = 2.0,
    ) -> None:
        if not 0 < floor < below:
            raise ValueError(f"PadGuard needs 0 < floor < below, not floor={floor}, below={below}")
        self.agent = agent
        self.below, self.floor, self.within = below, floor, within
        self.detector = detector or PadRingDetector()
        self.heave, self.max_waits, self.crest_clearance = heave, max_waits, crest_clearance
        self.height_estimate = HeightEstimate()
        self.reset()

    @property
    def privileged(self) -> bool:
        """A guarded upper reference (the expert) still reads the whole ``info``."""
        return getattr(self.agent, "privileged", False)

    @property
    def action_space(self):
        return getattr(self.agent, "action_space", None)

    @property
    def control(self) -> dict | None:
        """The step the guarded agent flies (its env arguments), if it declares one."""
        return getattr(self.agent, "control", None)

    def reset(self) -> None:
        if hasattr(self.agent, "reset"):
            self.agent.reset()
        self.height_estimate.reset()
        self.height: float | None = None
        self.held = 0
        self.waits = 0
        """The steps whose descent the heave timer held."""
        self.cleared = False
        """Whether the last look in the band found the pad centred beneath the drone."""
        if self.heave is not None:
            self.heave.reset()

    def observe(self, readings) -> None:
        self.height = self.height_estimate.update(readings)
        if self.heave is not None:
            self.heave.observe(readings)
        if hasattr(self.agent, "observe"):
            self.agent.observe(readings)

    def act(self, observation: np.ndarray) -> np.ndarray:
        action = np.array(self.agent.act(observation), np.float32)
        if self.height is None:
            raise ValueError("the pad guard reads the range finder: call observe(readings) first")
        if self.height >= self.below:
            self.cleared = False  # a new descent through the band is looked at afresh
        elif self.height >= self.floor:
            offset = self.detector.offset(observation[-1], self.height)
            self.cleared = offset is not None and float(np.hypot(*offset)) <= self.within
            if action[DOWN] < 0 and not self.cleared:
                action[DOWN] = 0.0
                self.held += 1
            elif action[DOWN] < 0 and self._wait_for_the_deck():
                action[DOWN] = 0.0
                self.waits += 1
        elif action[DOWN] < 0 and not self.cleared:
            action[DOWN] = 1.0
            self.held += 1
        return action

    def _wait_for_the_deck(self) -> bool:
        """Whether the heave timer holds this descent over the pad: over a heaving deck,
        clear of its crests, with waits left, while a touchdown now is predicted hard."""
        heave = self.heave
        if heave is None or not heave.moving or self.waits >= self.max_waits:
            return False
        if heave.height_over_middle < heave.clearance(self.floor, self.crest_clearance):
            return False
        return not heave.land_now()
