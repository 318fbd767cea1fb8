"""The thesis's hierarchy for the whole landing (``deckland/Landing-v0``).

A small state machine over two trained networks and a closed-loop touchdown step:

``detection`` — the detection DQN moves the drone at 20 m until it triggers; then
``descent`` — the descent DQN (above ``detection_centres_above``, if set, the ``centring``
DQN, by default the detection DQN, its trigger read as "descend") centres and descends
until the altimeter reads ``touchdown_height`` (2.5 m) or less above the deck; then
``touchdown`` — closed loop on the camera (:class:`PadRingDetector`): from 1.5–2.5 m the
pad fills a third to a half of the image and its size is known from the altimeter, so a
template match at that one scale both confirms that the pad is there and measures the
drone's offset from it. (The thesis hands over at 1.5 m, but a ~1 m descent step from
1.6 m ends near 0.5 m, where the pad overfills the frame and a landing comes down blind.
From ≤ 2.5 m the last step ends ≥ 1.3 m.)
While the offset exceeds ``land_within`` (0.5 m, the pad's half-side is 0.74 m) the
drone makes the ~1 m move towards it (at most ``max_corrections``); once centred it
lands (the env's ``land``: descend at 0.5 m/s until contact). With a ``heave`` timer
(:class:`~deckland.agents.heave.HeaveTimer`) a centred drone over a heaving deck hovers
instead, up to ``max_waits`` macro-steps, until a touchdown started now is predicted
gentle (or no gentler than one started later). First it descends one step, so that the
touchdown it times comes sooner (``step_down``), if it then stays ``min_wait_height``
(1 m) over the deck's middle height and ``crest_clearance`` (2) standard deviations of its
heights, so that no crest meets it while it waits. On a calm deck it lands at once.

Options tried on validation and not shipped (the docs, benchmark page, give the figures):
``last_step_floor``, the same last step down without a heave timer, where it ends no
lower than that; ``steady_drift``, that step (and the heave timer's waits) only when the
camera's last two fixes of the pad show the drone drifting no faster (m/s) than that;
``land_on_agreement``, land only when the ring detector's pad has the size the range
finder's height gives (a larger pad means the tilted beam reads the water past the deck),
with a ring detector that searches larger sizes (``PadRingDetector(scales=...)``; the
``-following`` form ships the wider search alone, ``HierarchySettings``);
``trigger_looks`` k, the detection net's trigger taken only after k + 1 triggers in a
row, the drone hovering after each but the last (a move starts the count over; the
hovers count against ``max_detection_steps``).

``blind_below`` (m; None: off; above ``touchdown_height`` and under the range finder's
reach, or no descent below it would ever have an echo): under that height the descent's
descend steps wait, hovering, until the range finder echoes in at least ``ECHO_SHARE`` of
its last ``ECHO_WINDOW_SECONDS`` of readings. A drone tilted hard into a wind it cannot
hold against has no echo from the water; its height is then the last echo carried on by
the barometer (before any echo, the barometer's alone), and it descended into the waves.
On Landing-v0's long steps the window holds one reading unless the env keeps a faster
range history (``range_hz``). ``max_blind_holds`` (None: none) aborts the try ("range
finder blind") after that many descent steps in a row under ``blind_below`` with too few
echoes, its moves included, for a drone kept low and blind can still be met by a crest;
on the continuous landing the abort climbs clear.

Failure paths, never an exception, and none of them lands off the pad:

* marker lost — in the descent the descent DQN asks for ``lost_after`` (6) lateral
  moves in a row without descending: it is searching, not centring (a centred drone
  descends every one or two steps). Back to ``detection`` (the detection DQN re-acquires
  the pad and triggers again), at most ``max_reacquisitions`` times;
* marker not confirmed — the pad is not found in two frames in a row once the descent
  is below ``confirm_height`` (3 m; a wrong trigger: the descent came down on bare
  ground), or in three at the touchdown height (between them the descent DQN may
  centre on the part in view), or the corrections are used up without centring, or a
  drifting hover has taken the drone below ``ring_min_height`` (1 m): ``abort``. Checks
  are made from 2.5–3 m, not at 1.5 m, because a hovering drone wanders vertically with
  the drift: from there it never reaches the ground, from 1.5 m it sometimes would;
* time out — more than ``max_detection_steps`` in one detection phase, or the
  re-acquisitions used up: ``abort``.

``abort``: the drone hovers (``stop``) and never lands, so the episode ends as a timeout,
not as a landing off the pad; at sea, though, a heaving deck or a wave may rise to meet a
drone hovering low, and Landing-v0 has no climb to keep it clear. On the continuous
landing an abort may instead climb clear and start again from detection or the descent (a go-around,
``SetPointHierarchy(go_arounds=...)``, :meth:`HierarchicalLandingAgent.go_around`).
The agent reads the drone's range finder (its barometer beyond the range finder's reach)
through :meth:`observe`; everything else it decides from the camera frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deckland import checks
from deckland.agents.base import HeightEstimate
from deckland.agents.expert import CONTINUOUS_GAIN, lateral_setpoints
from deckland.agents.heave import DeckFollower, HeaveTimer
from deckland.classic.detector import ALTIMETER_BAND, PadCloseRangeDetector, PadRingDetector
from deckland.classic.flow import PadFlowTracker
from deckland.envs.base import SETTLE_SECONDS, number_argument
from deckland.envs.continuous import SETPOINT_SCALE
from deckland.envs.descent import DESCEND_STEP
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.landing import LandingCore
from deckland.envs.tasks import TASKS, DescentAction, DetectionAction
from deckland.envs.tasks import LandingAction as Landing

PHASES = ("detection", "descent", "touchdown", "abort")
GO_AROUND_PHASES = ("detection", "descent")
"""Where a go-around's new try may start."""
TRIGGER = DetectionAction.TRIGGER
SUB_DESCEND = DescentAction.DESCEND
"""The sub-tasks' own last actions; their moves 0-3 are Landing-v0's moves."""
_STEPS = {Landing(k): action for k, action in enumerate(LandingCore.actions)}
STEP_MOVE = {k: np.array(a.command[:2]) * a.seconds for k, a in _STEPS.items() if a.seconds > 0}
"""m, body forward and left: where each timed step moves the drone in still air."""
STEP_SECONDS = {k: a.seconds for k, a in _STEPS.items() if a.seconds > 0}


ECHO_WINDOW_SECONDS = 2.0
"""s: the range finder's recent readings that ``blind_below`` counts echoes in."""
ECHO_SHARE = 0.5
"""The share of those readings with an echo that lets a descent below ``blind_below`` go on:
one echo now and then, as a drone tilted hard into the wind gets, is not enough."""


