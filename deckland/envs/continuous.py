"""``deckland/LandingContinuous-v0``: the full landing with velocity set-points (a ``Box``).

For policy-gradient methods (thesis §6.3.1): the same start, observation, touchdown
rule and limit as ``Landing-v0``, but each step holds a continuous set-point.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from deckland.envs.base import (
    SETTLE_SECONDS,
    TaskEnv,
    TaskVectorEnv,
    number_argument,
    number_array,
    type_name,
)
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.landing import LandingCore
from deckland.envs.tasks import SETPOINTS, TASKS

SETPOINT_SCALE = np.array([1.0, 1.0, 0.5, 0.5])
"""Action [-1, 1] → (vx, vy in m/s, vz in m/s, yaw rate in rad/s), heading frame."""
DEFAULT_STEP_SECONDS = MOVE_SECONDS + SETTLE_SECONDS
DEFAULT_CONTROL = {"hold_seconds": MOVE_SECONDS, "settle_seconds": SETTLE_SECONDS}
"""The env's own step, as an agent's ``control``: what an agent that learnt on the default
env flies."""
FLIGHT_SECONDS = TASKS["continuous"].max_steps * DEFAULT_STEP_SECONDS
"""The episode's limit in flight time: the task's steps of a held set-point and its
settle, whatever the steps are (a shorter hold gives more steps, not a shorter flight)."""
STEP_PENALTY = 0.01
"""The reward of a default step (2 s held, 2 s settled) that ends nothing; a shorter step's
is its share of that, so that a flight's return does not depend on its step."""


def check_hold(hold_seconds, physics_dt: float) -> float:
    """``hold_seconds`` as a float, or a ValueError naming its valid range: up to the
    default hold (the sensor history and the range finder's reach are sized for it), in
    whole physics steps."""
    hold = number_argument("hold_seconds", hold_seconds)
    steps = hold / physics_dt
    if not (0 < hold <= MOVE_SECONDS and steps >= 1 - 1e-9 and abs(steps - round(steps)) < 1e-9):
        raise ValueError(
            f"hold_seconds={hold_seconds!r} must be in (0, {MOVE_SECONDS:g}] s and a whole"
            f" number of physics steps ({physics_dt:g} s each), e.g. 0.5 or 2"
        )
    return hold


class ContinuousLandingCore(LandingCore):
    """The landing with velocity set-points in place of the macro-action table, each held
    ``hold_seconds`` and followed by the env's ``settle_seconds``."""

    def __init__(self, n: int = 1, *, hold_seconds: float = MOVE_SECONDS, **kwargs) -> None:
        super().__init__(n, **kwargs)  # checks physics_hz first
        self.hold_seconds = check_hold(hold_seconds, self.world.vehicles.dt)
        step = self.hold_seconds + self.settle_seconds
        self.max_steps = math.ceil(FLIGHT_SECONDS / step - 1e-9)
        self.step_penalty = STEP_PENALTY * step / DEFAULT_STEP_SECONDS

    def action_space(self) -> spaces.Box:
        return TASKS["continuous"].action_space()

    def action_help(self) -> str:
        return f"{SETPOINTS} numbers in [-1, 1]: forward, left, up, yaw-left set-points"

    def check_actions(self, actions, batch: tuple[int, ...] = ()) -> np.ndarray:
        """``actions`` (shape ``batch + (4,)``) as float32, or a ValueError: finite numbers
        in [-1, 1] only (no silent clipping, no booleans or text)."""
        what = "action" if batch == () else "actions"
        shape = (*batch, SETPOINTS)
        array = number_array(actions)
        if array is None:
            raise ValueError(
                f"{what} {actions!r} must be numbers (shape {shape}), not"
                f" {type_name(actions)}; valid: {self.action_help()}"
            )
        if array.shape != shape:
            raise ValueError(
                f"{what} {actions!r} must have shape {shape}, got {array.shape}; valid:"
                f" {self.action_help()}"
            )
        if not np.all((array >= -1.0) & (array <= 1.0)):  # NaN fails this too
            raise ValueError(f"{what} {actions!r} out of range; valid: {self.action_help()}")
        return array.astype(np.float32)

    def command_of(self, actions: np.ndarray):
        actions = np.clip(np.asarray(actions, np.float64).reshape(-1, 4), -1.0, 1.0)
        return actions * SETPOINT_SCALE, np.full(len(actions), self.hold_seconds)

    def outcome(self, index, actions, contact):
        # Touchdown by descending onto a surface; there is no "land" action to take.
        reward, terminated, success = super().outcome(index, np.zeros(len(index)), contact)
        return np.where(contact, reward, -self.step_penalty), terminated, success


class LandingContinuousEnv(TaskEnv):
    """Full landing with continuous velocity set-points.

    ## Observation
    ``uint8`` array ``(4, 84, 84)``, the last four bottom-camera frames.
    One observation is 28 224 bytes (``env.unwrapped.observation_bytes``). A replay buffer
    holds two per transition: ``deckland.envs.replay_memory_bytes(env, n)`` gives its
    memory. Stable-Baselines3's default ``buffer_size`` (1 000 000) would take 52.6 GiB;
    set ``buffer_size`` (50 000: 2.6 GiB).

    ## Actions (``Box(-1, 1, (4,))``)
    Heading-frame set-points, scaled to (vx ±1 m/s, vy ±1 m/s, vz ±0.5 m/s, yaw rate
    ±0.5 rad/s), held for ``hold_seconds`` (2 s, at most), then ``settle_seconds`` (2 s) of
    settling and one frame. A shorter step (``hold_seconds=0.5, settle_seconds=0``) is a
    faster control loop, as an autopilot takes set-points at any rate: fast enough to
    follow a heaving deck down.

    ## Rewards and episode end
    Touchdown (descending onto a surface) on the pad: +1, ``success``; anywhere else: −1;
    both terminate. Otherwise −0.01 for a step of 4 s, and that share of it for a shorter
    step; truncated after 320 s of flight: 80 steps of 2 s and their settle, or
    ceil(320 / (``hold_seconds`` + ``settle_seconds``)) steps of another length
    (``env.unwrapped.core.max_steps``). There is no ``TimeLimit`` wrapper
    (``env.spec.max_episode_steps`` is None): the env truncates its episodes itself.

    ## Start, arguments and info
    As `LandingEnv` (`deckland/Landing-v0`), and ``hold_seconds`` (2 s; a whole number of
    physics steps, at most 10 s). The bench flies an agent that declares its step
    (``control``, e.g. ``hierarchy-marine-following``) on envs made with it, on the same
    cases.

    ## Version history
    v0: first version; 2026-12-21: a touchdown is judged on the marker where it came down,
    not where the drone rests when its step ends (a moving deck carried landings off it);
    2026-12-24: ``hold_seconds``; the limit is in flight time (with ``settle_seconds=0`` an
    episode used to end after 80 steps, now after 160) and the step's reward scales with
    its length; no ``TimeLimit`` wrapper.
    """

    core_class = ContinuousLandingCore


class LandingContinuousVectorEnv(TaskVectorEnv):
    """Batched :class:`LandingContinuousEnv`."""

    core_class = ContinuousLandingCore
