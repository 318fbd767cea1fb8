"""The thesis's hierarchy for the whole landing (``deckland/Landing-v0``).

A small state machine over two trained networks and a closed-loop touchdown step:

``detection`` — the detection DQN moves the drone at 20 m until it triggers; then
``descent`` — the descent DQN centres and descends until the altimeter reads
``touchdown_height`` (1.5 m) above the deck; then
``touchdown`` — closed loop on the camera: the descent DQN looks once more; while it
asks for a move the drone makes it (at most ``max_corrections`` moves: 2 gave 0.87
landings on the pad on usv-roll-pitch, 4 gave 0.90, 6 and 10 no more), and once it
asks to descend the drone lands (the env's ``land``: descend at 0.5 m/s until contact).

Failure paths, never an exception:

* marker lost — in the descent the descent DQN asks for ``lost_after`` (6) lateral
  moves in a row without descending: it is searching, not centring (a centred drone
  descends every one or two steps). Back to ``detection`` (the detection DQN re-acquires the pad and
  triggers again), at most ``max_reacquisitions`` times;
* time out — more than ``max_detection_steps`` in one detection phase, or the
  re-acquisitions used up: ``abort``, the drone hovers (``stop``) and never lands, so
  the episode ends as a timeout, not as a landing off the pad.

The agent reads the drone's altimeter through :meth:`observe` (``height_above_deck``
of the env's ``info``, what a downward range sensor measures); everything else it
decides from the camera frames. (The template pad detector of the classic pipeline was
tried as the lost-marker test and rejected: at 84 × 84 its scores on bare texture and
on the pad overlap, so it declared the marker lost over the pad.)
"""

from __future__ import annotations

import numpy as np

# Landing-v0's actions.
MOVES = (0, 1, 2, 3)
STOP, DESCEND, LAND = 4, 5, 6
# The detection and descent tasks' own last action.
TRIGGER = SUB_DESCEND = 4

PHASES = ("detection", "descent", "touchdown", "abort")


class HierarchicalLandingAgent:
    """detection DQN → (trigger) → descent DQN → (1.5 m) → touchdown; see the module."""

    def __init__(
        self,
        detection,
        descent,
        touchdown_height: float = 1.5,
        lost_after: int = 6,
        max_reacquisitions: int = 2,
        max_detection_steps: int = 30,
        max_corrections: int = 4,
    ) -> None:
        self.detection = detection
        self.descent = descent
        self.touchdown_height = touchdown_height
        self.lost_after = lost_after
        self.max_reacquisitions = max_reacquisitions
        self.max_detection_steps = max_detection_steps
        self.max_corrections = max_corrections
        self.reset()

    def reset(self) -> None:
        self.phase = "detection"
        self.height: float | None = None
        self.steps = 0
        self.phase_steps = 0
        self.unseen = 0
        self.reacquisitions = 0
        self.corrections = 0
        self.events: list[tuple[int, str]] = []
        self.detection.reset()
        self.descent.reset()

    def observe(self, info: dict) -> None:
        """The altimeter: height above the deck below the drone, in m."""
        self.height = float(info["height_above_deck"])

    def _enter(self, phase: str, why: str) -> None:
        self.events.append((self.steps, why))
        self.phase = phase
        self.phase_steps = 0
        if phase == "detection":
            self.detection.reset()
        elif phase == "descent":
            self.descent.reset()
            self.unseen = 0

    def act(self, observation: np.ndarray) -> int:
        self.steps += 1
        self.phase_steps += 1
        if self.phase == "detection":
            action = int(self.detection.act(observation))
            if action != TRIGGER:
                if self.phase_steps > self.max_detection_steps:
                    self._enter("abort", "time out: no trigger")
                    return STOP
                return action
            self._enter("descent", "trigger")
        if self.phase == "descent":
            if self.height is not None and self.height <= self.touchdown_height:
                self._enter("touchdown", "touchdown height")
            else:
                action = int(self.descent.act(observation))
                self.unseen = 0 if action == SUB_DESCEND else self.unseen + 1
                if self.unseen >= self.lost_after:
                    if self.reacquisitions >= self.max_reacquisitions:
                        self._enter("abort", "marker lost: re-acquisitions used up")
                        return STOP
                    self.reacquisitions += 1
                    self._enter("detection", "marker lost")
                    return STOP
                return DESCEND if action == SUB_DESCEND else action
        if self.phase == "touchdown":
            action = int(self.descent.act(observation))
            if action == SUB_DESCEND or self.corrections >= self.max_corrections:
                self.events.append((self.steps, "land"))
                return LAND
            self.corrections += 1
            return action
        return STOP  # abort: hover until the episode times out