class HierarchicalLandingAgent:
    """detection DQN → (trigger) → descent DQN → (2.5 m) → touchdown; see the module."""

    def __init__(
        self,
        detection,
        descent,
        touchdown_height: float = 2.5,
        lost_after: int = 6,
        max_reacquisitions: int = 2,
        max_detection_steps: int = 30,
        max_corrections: int = 4,
        land_within: float = 0.5,
        confirm_height: float = 3.0,
        ring_min_height: float = 1.0,
        touchdown: PadRingDetector | None = None,
        detection_centres_above: float | None = None,
        heave: HeaveTimer | None = None,
        max_waits: int = 5,
        step_down: bool = True,
        min_wait_height: float = 1.0,
        crest_clearance: float = 2.0,
        last_step_floor: float | None = None,
        steady_drift: float | None = None,
        land_on_agreement: bool = False,
        trigger_looks: int = 0,
        centring=None,
        blind_below: float | None = None,
        max_blind_holds: int | None = None,
    ) -> None:
        if centring is not None and detection_centres_above is None:
            raise ValueError(
                "a centring net centres above detection_centres_above: set that height too"
            )
        self.detection = detection
        self.descent = descent
        self.centring = centring
        self.touchdown_height = touchdown_height
        self.lost_after = lost_after
        self.max_reacquisitions = max_reacquisitions
        self.max_detection_steps = max_detection_steps
        self.max_corrections = max_corrections
        self.land_within = land_within
        self.confirm_height = confirm_height
        self.ring_min_height = ring_min_height
        self.touchdown = touchdown or PadRingDetector()
        self.detection_centres_above = detection_centres_above
        self.heave = heave
        self.deck_timer: HeaveTimer | None = None
        """A heave timer fed outside the hierarchy (``SetPointHierarchy(low_over_middle=
        True)`` sets its follower's), over whose deck middle the drone's height over the
        deck is measured where the hierarchy has no heave timer of its own."""
        self.max_waits = max_waits
        self.step_down = step_down
        self.min_wait_height = min_wait_height
        self.crest_clearance = crest_clearance
        self.last_step_floor = last_step_floor
        self.steady_drift = steady_drift
        self.land_on_agreement = land_on_agreement
        self.trigger_looks = trigger_looks
        self.blind_below = checks.optional(
            checks.positive_number, "HierarchicalLandingAgent blind_below", blind_below
        )
        self.max_blind_holds = checks.optional(
            checks.positive_int, "HierarchicalLandingAgent max_blind_holds", max_blind_holds
        )
        if self.max_blind_holds is not None and self.blind_below is None:
            raise ValueError(
                "HierarchicalLandingAgent max_blind_holds counts blind_below's holds: set"
                " blind_below too"
            )
        if self.blind_below is not None and self.blind_below <= touchdown_height:
            raise ValueError(
                f"HierarchicalLandingAgent blind_below={self.blind_below} guards the descent,"
                f" which ends at touchdown_height={touchdown_height}: set it higher"
            )
        self.reset()

    def reset(self) -> None:
        self.height: float | None = None
        self.echo_share = 0.0
        """The share of the range finder's readings of the last ``ECHO_WINDOW_SECONDS``
        with an echo (kept only with ``blind_below``)."""
        self.steps = 0
        self.events: list[tuple[int, str]] = []
        self.height_estimate = HeightEstimate()
        self._new_attempt()
        self.phase = "detection"
        self.phase_steps = 0
        self.detection.reset()
        self.descent.reset()
        if self.centring is not None:
            self.centring.reset()
        if self.heave is not None:
            self.heave.reset()

    def _new_attempt(self) -> None:
        """Forget what one try at the pad used up or saw (its re-acquisitions, corrections,
        confirmation and fixes); the height, the heave timer and the events carry on."""
        self.unseen = 0
        self.looks = 0
        self.reacquisitions = 0
        self.corrections = 0
        self.unconfirmed = 0
        self.confirmed = False
        self.blind_steps = 0
        self.waits = 0
        self.lowered = False
        self.fix: np.ndarray | None = None
        self.last_fix: tuple[np.ndarray, int] | None = None
        self.drift: float | None = None

    def go_around(self, phase: str = "detection") -> None:
        """Start again after an abort, as a fresh try, from ``phase``: detection, or the
        descent, whose net centres on the pad in view (the caller has climbed clear first:
        ``SetPointHierarchy(go_arounds=...)``)."""
        if self.phase != "abort":
            raise RuntimeError(f"a go-around follows an abort, not the {self.phase} phase")
        if phase not in GO_AROUND_PHASES:
            raise ValueError(
                f"a go-around starts again from {' or '.join(GO_AROUND_PHASES)}, not {phase!r}"
            )
        self._new_attempt()
        self._enter(phase, "go-around")

    def abort(self, why: str) -> None:
        """End this try as the hierarchy's own checks would (``why``: the event), for a
        touchdown flown outside it (``SetPointHierarchy(centre_seconds=...)``)."""
        if self.phase == "abort":
            raise RuntimeError(f"this try has already aborted; it cannot abort again ({why})")
        self._enter("abort", why)

    def observe(self, readings) -> None:
        """The drone's height above what is below it, from its range finder (its barometer
        beyond the range finder's reach), and the deck's motion for the heave timer."""
        self.height = self.height_estimate.update(readings)
        if self.blind_below is not None:
            history = np.asarray(readings["range_history"], dtype=float).reshape(-1, 3)
            if len(history) == 0:
                self.echo_share = 0.0
            else:
                latest = history[:, 0].max()
                recent = history[history[:, 0] >= latest - ECHO_WINDOW_SECONDS]
                self.echo_share = float(np.mean(np.isfinite(recent[:, 1])))
        if self.heave is not None:
            self.heave.observe(readings)

    def _timed_touchdown(self, observation: np.ndarray) -> int:
        """Lowered over a heaving deck, one step after the camera found the drone centred:
        correct a drift the camera sees, else wait for a quiet deck and land. The failure
        paths are the touchdown's: the pad not found in three frames in a row, or a
        drift the corrections cannot take out, and the drone hovers, never lands."""
        offset = self._locate(observation)
        if offset is None:
            # This low a crest may fill the frame with the pad; a few frames may miss it.
            self.unconfirmed += 1
            if self.unconfirmed >= 3:
                self._enter("abort", "marker not confirmed at the timed touchdown")
            return Landing.STOP
        self.unconfirmed = 0
        if np.any(np.abs(offset) > self.land_within):
            if self.corrections >= self.max_corrections:
                self._enter("abort", "not centred: corrections used up")
                return Landing.STOP
            self.corrections += 1
            return _move_towards(offset)
        return self._land_or_wait()

    def _land_or_wait(self) -> int:
        """Centred: land, or hover a step (at most ``max_waits``) while the heave timer
        predicts a hard touchdown or, with ``land_on_agreement``, while the range finder
        reads past the deck (the pad looks nearer than it says: a gust's tilt or an
        offset points the beam at the water), the moment a touchdown drifts off the pad."""
        # Waiting for a quiet deck pays in still air; in a gust the drone drifts off as it waits.
        timed = self.heave is not None and self.heave.moving and self._steady()
        hard = timed and not self.heave.land_now()
        beside = self.land_on_agreement and not self.touchdown.altimeter_agrees
        if (hard or beside) and self.waits < self.max_waits:
            self.waits += 1
            return Landing.STOP
        if beside:
            self._enter("abort", "range finder off the deck")
            return Landing.STOP
        self.events.append((self.steps, "land"))
        return Landing.LAND

    def _step_floor(self) -> float | None:
        """The lowest height over the deck a last descend step before the touchdown may
        end at, or None for no such step: clear of the crests over a heaving deck the
        heave timer watches, else ``last_step_floor``."""
        if self.heave is not None and self.heave.moving and self.step_down:
            return self._clearance()
        return self.last_step_floor

    def _clearance(self) -> float:
        """How high over the deck's middle height the drone must stay while it waits, so that a
        crest does not meet it."""
        return self.heave.clearance(self.min_wait_height, self.crest_clearance)

    def _height_over_deck(self) -> float:
        """The drone's height over the deck: over its middle height when a heave timer
        (its own, else ``deck_timer``) sees it move (a rising deck is no drifting hover),
        else the range finder's."""
        timer = self.heave if self.heave is not None else self.deck_timer
        if timer is not None and timer.moving:
            return timer.height_over_middle
        return self.height

    def enter_touchdown(self) -> None:
        """Start at the touchdown phase, as at the touchdown height (for trials of the
        touchdown alone, ``deckland.studies.heave_timing``)."""
        self._enter("touchdown", "at the touchdown height")

    def _enter(self, phase: str, why: str) -> None:
        self.events.append((self.steps, why))
        self.phase = phase
        self.phase_steps = 0
        if phase == "detection":
            self.detection.reset()
            self.looks = 0
        elif phase == "descent":
            self.descent.reset()
            if self.centring is not None:
                self.centring.reset()
            self.unseen = 0

    def _descent_action(self, observation: np.ndarray) -> int:
        """The descent's move or descend. Above ``detection_centres_above`` the centring net
        (or the detection net) chooses, a trigger meaning "centred: descend" (see
        ``shipped_hierarchy``)."""
        high = self.detection_centres_above is not None and self.height is not None
        if high and self.height > self.detection_centres_above:
            centre = self.detection if self.centring is None else self.centring
            action = int(centre.act(observation))
            return SUB_DESCEND if action == TRIGGER else action
        return int(self.descent.act(observation))

    def _locate(self, observation: np.ndarray) -> np.ndarray | None:
        """The pad's offset by the ring detector, and from it and the last one the drift:
        how fast (m/s) the pad moved in the image beyond what the step between them
        commanded (the wind's push and the deck's sway)."""
        self.fix = self.touchdown.offset(observation[-1], self.height)
        if self.fix is not None and self.last_fix is not None:
            before, step = self.last_fix
            unexplained = self.fix - (before - STEP_MOVE[step])
            self.drift = float(np.hypot(*unexplained)) / STEP_SECONDS[step]
        return self.fix

    def _blind(self) -> bool:
        """Whether the descent is below ``blind_below`` with the range finder echoing in
        fewer than ``ECHO_SHARE`` of its readings of the last ``ECHO_WINDOW_SECONDS``."""
        if self.blind_below is None or self.height is None or self.height > self.blind_below:
            return False
        return self.echo_share < ECHO_SHARE

    def _steady(self) -> bool:
        """Whether the camera saw the drone hold still enough for a last step down: the
        step takes seconds, and in a gusty wind they are what drifts a touchdown off."""
        return self.steady_drift is None or (
            self.drift is not None and self.drift <= self.steady_drift
        )

    def act(self, observation: np.ndarray) -> int:
        self.fix = None
        action = self._act(observation)
        self.last_fix = (self.fix, action) if self.fix is not None and action in STEP_MOVE else None
        return action

    def _act(self, observation: np.ndarray) -> int:
        self.steps += 1
        self.phase_steps += 1
        if self.phase == "detection":
            action = int(self.detection.act(observation))
            if action != TRIGGER:
                if self.phase_steps > self.max_detection_steps:
                    self._enter("abort", "time out: no trigger")
                    return Landing.STOP
                self.looks = 0
                return action
            if self.looks < self.trigger_looks:
                # Hover and ask again, so that a trigger made on one frame alone never
                # starts the descent.
                self.looks += 1
                return Landing.STOP
            self._enter("descent", "trigger")
            self.confirmed, self.unconfirmed = False, 0
        if self.phase == "descent":
            if self.height is not None and self.height <= self.touchdown_height:
                self._enter("touchdown", "touchdown height")
            else:
                if not self.confirmed and self.height is not None:
                    if self.height <= self.confirm_height:
                        if self._locate(observation) is not None:
                            self.confirmed = True
                        else:
                            self.unconfirmed += 1
                            if self.unconfirmed >= 2:
                                self._enter("abort", "marker not confirmed in the descent")
                            return Landing.STOP  # hold the height and look again
                elif self.steady_drift is not None and self.height is not None:
                    if self.height <= self.confirm_height:
                        self._locate(observation)  # the drift, for the touchdown's step down
                action = self._descent_action(observation)
                # Lateral moves mean "searching" only while the pad is unconfirmed: once
                # the camera has found it below 3 m they are the rocking deck's sway.
                searching = action != SUB_DESCEND and not self.confirmed
                self.unseen = self.unseen + 1 if searching else 0
                if self.unseen >= self.lost_after:
                    if self.reacquisitions >= self.max_reacquisitions:
                        self._enter("abort", "marker lost: re-acquisitions used up")
                        return Landing.STOP
                    self.reacquisitions += 1
                    self._enter("detection", "marker lost")
                    return Landing.STOP
                blind = self._blind()
                self.blind_steps = self.blind_steps + 1 if blind else 0
                limit = self.max_blind_holds
                if limit is not None and self.blind_steps >= limit:
                    # Low and blind, the descent net's moves between its held descends keep
                    # it there, where a crest still reaches it: climb clear.
                    self._enter("abort", "range finder blind")
                    return Landing.STOP
                if action == SUB_DESCEND and blind:
                    # With no echo beneath it the height is carried on by the barometer from
                    # the last echo: a crest or the deck can meet a drone that reads higher.
                    return Landing.STOP
                return Landing.DESCEND if action == SUB_DESCEND else action
        if self.phase == "touchdown" and self.lowered:
            return self._timed_touchdown(observation)  # may enter "abort"
        if self.phase == "touchdown":
            if self._height_over_deck() < self.ring_min_height:
                # Only a drifting hover gets this low over the deck's middle (or, with no
                # heave timer, over what the range finder sees); the pad overfills the frame
                # and its ring is not whole, and landing unseen is what must never happen.
                self._enter("abort", "too low to see the pad whole")
                return Landing.STOP
            offset = self._locate(observation)
            if offset is None:
                # Not in view: a rolling deck may have tipped it away, or the descent
                # ended up to 0.75 m off and part of the pad lies outside the frame.
                self.unconfirmed += 1
                if self.unconfirmed >= 3:
                    self._enter("abort", "marker not confirmed at touchdown")
                    return Landing.STOP
                action = int(self.descent.act(observation))
                if action != SUB_DESCEND and self.corrections < self.max_corrections:
                    self.corrections += 1
                    return action  # the descent DQN sees the part in view: centre on it
                return Landing.STOP  # look again
            self.unconfirmed = 0
            if np.all(np.abs(offset) <= self.land_within):
                floor = self._step_floor()
                lowered = self._height_over_deck() - DESCEND_STEP
                if floor is not None and lowered >= floor and self._steady():
                    # Closer to the deck the touchdown comes sooner: the deck's motion is
                    # predictable only a few seconds ahead, and the wind has less time to
                    # drift the open-loop land off the pad.
                    self.lowered = True
                    self.events.append((self.steps, "lowered for the touchdown"))
                    return Landing.DESCEND
                return self._land_or_wait()
            if self.corrections >= self.max_corrections:
                self._enter("abort", "not centred: corrections used up")
                return Landing.STOP
            self.corrections += 1
            return _move_towards(offset)
        return Landing.STOP  # abort: hover until the episode times out


