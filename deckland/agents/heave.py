"""Timing a touchdown to the deck's heave: predict the deck from its recent motion, and
land when the deck will be quiet as the drone meets it.

A hull in a narrow-banded sea heaves with a memory of several seconds, so an
autoregressive model fitted to the last minute of the deck's height predicts the next
seconds: the quiescent-period prediction of ship motion used for helicopter deck
landings (Triantafyllou et al. 1983). The deck's height comes from the drone's own range
finder while it hovers, its height held by the velocity loop: the deck's height relative
to the drone is minus the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deckland import checks
from deckland.envs.continuous import SETPOINT_SCALE


@dataclass(frozen=True)
class HeaveFit:
    """An autoregressive model of the deck's height on a uniform time grid, run forward
    from the last samples: ``height(t)`` and ``velocity(t)`` for times from the last
    sample on (earlier times read the last sample)."""

    dt: float
    coefficients: np.ndarray
    """AR weights of the last ``order`` heights (oldest first), then the intercept."""
    recent: np.ndarray
    """The last ``order`` heights on the grid, the newest at ``t_last``."""
    t_last: float

    def _run(self, steps: int) -> np.ndarray:
        order = len(self.recent)
        history = list(self.recent)
        for _ in range(steps):
            history.append(float(np.dot(self.coefficients[:-1], history[-order:])))
            history[-1] += float(self.coefficients[-1])
        return np.asarray(history[order - 1 :])  # the last sample, then the predictions

    def height(self, t) -> np.ndarray:
        ahead = np.maximum(np.asarray(t, np.float64) - self.t_last, 0.0) / self.dt
        path = self._run(int(np.ceil(np.max(ahead, initial=0.0))) + 1)
        return np.interp(ahead, np.arange(len(path)), path)

    def velocity(self, t) -> np.ndarray:
        t = np.asarray(t, np.float64)
        return (self.height(t + self.dt / 2) - self.height(t - self.dt / 2)) / self.dt


GENTLE_SHARE = 0.8
"""A touchdown is started only where its predicted impact speed stays within this share of
the limit: a margin for what the prediction leaves out."""


class HeavePredictor:
    """Fits the deck's recent heights and predicts them a few seconds ahead.

    ``add(t, height)`` stores one sample (seconds on the drone's clock, metres in any fixed
    frame); ``fit()`` resamples the last ``window`` seconds onto a grid of ``dt`` and fits
    an autoregressive model of ``memory`` seconds by least squares. An AR model of a
    narrow-banded heave predicts seconds ahead better than a fit of a few sinusoids: on
    sea state 4 (the docs give the figures) it is the one that beat holding the last
    height by a wide margin."""

    def __init__(
        self, window: float = 60.0, dt: float = 0.25, memory: float = 6.0, min_span: float = 20.0
    ) -> None:
        for name, value in (("window", window), ("dt", dt), ("memory", memory)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"HeavePredictor {name}={value!r} must be a positive number")
        if not memory < min_span <= window:
            raise ValueError("HeavePredictor needs memory < min_span <= window (seconds)")
        self.window, self.dt, self.min_span = window, dt, min_span
        self.order = max(2, round(memory / dt))
        self.reset()

    def reset(self) -> None:
        self.times: list[float] = []
        self.heights: list[float] = []

    def add(self, t: float, height: float) -> None:
        if not (math.isfinite(t) and math.isfinite(height)):
            return  # a dropped echo: no sample
        if self.times and t <= self.times[-1]:
            raise ValueError(f"heave samples must come in time order: {t} after {self.times[-1]}")
        self.times.append(float(t))
        self.heights.append(float(height))
        while self.times[0] < t - self.window:
            self.times.pop(0)
            self.heights.pop(0)

    @property
    def span(self) -> float:
        return self.times[-1] - self.times[0] if len(self.times) > 1 else 0.0

    def fit(self) -> HeaveFit | None:
        """The fit, or None while the samples span less than ``min_span`` seconds."""
        if self.span < self.min_span:
            return None
        grid = np.arange(self.times[-1], self.times[0], -self.dt)[::-1]
        z = np.interp(grid, self.times, self.heights)
        p = self.order
        lagged = np.stack([z[i : len(z) - p + i] for i in range(p)], 1)
        design = np.concatenate([lagged, np.ones((len(lagged), 1))], 1)
        coefficients = np.linalg.lstsq(design, z[p:], rcond=None)[0]
        return HeaveFit(self.dt, coefficients, z[-p:], float(grid[-1]))


def predicted_touchdown(
    fit: HeaveFit,
    start: float,
    descent_speed: float,
    drone_height: float = 0.0,
    horizon: float = 15.0,
    hold: float | None = None,
    period: float | None = None,
) -> tuple[float, float]:
    """When and how hard a drone hovering at ``drone_height`` (in the fit's frame) meets
    the deck if it starts down at ``descent_speed`` at time ``start``: (seconds after
    ``start``, closing speed in m/s at contact, the deck's own motion counted).

    ``hold`` and ``period``: the drone descends for the first ``hold`` seconds of every
    ``period`` and hovers for the rest, as the continuous landing's set-points do (2 s of
    every 4), so a deck that meets it in a hover rises into it at the deck's own speed.
    None: it descends until contact, as Landing-v0's land does."""
    check_held_descent(hold, period)
    elapsed = np.arange(0.0, horizon, 0.02)
    times = start + elapsed
    if hold is None:
        descending, moving = elapsed, np.ones(len(elapsed), bool)
    else:
        into = elapsed % period
        descending = (elapsed // period) * hold + np.minimum(into, hold)
        moving = into < hold
    drone = drone_height - descent_speed * descending
    below = np.flatnonzero(drone <= fit.height(times))
    if len(below) == 0:
        return horizon, descent_speed
    contact = times[below[0]]
    closing = descent_speed if moving[below[0]] else 0.0
    return float(contact - start), float(closing + fit.velocity(contact))


def check_held_descent(hold: float | None, period: float | None) -> None:
    """A ValueError unless both are None, or 0 < ``hold`` <= ``period`` (seconds)."""
    if hold is None and period is None:
        return
    if hold is None or period is None or not (0 < hold <= period < math.inf):
        raise ValueError(
            f"a held descent needs 0 < hold <= period (seconds), got hold={hold!r},"
            f" period={period!r}; give both, or neither for a descent to contact"
        )


def land_now(
    fit: HeaveFit | None,
    now: float,
    descent_speed: float,
    wait: float,
    max_impact_speed: float,
    margin: float = GENTLE_SHARE,
    drone_height: float = 0.0,
    hold: float | None = None,
    period: float | None = None,
) -> bool:
    """Whether a hovering drone at ``drone_height`` (in the fit's frame; 0 when the fit is
    of the deck relative to the drone, minus the range) should start its touchdown now
    rather than hover ``wait`` seconds more. Now if no fit is ready (a calm deck needs
    none), if a touchdown now is predicted gentle (below ``margin`` ×
    ``max_impact_speed``), or if waiting is predicted no gentler. ``hold`` and
    ``period``: the descent's, as :func:`predicted_touchdown` takes them."""
    if fit is None:
        return True

    def impact(start: float) -> float:
        return predicted_touchdown(
            fit, start, descent_speed, drone_height=drone_height, hold=hold, period=period
        )[1]

    impact_now = impact(now)
    if impact_now <= margin * max_impact_speed:
        return True
    return impact_now <= min(impact(now + wait), impact(now + 2 * wait))


class HeaveTimer:
    """Follows the deck under a drone from its sensor history (``range_history``: the
    range finder's readings and the autopilot's vertical speed, with their times) and
    says when a touchdown should start.

    The drone's own height is dead-reckoned from its vertical speed, so the deck's
    height, that height minus the range, stays in one frame while the drone descends.
    A gap of more than ``max_gap`` seconds between readings (above the range finder's
    reach the history holds one reading per macro-step) starts the series again.
    ``calm`` (m): a deck whose heights over the last ``recent`` seconds spread less than
    this needs no timing. ``hold`` and ``period``: the touchdown's descent, as
    :func:`predicted_touchdown` takes them (the continuous landing's: ``MOVE_SECONDS`` of
    descent in every step of twice that)."""

    def __init__(
        self,
        predictor: HeavePredictor | None = None,
        descent_speed: float = 0.5,
        max_impact_speed: float = 1.0,
        margin: float = GENTLE_SHARE,
        max_gap: float = 0.5,
        calm: float = 0.1,
        recent: float = 20.0,
        hold: float | None = None,
        period: float | None = None,
    ) -> None:
        check_held_descent(hold, period)
        # A 3-s memory: a touchdown comes after a descent of about 20 s in the range
        # finder's reach, too short a series for a longer model.
        self.predictor = predictor or HeavePredictor(memory=3.0)
        self.descent_speed = descent_speed
        self.max_impact_speed = max_impact_speed
        self.margin = margin
        self.max_gap = max_gap
        self.calm = calm
        self.recent = recent
        self.hold, self.period = hold, period
        self.reset()

    def reset(self) -> None:
        self.predictor.reset()
        self.last_time: float | None = None
        self.last_climb = 0.0
        self.drone_height = 0.0
        self.step_start: float | None = None
        self.step_seconds = 0.0

    def observe(self, readings) -> None:
        """Take in the history's rows that are new since the last call."""
        history = np.asarray(readings["range_history"], np.float64)
        rows = history[np.isfinite(history[:, 0])]
        if self.last_time is not None:
            rows = rows[rows[:, 0] > self.last_time]
        for t, measured, climb in rows:
            if self.last_time is not None and t - self.last_time > self.max_gap:
                self.predictor.reset()
            elif self.last_time is not None:
                # Trapezoidal dead reckoning of the drone's own height between readings.
                self.drone_height += 0.5 * (climb + self.last_climb) * (t - self.last_time)
            self.last_time, self.last_climb = float(t), float(climb)
            if math.isfinite(measured):
                self.predictor.add(float(t), self.drone_height - float(measured))
        if self.last_time is not None:
            if self.step_start is not None:
                self.step_seconds = self.last_time - self.step_start
            self.step_start = self.last_time

    def readings_since(self, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """The times and deck heights of the last ``seconds`` of readings."""
        times = np.asarray(self.predictor.times)
        heights = np.asarray(self.predictor.heights)
        if not len(times):
            return times, heights
        recent = times >= times[-1] - seconds
        return times[recent], heights[recent]

    def _recent_heights(self) -> np.ndarray:
        # The last ``recent`` seconds only: the dead reckoning drifts over a longer span.
        return self.readings_since(self.recent)[1]

    @property
    def deck_height(self) -> float:
        """The deck's middle height of late, in the drone's dead-reckoned frame."""
        return float(np.median(self._recent_heights()))

    @property
    def spread(self) -> float:
        """How far the deck's heights of late spread (m, a standard deviation from their
        median absolute deviation): a beam that strays off the deck onto the water now and
        then does not make a calm deck look moving."""
        heights = self._recent_heights()
        if len(heights) < 2:
            return 0.0
        return 1.4826 * float(np.median(np.abs(heights - np.median(heights))))

    @property
    def height_over_middle(self) -> float:
        """The drone's height over the deck's middle height of late (dead-reckoned)."""
        return self.drone_height - self.deck_height

    def clearance(self, min_height: float, crest_clearance: float) -> float:
        """How high over the deck's middle height a waiting drone must stay so that no
        crest meets it: ``crest_clearance`` standard deviations of the deck's heights, and
        at least ``min_height``."""
        return max(min_height, crest_clearance * self.spread)

    @property
    def moving(self) -> bool:
        """Whether the deck's heights seen so far spread more than ``calm``."""
        return self.spread > self.calm

    def land_now(self) -> bool:
        """Whether to start the touchdown now rather than hover one more macro-step (as
        long as the last one): now on a calm deck; otherwise not before the deck has been
        seen long enough to fit, then when :func:`land_now` says so."""
        fit = self.predictor.fit()
        if fit is None:
            return not self.moving
        wait = max(self.step_seconds, self.predictor.dt)
        return land_now(
            fit,
            self.last_time,
            self.descent_speed,
            wait,
            self.max_impact_speed,
            self.margin,
            drone_height=self.drone_height,
            hold=self.hold,
            period=self.period,
        )


CREST_MIN_SPAN = 19.0
"""s: the readings the close at the crests needs before it sets its level, about three
heave periods of the sea hulls (chosen on validation, docs: benchmark): fewer say too
little of how high the crests come."""


class DeckFollower:
    """The vertical set-point of a touchdown that follows the deck down: the deck's own
    vertical speed, predicted ``lead`` seconds past the middle of the next held set-point,
    minus a closing speed.

    A drone that meets a heaving deck while hovering, or at a fixed descent, meets it at one
    of its up-crossings, which at sea states 4–5 are often faster than the impact limit
    (docs: benchmark). Moving with the deck and closing on it slowly leaves only the closing
    speed and the tracking error at contact. The closing speed is
    ``closing_speed`` (m/s) within ``near`` metres of the deck and grows by
    ``closing_per_metre`` above that, so the descent from the touchdown height stays
    short, and the wind has little time to drift it off the pad. The deck's speed comes
    from the heave timer's fit of the range finder's history; before the fit is ready
    (``HeavePredictor.min_span``) the deck counts as still (with ``rise_window``, as
    still as measured). The continuous landing's set-point range (±0.5 m/s) caps how fast
    the drone can rise with the deck.

    ``quiet_rise`` (m/s; None: off) gates the close on a quiet deck: where the deck is
    predicted to rise faster than that at any time of the close from the drone's height
    (:meth:`quiet`), the drone keeps ``standoff`` m over it instead, closing towards that
    height at ``closing_per_metre`` per metre, and climbing back to it from below; a
    moving deck with no fit yet is not quiet. It waits as long as the deck is not quiet:
    only the episode's limit bounds the wait.

    ``calm_closing_speed`` (m/s; None: off) is the closing speed near the deck instead,
    over a deck whose heave the heave timer measures spreading no more than
    ``calm_spread`` (m, :attr:`HeaveTimer.spread`): a slow close takes speed off the
    impact where the deck's upswings outrun the climb cap, and over a calm deck it only
    leaves the wind more time to drift the drone off the pad.

    ``rise_window`` (s; None: off) takes the deck's speed as the faster upward of the fit's
    prediction and its speed measured over the last that many seconds of range readings
    (a straight line through the dead-reckoned deck heights): where an irregular sea's
    upswing comes sooner than the fit predicts, the drone reacts to the deck already
    rising under it.

    ``crest_spread`` (m; None: off) meets a rough deck near its crests: over a deck whose
    heave the timer measures spreading more than that, the close no longer follows the
    deck down into a trough, from which the next upswing outruns the climb cap and meets
    the drone hard. Its level is the highest deck height of the timer's recent readings
    (:attr:`HeaveTimer.recent`), lowered by ``crest_sink`` m/s for as long as the close
    waits. Its climb set-point is the larger of the one that goes to the level at
    ``closing_per_metre`` per metre and the deck's speed less the closing speed, at any
    height. So the drone closes on the deck no faster than the closing speed, it rises with
    a deck that comes up faster, and only a crest higher than the level meets it, near its
    top where the deck slows. Until the readings span :data:`CREST_MIN_SPAN` the level is
    the drone's own height (and before the heave fit is ready, the deck counts as still, so
    the drone hovers). ``quiet_rise`` does not gate this close, so the two are refused
    together."""

    def __init__(
        self,
        timer: HeaveTimer | None = None,
        closing_speed: float = 0.3,
        closing_per_metre: float = 0.5,
        near: float = 0.6,
        lead: float = 0.2,
        quiet_rise: float | None = None,
        standoff: float = 1.5,
        rise_window: float | None = None,
        calm_closing_speed: float | None = None,
        calm_spread: float = 0.4,
        crest_spread: float | None = None,
        crest_sink: float = 0.05,
    ) -> None:
        self.closing_speed = checks.positive_number("DeckFollower closing_speed", closing_speed)
        self.calm_closing_speed = checks.optional(
            checks.positive_number, "DeckFollower calm_closing_speed", calm_closing_speed
        )
        self.calm_spread = checks.number("DeckFollower calm_spread", calm_spread, minimum=0.0)
        self.closing_per_metre = checks.number(
            "DeckFollower closing_per_metre", closing_per_metre, minimum=0.0
        )
        self.near = checks.number("DeckFollower near", near, minimum=0.0)
        self.lead = checks.number("DeckFollower lead", lead, minimum=0.0)
        self.quiet_rise = checks.optional(
            checks.number, "DeckFollower quiet_rise", quiet_rise, minimum=0.0
        )
        self.standoff = checks.positive_number("DeckFollower standoff", standoff)
        self.rise_window = checks.optional(
            checks.positive_number, "DeckFollower rise_window", rise_window
        )
        self.crest_spread = checks.optional(
            checks.number, "DeckFollower crest_spread", crest_spread, minimum=0.0
        )
        self.crest_sink = checks.number("DeckFollower crest_sink", crest_sink, minimum=0.0)
        if self.crest_spread is not None and self.closing_per_metre == 0:
            raise ValueError(
                "DeckFollower crest_spread needs closing_per_metre > 0: it is how fast the"
                " drone goes to the crests' level"
            )
        if self.crest_spread is not None and quiet_rise is not None:
            raise ValueError(
                "DeckFollower crest_spread and quiet_rise are two closes over a rough deck:"
                " give one of them"
            )
        if self.quiet_rise is not None and self.closing_per_metre == 0:
            raise ValueError(
                "DeckFollower quiet_rise needs closing_per_metre > 0: it is how fast the"
                " drone goes back to its standoff while the deck is not quiet"
            )
        self.timer = timer or HeaveTimer()
        if self.crest_spread is not None and self.timer.recent < CREST_MIN_SPAN:
            raise ValueError(
                f"DeckFollower crest_spread reads the crests over the heave timer's recent"
                f" {self.timer.recent:g} s, under the {CREST_MIN_SPAN:g} s its level needs:"
                f" give the timer recent >= {CREST_MIN_SPAN:g}"
            )
        self.reset()

    def reset(self) -> None:
        self.timer.reset()
        self.crest_close_start: float | None = None
        """The timer's clock when the close at the crests began (None: not under way)."""
        self.crest_last_setpoint: float | None = None
        """Its clock at the close's last set-point there: a later close starts afresh."""

    def observe(self, readings) -> None:
        self.timer.observe(readings)

    def _fit(self):
        """The heave fit, or None before it is ready."""
        return None if self.timer.last_time is None else self.timer.predictor.fit()

    def deck_speed(self, hold: float) -> float:
        """The deck's predicted vertical speed (m/s, up positive) over the next set-point,
        held ``hold`` seconds (0 before the fit is ready); with ``rise_window``, no slower
        upward than the measured one."""
        return self._deck_speed(self._fit(), hold)

    def _deck_speed(self, fit, hold: float) -> float:
        predicted = (
            0.0 if fit is None else float(fit.velocity(self.timer.last_time + hold / 2 + self.lead))
        )
        measured = self.measured_deck_speed()
        return predicted if measured is None else max(predicted, measured)

    def measured_deck_speed(self) -> float | None:
        """The deck's vertical speed (m/s, up positive) over the last ``rise_window``
        seconds of readings, or None without the window or with under three readings."""
        if self.rise_window is None:
            return None
        times, heights = self.timer.readings_since(self.rise_window)
        return float(np.polyfit(times, heights, 1)[0]) if len(times) >= 3 else None

    def climb(self, height: float, hold: float) -> float:
        """The climb set-point (m/s, negative down, within the set-point's range) at
        ``height`` m over the deck."""
        fit = self._fit()
        if self.closes_at_crests():
            return self._crest_climb(fit, hold)
        closing = self.closing_now() + self.closing_per_metre * max(height - self.near, 0.0)
        if not self._quiet(fit, height, hold):
            closing = self.closing_per_metre * (height - self.standoff)
        return self._with_deck(fit, hold, closing)

    def closes_at_crests(self) -> bool:
        """Whether the close meets the deck at its crests: ``crest_spread`` is given and the
        timer measures the deck's heave spreading more."""
        return self.crest_spread is not None and self.timer.spread > self.crest_spread

    def crest_level(self) -> float:
        """The level (m, in the timer's dead-reckoned frame) the close at the crests holds
        now: the highest deck height of the timer's recent readings, lowered by
        ``crest_sink`` per second of the close so far; the drone's own height while the
        readings span less than :data:`CREST_MIN_SPAN`."""
        times, heights = self.timer.readings_since(self.timer.recent)
        if not len(times) or times[-1] - times[0] < CREST_MIN_SPAN:
            return self.timer.drone_height
        start = self.crest_close_start
        waited = 0.0 if start is None else self.timer.last_time - start
        return float(np.max(heights)) - self.crest_sink * waited

    def _crest_climb(self, fit, hold: float) -> float:
        now = self.timer.last_time
        # More than two steps without a set-point here (a go-around, or a deck that read calm
        # for a while) start a new close.
        if self.crest_last_setpoint is None or now - self.crest_last_setpoint > 2 * hold:
            self.crest_close_start = now
        self.crest_last_setpoint = now
        top = float(SETPOINT_SCALE[2])
        to_level = self.closing_per_metre * (self.crest_level() - self.timer.drone_height)
        return max(
            float(np.clip(to_level, -top, top)), self._with_deck(fit, hold, self.closing_now())
        )

    def keep(self, height: float, hold: float, over: float) -> float:
        """The climb set-point (m/s, within the set-point's range) that keeps the drone
        ``over`` m over the deck from ``height``: it moves with the deck and closes towards
        that height at ``closing_per_metre`` per metre, as the standoff does."""
        return self._with_deck(self._fit(), hold, self.closing_per_metre * (height - over))

    def descend(self, hold: float, speed: float) -> float:
        """The climb set-point (m/s, within the set-point's range) that closes on the deck
        at ``speed`` m/s, moving with it."""
        return self._with_deck(self._fit(), hold, speed)

    def _with_deck(self, fit, hold: float, closing: float) -> float:
        top = float(SETPOINT_SCALE[2])
        return float(np.clip(self._deck_speed(fit, hold) - closing, -top, top))

    def close_seconds(self, height: float) -> float:
        """How long the close from ``height`` m over the deck (0 below it) to contact takes,
        at the closing speeds (the deck's own motion left out)."""
        c, k = self.closing_now(), self.closing_per_metre
        height = max(height, 0.0)
        above = max(height - self.near, 0.0)
        # Above `near` the closing speed grows by k per metre: the time there is a logarithm.
        upper = math.log1p(k * above / c) / k if k > 0 else above / c
        return min(height, self.near) / c + upper

    def closing_now(self) -> float:
        """The closing speed near the deck (m/s): ``calm_closing_speed`` over a deck that
        spreads no more than ``calm_spread``, where it is given, else ``closing_speed``."""
        if self.calm_closing_speed is not None and self.timer.spread <= self.calm_spread:
            return self.calm_closing_speed
        return self.closing_speed

    def quiet(self, height: float, hold: float) -> bool:
        """Whether the deck is predicted to rise no faster than ``quiet_rise`` over the
        next set-point and the close from ``height`` after it; a moving deck with no fit
        yet is not. Without a gate (``quiet_rise`` None) every deck is."""
        return self._quiet(self._fit(), height, hold)

    def _quiet(self, fit, height: float, hold: float) -> bool:
        if self.quiet_rise is None:
            return True
        if fit is None:
            return not self.timer.moving
        span = hold + self.lead + self.close_seconds(height)
        times = self.timer.last_time + np.arange(0.0, span + 0.1, 0.1)
        return float(np.max(fit.velocity(times))) <= self.quiet_rise