ABORT_REASONS = ("time out", "marker", "not centred", "too low", "range finder")
"""How the events that abort or lose the marker begin (``events`` also holds the others)."""


def landing_ending(record: dict, agent) -> str:
    """How a landing episode ended, for diagnoses: ``landed``, how its touchdown failed, or
    the phase the time-out found the hierarchy ``agent`` in, with its last try's last event
    that aborted or lost the marker and how many go-arounds came before that try (an
    agent without phases, the expert: ``time-out``).
    ``record``: ``run_episode``'s."""
    if record["success"]:
        return "landed"
    if "impact_speed" in record:
        if not record["touchdown_on_pad"]:
            return "touchdown off the pad"
        return "touchdown too hard" if record["impact_speed"] > 1.0 else "touchdown too steep"
    if not hasattr(agent, "phase"):
        return "time-out"
    whys = [why for _, why in agent.events]
    tries = whys.count("go-around")
    if tries:
        whys = whys[len(whys) - whys[::-1].index("go-around") :]  # the last try's alone
    aborts = [why for why in whys if why.startswith(ABORT_REASONS)]
    after = f", after {tries} go-around{'s' * (tries > 1)}" if tries else ""
    return f"time-out in {agent.phase}" + (f" ({aborts[-1]}{after})" if aborts else after)


def _move_towards(offset) -> int:
    """The ~1 m move along the larger of the pad's offsets (forward, left positive)."""
    if abs(offset[0]) >= abs(offset[1]):
        return Landing.FORWARD if offset[0] > 0 else Landing.BACKWARD
    return Landing.LEFT if offset[1] > 0 else Landing.RIGHT


def _setpoint_of(action: Landing) -> np.ndarray:
    """The continuous task's set-point that moves the drone as far as the macro-action
    ``action`` does (the set-point is held ``MOVE_SECONDS``, a descend step twice that)."""
    macro = _STEPS[action]
    return (np.array(macro.command) * macro.seconds / MOVE_SECONDS / SETPOINT_SCALE).astype(
        np.float32
    )


_MOVES = (Landing.FORWARD, Landing.BACKWARD, Landing.LEFT, Landing.RIGHT)

CLIMB = np.array([0.0, 0.0, 1.0, 0.0], np.float32)
"""The continuous landing's set-point that climbs straight up at full rate."""

CENTRING_RATE = CONTINUOUS_GAIN / MOVE_SECONDS
"""1/s: the share of the pad's offset the last descent's lateral set-point covers per
second by default, the expert's (``lateral_setpoints``)."""

FOLLOWING_HOLD_SECONDS = 0.5
"""s: the continuous landing's step for a last descent that follows the deck (with no
settle): a quarter of a 2-s hold, short beside the hulls' heave periods of several
seconds."""


def _option_needing(name: str, value, does: str, needed: str, needed_value) -> float | None:
    """``SetPointHierarchy``'s optional positive option ``name`` checked, and refused where
    the option ``needed`` that it works with is not given (``does``: what it does with it)."""
    checked = checks.optional(checks.positive_number, f"SetPointHierarchy {name}", value)
    if checked is not None and needed_value is None:
        raise ValueError(f"SetPointHierarchy {name} {does}: give {needed} too")
    return checked


class SetPointHierarchy:
    """The hierarchy on ``deckland/LandingContinuous-v0``: each of its steps flown as the
    set-point that goes as far, and its ``land`` replaced by a closed-loop descent.

    ``land`` descends open loop at 0.5 m/s until contact, the 3–5 s in which a gust
    carries the drone off the pad. Here the drone descends at the same speed one held
    set-point at a time, and each frame's fix of the pad (the ring detector, at the
    range finder's height) steers the set-point towards it as the expert's does
    (``lateral_setpoints``); where the pad overfills the frame, below about 1 m, the last
    fix is held no longer: it descends straight down.

    ``hold_seconds`` shorter than ``MOVE_SECONDS`` flies the env's shorter steps
    (``LandingContinuous-v0(hold_seconds=..., settle_seconds=0)``, :attr:`control`): each of
    the hierarchy's steps as that many held set-points and as many hovering ones (the
    settle), its networks shown the frames at the ends of its steps, as they learnt; the
    last descent and a wave-off's climb are flown step by step. With a ``follower``
    (:class:`~deckland.agents.heave.DeckFollower`) the last descent's vertical set-point
    follows the deck's heave down, which only a short step can do.

    ``go_arounds`` k: the first k aborts are not final. The drone climbs at full rate
    until the altimeter reads ``go_around_height``, and the hierarchy starts again from
    ``go_around_phase`` (detection, or the descent) as a fresh try
    (:meth:`HierarchicalLandingAgent.go_around`), where an abort
    would otherwise hover for the rest of the episode. Only a later abort waves off
    (``abort_climb_to``) or hovers. ``go_around_spread`` (m; None: off) allows a go-around
    only where the deck's heave, as the follower's heave timer measured it when the abort
    came (its heights' spread, :attr:`~deckland.agents.heave.HeaveTimer.spread`), is no
    larger: in a rough sea a second try risks a hard touchdown, and the abort stands.

    ``centre_seconds`` (s; None: off) flies the touchdown's centring closed loop on the
    short step: where the hierarchy's touchdown would make its ~1 m move towards a fix, a
    hierarchy step long, each frame's fix steers the set-point towards the pad instead,
    while the drone keeps the touchdown height over the deck (with the follower; else it
    holds its height). Once the fix is within the hierarchy's ``land_within`` the last
    descent starts. A frame without a fix hands the touchdown back to the hierarchy (its
    looks, and the descent net's moves towards the part of the pad in view), and the try
    aborts once its closed-loop centring has lasted ``centre_seconds``.
    ``closed_descent_below`` (m; None: off; with ``centre_seconds``) flies the descent
    closed loop too, once the altimeter reads that height or less and the ring detector
    has a fix, for the descent net's 1-m moves overshoot the pad in a gust near the
    ground: each frame's fix steers the set-point towards the pad, and the drone closes
    on the deck at ``descent_setpoint`` of the full 0.5 m/s while the fix is within
    ``land_within``, else holds its height over the deck to centre (those steps count
    towards ``centre_seconds``). Its fixes below the hierarchy's ``confirm_height``
    confirm the pad. At the touchdown height, or on a frame without a fix, it hands the
    descent back to the hierarchy.
    ``descend_settle_seconds`` (s; None: the settle of every step, ``SETTLE_SECONDS``)
    is the hover after each descend step on the short step: shorter, the descent takes
    less of the episode's time, at the cost of networks shown frames taken sooner after a
    descent than the ones they learnt on. ``descend_settle_above`` (m; None: at every
    height) keeps that shorter hover to the descend steps begun with the altimeter reading
    more than that, so that the descent near the deck keeps its settle, and with it the
    range readings the follower's heave timer fits the deck to.
    ``reckoned_frames`` k (None: off) steers the last descent, in frames where the ring
    detector finds no ring (below about 1 m the pad overfills the frame), on the last fix
    carried on by the camera's optical flow (:class:`~deckland.classic.flow.PadFlowTracker`),
    for up to k frames in a row, where it would otherwise steer nowhere while a gust or
    the deck's sway carries the pad away. ``close_range_below`` (m; None: off) has that
    tracker, in frames without a ring taken at most that high over the deck, first match
    the frame inside the pad's own image near the last offset
    (:class:`~deckland.classic.detector.PadCloseRangeDetector`): a measurement where the
    flow's correlation weakens close to the deck, and the reckoning starts again from it.
    ``relocate_lost`` (with a follower) has a last descent over a deck the follower closes
    on at its crests climb back to the touchdown height over the deck on a frame with no
    fix, the ring detector's nor the flow's, where the ring is whole again; the close goes
    on from the next fix. ``descend_floor`` (m; None: off; at most the touchdown height)
    cuts the descent's descend step under way, its settle's hovers included, once the
    altimeter reads that much or less: the rest of the step keeps that height over the
    deck (with the follower; else it hovers), and the hierarchy's next step starts from
    there.
    ``centring_rate`` (1/s) is the share of the fix's offset a lateral set-point covers
    per second, in the centring and the last descent (the expert's by default).
    ``descent_within`` (m; None: off) holds the last descent's height, above the
    hierarchy's ``ring_min_height``, while the fix lies farther off than that on either
    axis. ``centre_spread`` (m; None: off) flies the closed loop only over a deck whose
    heave the follower's heave timer measures spreading no more, as ``go_around_spread``
    does the go-around: over a rougher one the hierarchy's own touchdown aborts more
    often, and its aborts keep the drone off a deck that would meet it hard.
    ``low_over_middle`` (with a follower) has the hierarchy measure the drone's height
    over the deck, for its check that a drifting hover has not taken it below
    ``ring_min_height``, over the deck's middle height from the follower's heave timer
    where that timer sees the deck move: at the touchdown height over a rough deck a
    passing crest comes within that of the drone, and the range reading alone aborts
    the try. The hierarchy's last step down (``last_step_floor``) is then measured over
    that middle height too."""

    def __init__(
        self,
        hierarchy: HierarchicalLandingAgent,
        descent_setpoint: float = 1.0,
        abort_climb_to: float | None = None,
        hold_seconds: float = MOVE_SECONDS,
        follower: DeckFollower | None = None,
        go_arounds: int = 0,
        go_around_height: float = 12.0,
        go_around_spread: float | None = None,
        go_around_phase: str = "detection",
        centre_seconds: float | None = None,
        centring_rate: float = CENTRING_RATE,
        descent_within: float | None = None,
        centre_spread: float | None = None,
        closed_descent_below: float | None = None,
        reckoned_frames: int | None = None,
        descend_settle_seconds: float | None = None,
        descend_settle_above: float | None = None,
        close_range_below: float | None = None,
        descend_floor: float | None = None,
        relocate_lost: bool = False,
        low_over_middle: bool = False,
    ) -> None:
        hold = number_argument("hold_seconds", hold_seconds)
        holds, settles = (MOVE_SECONDS / hold, SETTLE_SECONDS / hold) if hold > 0 else (0, 0)
        if not all(k >= 1 and abs(k - round(k)) < 1e-9 for k in (holds, settles)):
            raise ValueError(
                f"hold_seconds={hold_seconds!r} must divide MOVE_SECONDS={MOVE_SECONDS:g} s and"
                f" the settle's {SETTLE_SECONDS:g} s (each of the hierarchy's steps is a whole"
                " number of the env's), e.g. 0.5"
            )
        self.repeats, self.hovers = round(holds), round(settles)
        """Each hierarchy step in the env's steps: held set-points, then hovering ones."""
        self.descend_hovers = self.hovers
        """The hovering steps after a descend step."""
        if descend_settle_seconds is not None:
            settle = checks.number(
                "SetPointHierarchy descend_settle_seconds", descend_settle_seconds, minimum=0.0
            )
            steps = settle / hold
            whole = self.repeats > 1 and abs(steps - round(steps)) < 1e-9
            if not (whole and settle <= SETTLE_SECONDS):
                raise ValueError(
                    f"SetPointHierarchy descend_settle_seconds={descend_settle_seconds!r} must"
                    f" be whole short steps of hold_seconds under {MOVE_SECONDS:g} s, at most"
                    f" the settle's {SETTLE_SECONDS:g} s, e.g. 0 or 1"
                )
            self.descend_hovers = round(steps)
        self.descend_settle_above = _option_needing(
            "descend_settle_above",
            descend_settle_above,
            "keeps descend_settle_seconds' shorter hover high up",
            "descend_settle_seconds",
            descend_settle_seconds,
        )
        self.hold_seconds = hold
        self.control = {
            "hold_seconds": hold,
            "settle_seconds": 0.0 if self.repeats > 1 else SETTLE_SECONDS,
        }
        """The env's step this agent flies (``LandingContinuous-v0``'s arguments)."""
        if follower is not None:
            self._require_short_step("a DeckFollower needs a short step to follow the deck")
        self.follower = follower
        self.hierarchy = hierarchy
        self.descent_setpoint = descent_setpoint
        """The final descent's set-point as a share of full descent (1: 0.5 m/s, as
        ``land``; 0.5 was tried on validation and is not the default, docs: benchmark)."""
        self.abort_climb_to = checks.optional(
            checks.positive_number, "SetPointHierarchy abort_climb_to", abort_climb_to
        )
        """m over what the altimeter sees: an abort climbs at full rate until it reads this
        much, then hovers (a wave-off), where Landing-v0's abort can only hover, low over a
        deck whose heave may rise to meet it. None: it hovers where it is."""
        self.go_arounds = checks.integer("SetPointHierarchy go_arounds", go_arounds, minimum=0)
        self.go_around_height = checks.positive_number(
            "SetPointHierarchy go_around_height", go_around_height
        )
        self.go_around_spread = checks.optional(
            checks.number, "SetPointHierarchy go_around_spread", go_around_spread, minimum=0.0
        )
        if go_around_phase not in GO_AROUND_PHASES:
            raise ValueError(
                f"SetPointHierarchy go_around_phase={go_around_phase!r}: use one of"
                f" {', '.join(GO_AROUND_PHASES)}"
            )
        self.go_around_phase = go_around_phase
        if self.go_arounds == 0 and go_around_phase != "detection":
            raise ValueError(
                "SetPointHierarchy go_around_phase shapes the go-arounds: give go_arounds=1 or more"
            )
        if self.go_arounds == 0 and go_around_spread is not None:
            raise ValueError(
                "SetPointHierarchy go_around_spread gates the go-arounds: give go_arounds=1 or more"
            )
        if self.go_around_spread is not None and follower is None:
            raise ValueError(
                "SetPointHierarchy go_around_spread reads the deck's heave from a follower's"
                " heave timer: give follower=DeckFollower() too"
            )
        if centre_seconds is not None:
            self._require_short_step(
                "SetPointHierarchy centre_seconds flies the centring on a short step"
            )
        self.centre_seconds = checks.optional(
            checks.positive_number, "SetPointHierarchy centre_seconds", centre_seconds
        )
        self.centring_rate = checks.positive_number(
            "SetPointHierarchy centring_rate", centring_rate
        )
        if self.centring_rate * hold > 1.0:
            raise ValueError(
                f"SetPointHierarchy centring_rate={centring_rate!r} covers more than the whole"
                f" offset in one {hold:g}-s set-point and overshoots the pad: give at most"
                f" {1.0 / hold:g}"
            )
        self.descent_within = checks.optional(
            checks.positive_number, "SetPointHierarchy descent_within", descent_within
        )
        if self.descent_within is not None and self.descent_within >= hierarchy.land_within:
            raise ValueError(
                f"SetPointHierarchy descent_within={descent_within!r} holds nothing: the last"
                f" descent starts within the hierarchy's land_within={hierarchy.land_within:g}"
                " m; give less"
            )
        self.centre_spread = checks.optional(
            checks.number, "SetPointHierarchy centre_spread", centre_spread, minimum=0.0
        )
        if self.centre_spread is not None and centre_seconds is None:
            raise ValueError(
                "SetPointHierarchy centre_spread gates the closed-loop centring: give"
                " centre_seconds too"
            )
        if self.centre_spread is not None and follower is None:
            raise ValueError(
                "SetPointHierarchy centre_spread reads the deck's heave from a follower's"
                " heave timer: give follower=DeckFollower() too"
            )
        self.closed_descent_below = _option_needing(
            "closed_descent_below",
            closed_descent_below,
            "hands its descent to the touchdown's closed loop",
            "centre_seconds",
            centre_seconds,
        )
        if self.closed_descent_below is not None and (
            self.closed_descent_below <= hierarchy.touchdown_height
        ):
            raise ValueError(
                f"SetPointHierarchy closed_descent_below={closed_descent_below!r} flies no"
                f" descent: the touchdown starts at {hierarchy.touchdown_height:g} m; give more"
            )
        self.reckoned_frames = checks.optional(
            checks.integer, "SetPointHierarchy reckoned_frames", reckoned_frames, minimum=1
        )
        if self.reckoned_frames is not None:
            self._require_short_step(
                "SetPointHierarchy reckoned_frames follows the pad from frame to frame"
            )
        self.close_range_below = _option_needing(
            "close_range_below",
            close_range_below,
            "measures the reckoned offset afresh",
            "reckoned_frames",
            self.reckoned_frames,
        )
        self.descend_floor = checks.optional(
            checks.positive_number, "SetPointHierarchy descend_floor", descend_floor
        )
        if self.descend_floor is not None:
            self._require_short_step("SetPointHierarchy descend_floor cuts a step short")
            if self.descend_floor > hierarchy.touchdown_height:
                raise ValueError(
                    f"SetPointHierarchy descend_floor={descend_floor!r} would keep the descent"
                    f" above the touchdown height {hierarchy.touchdown_height:g} m, which it"
                    f" then never reaches: give at most {hierarchy.touchdown_height:g}"
                )
        self.relocate_lost = bool(relocate_lost)
        if self.relocate_lost and follower is None:
            raise ValueError(
                "SetPointHierarchy relocate_lost climbs back over a deck the follower closes"
                " on at its crests: give follower=DeckFollower(crest_spread=...) too"
            )
        self.low_over_middle = bool(low_over_middle)
        if self.low_over_middle and follower is None:
            raise ValueError(
                "SetPointHierarchy low_over_middle measures over the deck's middle from a"
                " follower's heave timer: give follower=DeckFollower() too"
            )
        if self.low_over_middle and hierarchy.heave is not None:
            raise ValueError(
                "SetPointHierarchy low_over_middle measures over the deck's middle as the"
                " hierarchy's own heave timer already does: drop one of them"
            )
        # Cleared as well as set, so that a hierarchy wrapped again reads no stale timer.
        hierarchy.deck_timer = follower.timer if self.low_over_middle else None
        if self.reckoned_frames is None:
            self.tracker = None
        elif self.close_range_below is None:
            self.tracker = PadFlowTracker(hierarchy.touchdown, max_frames=self.reckoned_frames)
        else:
            self.tracker = PadFlowTracker(
                hierarchy.touchdown,
                max_frames=self.reckoned_frames,
                close_range=PadCloseRangeDetector.like(hierarchy.touchdown),
                close_below=self.close_range_below,
            )
        """Follows the pad from frame to frame in the closed loop and the last descent."""
        self.action_space = TASKS["continuous"].action_space()
        self.setpoints = {a: _setpoint_of(a) for a in _STEPS if _STEPS[a].seconds > 0}
        self.reset()

    def _require_short_step(self, what: str) -> None:
        """A ValueError saying ``what`` needs the short step, unless this agent flies one."""
        if self.repeats == 1:
            raise ValueError(f"{what}: give hold_seconds under {MOVE_SECONDS:g}, e.g. 0.5")

    def reset(self) -> None:
        self.hierarchy.reset()
        self.final = False
        self.go_arounds_flown = 0
        self.abort_goes_around: bool | None = None
        """Whether the abort under way goes around (None: no abort under way)."""
        self.closed_loop = False
        """Whether the closed loop flies the touchdown's centring, or the descent, now."""
        self.closed_loop_steps = 0
        """Its short steps in this try."""
        self.queue: list[np.ndarray] = []
        """The rest of a hierarchy's step in the env's shorter steps."""
        self.queue_descends = False
        """Whether that step is a descend step."""
        self.keeping = 0
        """Short steps left of a descend step cut at ``descend_floor``."""
        self.stack: np.ndarray | None = None
        """The frames at the ends of the hierarchy's last steps (its networks' input)."""
        self.env_steps = 0
        """The env's steps so far: the tracker's frame count."""
        if self.follower is not None:
            self.follower.reset()
        if self.tracker is not None:
            self.tracker.reset()

    def observe(self, readings) -> None:
        self.hierarchy.observe(readings)
        if self.follower is not None:
            self.follower.observe(readings)

    def enter_final_descent(self) -> None:
        """Start at the last descent, as where the hierarchy would land (for trials of the
        touchdown alone, ``deckland.studies.heave_timing``)."""
        self.queue, self.keeping = [], 0
        self.closed_loop = False
        self.final = True

    @property
    def phase(self) -> str:
        return "final descent" if self.final else self.hierarchy.phase

    @property
    def events(self) -> list[tuple[int, str]]:
        return self.hierarchy.events

    def act(self, observation: np.ndarray) -> np.ndarray:
        self.env_steps += 1
        if self.queue and self.queue_descends and self._below_descend_floor():
            # A step's 1-m descent, flown blind to a rising deck, can meet it.
            self.keeping, self.queue = len(self.queue), []
        if self.keeping:
            self.keeping -= 1
            height = self.hierarchy.height
            return np.array([0.0, 0.0, self._keep(height, self.descend_floor), 0.0], np.float32)
        if self.queue:
            return self.queue.pop(0)
        if self.closed_loop:
            return self._closed_loop_step(observation)
        if not self.final:
            frames = observation
            if self.repeats > 1:
                latest = observation[-1:]
                self.stack = (
                    observation.copy()
                    if self.stack is None
                    else np.concatenate([self.stack[1:], latest])
                )
                frames = self.stack
            fix = self._closed_descent_fix(observation)
            if fix is not None:
                self.closed_loop = True
                self.hierarchy.events.append((self.hierarchy.steps, "closed-loop descent"))
                return self._closed_loop_step(observation, fix)
            # An aborted hierarchy only hovers; it is still asked at each of a climb's short
            # steps, and counts them as its own.
            action = Landing(self.hierarchy.act(frames))
            if self.hierarchy.phase == "abort" and self.abort_goes_around is None:
                self.abort_goes_around = self._may_go_around()
            if self.hierarchy.phase == "abort" and self.abort_goes_around:
                if not self._altimeter_reads(self.go_around_height):
                    return CLIMB.copy()
                action = Landing(self.hierarchy.act(self._go_around(frames)))
            elif self.hierarchy.phase == "abort" and self._climbing():
                return CLIMB.copy()
            if self._closed_loop_takes_over(action):
                # Its ~1 m move, a hierarchy step long, would overshoot in a gust; short
                # steps on each frame's fix do not.
                self.closed_loop = True
                return self._closed_loop_step(observation)
            if action != Landing.LAND:
                setpoint = self.setpoints[action]
                hover = np.zeros_like(setpoint)
                self.queue = [setpoint.copy() for _ in range(self.repeats - 1)]
                # The touchdown's own step down is meant to go below the touchdown height.
                self.queue_descends = (
                    action == Landing.DESCEND and self.hierarchy.phase == "descent"
                )
                if self.repeats > 1:
                    hovers = self._hovers_after(action)
                    self.queue += [hover.copy() for _ in range(hovers)]
                return setpoint.copy()
            self.final = True
        return self.final_setpoint(observation)

    def _below_descend_floor(self) -> bool:
        """Whether ``descend_floor`` is set and the altimeter reads it or less (before any
        reading it does not)."""
        height = self.hierarchy.height
        return None not in (self.descend_floor, height) and height <= self.descend_floor

    def _hovers_after(self, action: Landing) -> int:
        """The short hovering steps after the hierarchy's step ``action``: a descend step's
        shorter settle where the altimeter reads above ``descend_settle_above`` (or at any
        height without it), else the settle of every step."""
        if action != Landing.DESCEND:
            return self.hovers
        above, height = self.descend_settle_above, self.hierarchy.height
        if above is None or (height is not None and height > above):
            return self.descend_hovers
        return self.hovers

    def _go_around(self, frames: np.ndarray) -> np.ndarray:
        """Start the hierarchy's new try; the frames its networks see first. On the long
        step they are the env's own stack, the climb's last frames."""
        self.go_arounds_flown += 1
        self.abort_goes_around = None
        self.closed_loop_steps = 0
        self.hierarchy.go_around(self.go_around_phase)
        if self.repeats == 1:
            return frames
        # The climb's frames were taken a short step apart, not a hierarchy step.
        return self._restart_frames(frames)

    def _restart_frames(self, frames: np.ndarray) -> np.ndarray:
        """The networks' frames started over from the latest one, as at a reset."""
        self.stack = np.repeat(frames[-1:], len(frames), 0)
        return self.stack

    def _closed_loop_takes_over(self, action: Landing) -> bool:
        """Whether the closed loop flies the hierarchy's touchdown step ``action``: it is
        on, the step is a move towards a fix, and the deck heaves no more than
        ``centre_spread``. The hierarchy counted the move among its corrections, so its
        ``max_corrections`` also bounds how often the closed loop takes over its touchdown
        in a try (``centre_seconds`` alone bounds the descent's closed loop)."""
        hierarchy = self.hierarchy
        return (
            self.centre_seconds is not None
            and hierarchy.phase == "touchdown"
            and hierarchy.fix is not None
            and action in _MOVES
            and self._calm(self.centre_spread)
        )

    def _closed_descent_fix(self, observation: np.ndarray) -> np.ndarray | None:
        """The ring detector's fix on which the closed loop takes over the hierarchy's
        descent, or None where it does not: it must be on, the altimeter must read
        ``closed_descent_below`` or less but more than the touchdown height, and the deck
        heave no more than ``centre_spread``."""
        hierarchy = self.hierarchy
        flies = (
            self.closed_descent_below is not None
            and hierarchy.phase == "descent"
            and hierarchy.height is not None
            and hierarchy.touchdown_height < hierarchy.height <= self.closed_descent_below
            and self._calm(self.centre_spread)
        )
        return self._fix(observation) if flies else None

    def _closed_loop_step(
        self, observation: np.ndarray, fix: np.ndarray | None = None
    ) -> np.ndarray:
        """One short step of the closed loop: the descent's, or the centring at the
        touchdown height; ``fix``: the latest frame's, where already found."""
        hierarchy = self.hierarchy
        height = hierarchy.height
        if fix is None:
            fix = self._fix(observation)
        hover = np.zeros(4, np.float32)
        descending = hierarchy.phase == "descent"
        if fix is None or (descending and height <= hierarchy.touchdown_height):
            # The hierarchy's own step follows (at the touchdown height, its touchdown), on
            # frames of its step's spacing: the stack holds none of the closed loop's.
            self.closed_loop = False
            self._restart_frames(observation)
            return hover
        centred = bool(np.all(np.abs(fix) <= hierarchy.land_within))
        if descending and height <= hierarchy.confirm_height:
            hierarchy.confirmed = True  # as the hierarchy's own look there would
        if descending and centred:
            return np.array([*self._lateral(fix), self._descend(), 0.0], np.float32)
        if centred:
            self.closed_loop = False
            self.final = True
            hierarchy.events.append((hierarchy.steps, "land"))
            return self.final_setpoint(observation)
        self.closed_loop_steps += 1
        if self.closed_loop_steps * self.hold_seconds > self.centre_seconds:
            self.closed_loop = False
            hierarchy.abort("not centred: centring timed out")
            return hover
        over = height if descending else hierarchy.touchdown_height
        return np.array([*self._lateral(fix), self._keep(height, over), 0.0], np.float32)

    def _fix(self, observation: np.ndarray, reckoned: bool = False) -> np.ndarray | None:
        """The ring detector's fix in the latest frame; with the tracker, through it, so
        that it sees every frame the closed loop and the last descent fly on, and with
        ``reckoned`` its flow-carried offset where the ring detector has none."""
        height = self.hierarchy.height
        if self.tracker is None:
            return self.hierarchy.touchdown.offset(observation[-1], height)
        estimate = self.tracker.offset(observation[-1], height, self.env_steps)
        return estimate if reckoned or self.tracker.fixed else None

    def _lateral(self, fix: np.ndarray) -> np.ndarray:
        """The lateral set-points towards the pad at ``fix`` (m, body frame) at
        ``centring_rate``."""
        return lateral_setpoints((fix * (self.centring_rate / CENTRING_RATE))[None])[0]

    def _keep(self, height: float, over: float) -> float:
        """The vertical set-point that keeps ``over`` m over the deck with the follower,
        else holds the height."""
        if self.follower is None:
            return 0.0
        return self.follower.keep(height, self.hold_seconds, over) / SETPOINT_SCALE[2]

    def _descend(self) -> float:
        """The vertical set-point that closes on the deck at ``descent_setpoint`` of the
        full rate (relative to the deck, given the follower)."""
        if self.follower is None:
            return -self.descent_setpoint
        speed = self.descent_setpoint * SETPOINT_SCALE[2]
        return self.follower.descend(self.hold_seconds, speed) / SETPOINT_SCALE[2]

    def _may_go_around(self) -> bool:
        """Whether the abort just come may go around: a go-around left, and a deck that
        heaves no more than ``go_around_spread``. A deck the heave timer has no readings
        of (an abort above the range finder's reach) spreads 0 m."""
        if self.go_arounds_flown >= self.go_arounds:
            return False
        return self._calm(self.go_around_spread)

    def _calm(self, spread: float | None) -> bool:
        """Whether the follower's heave timer measured the deck's heights spreading no more
        than ``spread`` m (None: no gate)."""
        return spread is None or self.follower.timer.spread <= spread

    def _climbing(self) -> bool:
        return self.abort_climb_to is not None and not self._altimeter_reads(self.abort_climb_to)

    def _altimeter_reads(self, height: float) -> bool:
        """Whether the altimeter reads at least ``height``; before any reading it does not
        (the barometer gives one from the first observation)."""
        return self.hierarchy.height is not None and self.hierarchy.height >= height

    def final_setpoint(self, observation: np.ndarray) -> np.ndarray:
        """The last descent's set-point: down (with the deck, given a follower), steered by
        the ring detector's fix (with ``reckoned_frames``, where it has none, by the last
        fix carried on by the flow)."""
        height = self.hierarchy.height
        offset = self._fix(observation, reckoned=True)
        lateral = np.zeros(2) if offset is None else self._lateral(offset)
        climb = -self.descent_setpoint
        if self.follower is not None:
            climb = self.follower.climb(height, self.hold_seconds) / SETPOINT_SCALE[2]
        if offset is None and self._relocates(height):
            climb = self._keep(height, self.hierarchy.touchdown_height)
        if self._off_course(offset, height):
            climb = self._keep(height, height)
        return np.array([*lateral, climb, 0.0], np.float32)

    def _relocates(self, height: float) -> bool:
        """Whether a last-descent frame with no fix climbs back to the touchdown height:
        ``relocate_lost`` is on, the follower closes at the crests, and the altimeter reads
        less. A close there waits low over the deck, where the pad overfills the frame and a
        drone with no fix drifts off it in wind."""
        return (
            self.relocate_lost
            and self.follower.closes_at_crests()
            and height < self.hierarchy.touchdown_height
        )

    def _off_course(self, offset: np.ndarray | None, height: float) -> bool:
        """Whether the last descent holds its height: its fix lies off by more than
        ``descent_within``, high enough for the ring to be whole."""
        return (
            self.descent_within is not None
            and offset is not None
            and height > self.hierarchy.ring_min_height
            and bool(np.any(np.abs(offset) > self.descent_within))
        )


FOLLOWING_GO_AROUNDS = 2
"""Aborts that ``hierarchy-marine-following`` turns into new tries (chosen on validation,
docs: benchmark)."""
FOLLOWING_GO_AROUND_HEIGHT = 12.0
"""m: where its aborts climb to, both before a go-around and to hover there after the last."""
FOLLOWING_GO_AROUND_SPREAD = 0.9
"""m: its go-arounds only over a deck whose heave spreads no more, above what a hovering
drone measures at sea state 5: since the close at the crests, the new tries over rough
decks land more with no larger share too hard on validation, where before it a new try
there added touchdowns that were often hard (docs: benchmark)."""


FOLLOWING_CENTRE_SECONDS = 15.0
"""s: its closed-loop centring at the touchdown height, at most this long in a try."""
FOLLOWING_CENTRING_RATE = 2 * CENTRING_RATE
"""1/s: the share of the pad's offset its lateral set-points cover per second, in the
closed-loop centring and in every last descent, whatever the sea (chosen on validation,
docs: benchmark)."""
FOLLOWING_CENTRE_SPREAD = 0.4
"""m: its closed-loop centring only over a deck whose heave spreads no more, the
go-around's gate when it was chosen; over a rougher deck the hierarchy's own touchdown
moves fly."""


FOLLOWING_RECKONED_FRAMES = 8
"""Frames without a ring fix over which its last descent steers on the last fix carried
on by the optical flow: fewer touchdowns off the pad on validation (docs: benchmark)."""
FOLLOWING_CLOSING_SPEED = 0.15
"""m/s: how fast its last descent closes on the deck within the follower's ``near`` of it,
over a deck spreading more than ``FOLLOWING_CALM_SPREAD``. Where an upswing outruns the
climb cap the closing speed adds to the impact, and half the follower's default gave
fewer touchdowns too hard on validation (docs: benchmark)."""
FOLLOWING_CREST_SPREAD = FOLLOWING_CENTRE_SPREAD
"""m: over a deck whose heave spreads more, its last descent closes at the crests (and a
frame with no fix there climbs back to the touchdown height). The closed-loop centring's
gate, fixed before any run: fewer touchdowns too hard and none more off the pad on
validation (docs: benchmark)."""
FOLLOWING_CALM_CLOSING_SPEED = 0.5
"""m/s: its last descent's closing speed instead, over a deck whose heave spreads no more
than ``FOLLOWING_CALM_SPREAD``: over so calm a deck the slow close only spends the time a
drifting drone has to stay over the pad (docs: benchmark)."""
FOLLOWING_CALM_SPREAD = 0.2
"""m: the spread up to which the fast close flies; up to the centring's 0.4 m it added
touchdowns too hard on validation (docs: benchmark)."""


def following_deck_follower() -> DeckFollower:
    """The deck follower that ``hierarchy-marine-following``'s last descent flies."""
    return DeckFollower(
        closing_speed=FOLLOWING_CLOSING_SPEED,
        crest_spread=FOLLOWING_CREST_SPREAD,
        calm_closing_speed=FOLLOWING_CALM_CLOSING_SPEED,
        calm_spread=FOLLOWING_CALM_SPREAD,
    )


def following_hierarchy(hierarchy: HierarchicalLandingAgent) -> SetPointHierarchy:
    """``hierarchy`` as ``hierarchy-marine-following`` flies it: on the continuous landing's
    0.5-s steps, its touchdown centred closed loop over a calm deck, its last descent
    following the deck down (fast over a calm one, at the crests over a rough one, climbing
    back where it has no fix there) and steered by the optical flow where the ring is lost,
    its too-low check measured over the deck's middle, and its aborts going around."""
    return SetPointHierarchy(
        hierarchy,
        hold_seconds=FOLLOWING_HOLD_SECONDS,
        follower=following_deck_follower(),
        abort_climb_to=FOLLOWING_GO_AROUND_HEIGHT,
        go_arounds=FOLLOWING_GO_AROUNDS,
        go_around_height=FOLLOWING_GO_AROUND_HEIGHT,
        go_around_spread=FOLLOWING_GO_AROUND_SPREAD,
        centre_seconds=FOLLOWING_CENTRE_SECONDS,
        centring_rate=FOLLOWING_CENTRING_RATE,
        centre_spread=FOLLOWING_CENTRE_SPREAD,
        reckoned_frames=FOLLOWING_RECKONED_FRAMES,
        relocate_lost=True,
        low_over_middle=True,
    )


@dataclass(frozen=True)
class HierarchySettings:
    """How the hierarchy flies one set of shipped networks."""

    descent_symmetry: str = "none"
    """The descent net's symmetry averaging in the hierarchy (the descent task's own,
    ``load_model``'s, may differ)."""
    detection_centres_above: float | None = None
    """The height above which the detection net, not the descent net, centres the drone
    in the descent (None: the descent net all the way)."""
    lost_after: int = 6
    """Lateral moves in a row, above the confirmation height, that read as a lost marker."""
    following_centring: str | None = None
    """The shipped centring net that centres the descent above ``following_centres_above``
    (else ``detection_centres_above``) in the detection net's place, in the ``-following``
    hierarchy (None: the detection net)."""
    following_ring_scales: tuple[float, ...] | None = None
    """The ``-following`` hierarchy's ring detector's pad sizes, in shares of the size the
    altimeter gives (None: the detector's own)."""
    following_centres_above: float | None = None
    """The ``-following`` hierarchy's ``detection_centres_above``: the height above which
    its centring net (else the detection net) centres the descent (None: the same as the
    other forms')."""
    following_blind_below: float | None = None
    """The ``-following`` hierarchy's ``blind_below``: under that height its descent
    descends only with the range finder echoing beneath it (None: unguarded)."""
    following_max_blind_holds: int | None = None
    """The ``-following`` hierarchy's ``max_blind_holds``: after that many blind descent
    steps in a row its try aborts and climbs clear (None: it waits on)."""


HIERARCHY_SETTINGS = {
    # Averaged over the frame's turns the land descent centres more carefully high up, and
    # its runs of lateral moves read as a lost marker; from 20 m it drifted off the pad
    # over a few grounds, where the land detection, which learnt 10-20 m, centres it.
    "multi": HierarchySettings("none", 12.0, 6),
    # At sea the marine descent needs its averaging and more patience: the wind and the
    # deck's sway take more lateral moves to centre on than a still pad does. Following the
    # deck down, a net trained for the 20-12 m stage centres down to 5 m (below, the descent
    # net), and the ring search reaches pads 1.25 times larger, where the altimeter reads
    # past the deck's edge. Under 5 m it descends only over a range finder echo, for tilted
    # far in strong wind the drone otherwise descends on the barometer into the waves, and
    # it climbs clear after 5 blind steps in a row, for hovering low and blind a crest can
    # still meet it.
    "marine": HierarchySettings(
        "rotations",
        12.0,
        14,
        following_centring="centring-marine",
        following_ring_scales=(0.88, 1.0, ALTIMETER_BAND, ALTIMETER_BAND**2),
        following_centres_above=5.0,
        following_blind_below=5.0,
        following_max_blind_holds=5,
    ),
}
"""Per model set, chosen on validation landings (the figures are in the docs: benchmark
page); any other set flies with the defaults."""


TIMED_TOUCHDOWN = False
"""Whether the shipped hierarchy times its touchdown to the deck's heave. Not: on the
validation split's sea landings it lands more often at sea states 4 and 5 in calm air,
but in wind its waits let the drone drift off, and over calm air and 6 m/s together it
landed less often than landing at once (the figures are in the docs, benchmark page).
The ``-timed`` agents (``hierarchy-marine-timed``) play it."""


def shipped_hierarchy(
    models: str = "multi",
    seed: int = 0,
    heave_timed: bool = TIMED_TOUCHDOWN,
    following: bool = False,
) -> HierarchicalLandingAgent:
    """The hierarchy over the shipped ``detection-<models>`` and ``descent-<models>``;
    ``heave_timed``: with its touchdown timed to the deck's heave; ``following``: with the
    centring net, its height, the ring search and the blind-descent guard its
    ``-following`` form flies (``HierarchySettings``)."""
    from deckland.agents.zoo import load_model

    settings = HIERARCHY_SETTINGS.get(models, HierarchySettings())
    centring = settings.following_centring if following else None
    scales = settings.following_ring_scales if following else None
    centres_above = settings.detection_centres_above
    if following and settings.following_centres_above is not None:
        centres_above = settings.following_centres_above
    return HierarchicalLandingAgent(
        load_model(f"detection-{models}", seed=seed),
        load_model(f"descent-{models}", seed=seed, symmetry=settings.descent_symmetry),
        detection_centres_above=centres_above,
        lost_after=settings.lost_after,
        heave=HeaveTimer() if heave_timed else None,
        touchdown=None if scales is None else PadRingDetector(scales=scales),
        centring=None if centring is None else load_model(centring, seed=seed),
        blind_below=settings.following_blind_below if following else None,
        max_blind_holds=settings.following_max_blind_holds if following else None,
    )
