"""Quadrotor of the AR.Drone 2.0 class, modelled like the tum_simulator Gazebo plug-in.

The drone takes velocity set-points in its heading frame ``(vx, vy, vz, yaw_rate)``.
A PD velocity loop turns them into desired accelerations; divided by g these become
tilt set-points (capped), tracked by a PD attitude loop acting through the inertia.
Thrust along the body z axis compensates gravity and tilt. Because the attitude loop
is slow, starting and stopping rocks the drone (and its camera) in roll and pitch,
as it does in the thesis's simulator.

With the aerodynamic model on (any wind, or ``aerodynamics=True``), linear rotor drag
acts on the velocity relative to the air and the thrust gains the ground effect near the
surface below (``deckland.sim.wind``), and the velocity loop gains an integral term, as a
real autopilot's has, so that a hovering drone holds its place in a steady wind; off, the
model is exactly the one above.

The state of ``n`` drones is held in one array so that batched environments step all
of them in one compiled loop; the sub-step loop runs at ``physics_hz`` (100 Hz or more).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from deckland.sim.wind import (
    AIR,
    ETA,
    GUST_LENGTH,
    GUST_PEAK,
    GUST_WAIT,
    GUST_X,
    MEAN,
    TURBULENCE,
    WIND_STATE_SIZE,
    WindConfig,
    dryden_low_altitude,
    ground_effect,
    gust_speed,
)

# Column layout of the state array, shape (n, STATE_SIZE).
POS = slice(0, 3)
VEL = slice(3, 6)
ATT = slice(6, 9)  # roll, pitch, yaw (ZYX Euler angles)
RATES = slice(9, 12)  # body angular rates p, q, r
ACC = slice(12, 15)  # last world-frame acceleration, the derivative the velocity loop damps
THRUST = 15  # thrust the rotors deliver now (lags the command)
STATE_SIZE = 16


@dataclass(frozen=True)
class VehicleConfig:
    """Parameters of the drone model (defaults: tum_simulator / QLaB)."""

    mass: float = 1.477
    """Mass in kg."""
    inertia: tuple[float, float, float] = (0.01152, 0.01152, 0.0218)
    """Diagonal of the inertia tensor in kg m²."""
    velocity_kp: float = 5.0
    """Proportional gain of the velocity loop (1/s)."""
    velocity_kd: float = 1.0
    """Derivative gain of the velocity loop, acting on the measured acceleration."""
    attitude_kp: float = 10.0
    """Proportional gain of the roll/pitch loop (1/s²)."""
    attitude_kd: float = 5.0
    """Derivative gain of the roll/pitch loop (1/s)."""
    yaw_rate_kp: float = 5.0
    """Proportional gain of the yaw-rate loop (1/s)."""
    max_tilt: float = 0.5
    """Cap on the roll/pitch set-point in rad."""
    max_thrust: float = 30.0
    """Thrust is clamped to [0, max_thrust] N."""
    max_speed_xy: float = 2.0
    """Cap on the horizontal velocity set-point in m/s."""
    max_speed_z: float = 0.5
    """Cap on the vertical velocity set-point in m/s."""
    max_yaw_rate: float = 1.5
    """Cap on the yaw-rate set-point in rad/s."""
    command_noise: float = 0.05
    """Half-width of the uniform noise added to each set-point at every physics step."""
    drift: float = 0.03
    """Half-width of the uniform drift added to the set-points (m/s, rad/s)."""
    drift_period: float = 5.0
    """Seconds between two draws of the drift."""
    motor_time_constant: float = 0.05
    """First-order lag of the rotors' thrust behind its command, s. Without it the
    acceleration term of the vertical loop would feed straight back on itself."""
    physics_hz: float = 100.0
    """Integration rate of the sub-step loop."""
    gravity: float = 9.81
    """Gravitational acceleration in m/s²."""
    drag: float = 0.58
    """Linear rotor drag per unit mass, 1/s, on the velocity relative to the air (with the
    aerodynamic model on): the AR.Drone's c1 = 0.58 of tum_ardrone's EKF motion model
    (Engel, Sturm & Cremers, IROS 2012), v̇ = c1 (c2 · tilt − v), identified in flight."""
    rotor_radius: float = 0.1
    """Rotor radius R in m for the ground effect (AR.Drone propellers: about 0.2 m across)."""
    velocity_ki: float = 1.0
    """Integral gain of the velocity loop (1/s²), with the aerodynamic model on: it trims out
    the drag, so moves reach their set-point and a hover holds its place in a steady wind.
    Its correction is capped at what the tilt cap can give (anti-windup)."""

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            values = value if isinstance(value, tuple) else (value,)
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"VehicleConfig.{field.name} must be finite, got {value!r}")
        if self.physics_hz < 100.0:
            raise ValueError(
                f"VehicleConfig.physics_hz={self.physics_hz} is below 100 Hz; the attitude loop"
                " needs at least 100 Hz to be integrated faithfully"
            )
        if self.mass <= 0 or min(self.inertia) <= 0 or self.motor_time_constant <= 0:
            raise ValueError("VehicleConfig.mass, inertia and motor_time_constant must be positive")
        if self.drag < 0 or self.rotor_radius <= 0 or self.velocity_ki < 0:
            raise ValueError("VehicleConfig.drag and velocity_ki must be >= 0 and rotor_radius > 0")

    def packed(self, noise: bool, drift: bool) -> np.ndarray:
        """The parameters in the order the compiled loop reads them."""
        return np.array(
            [
                self.velocity_kp,
                self.velocity_kd,
                self.attitude_kp,
                self.attitude_kd,
                self.yaw_rate_kp,
                *self.inertia,
                self.mass,
                self.gravity,
                self.max_tilt,
                self.max_thrust,
                self.command_noise if noise else 0.0,
                self.drift if drift else 0.0,
                self.drift_period,
                self.max_speed_xy,
                self.max_speed_z,
                self.max_yaw_rate,
                self.motor_time_constant,
            ],
            dtype=np.float64,
        )


DRIFT_STREAM = np.uint64(0xD1B54A32D192ED03)
"""XOR-ed into a drone's seed for its drift draws, so they are independent of its noise."""
WIND_STREAM = np.uint64(0x634E7E0453774C1D)
"""XOR-ed into a drone's seed for its wind draws: keys ``step * 8 + 0..5`` in flight."""
EPISODE_KEY = np.uint64(1 << 63)
"""First key of the wind's per-episode draws (direction, first gust, initial turbulence),
added to, never multiplied: no step counter reaches it (2**60 steps at 100 Hz is 3e8 years)."""


@njit(cache=True, inline="always")
def _uniform(seed: np.uint64, counter: np.uint64) -> float:
    """Counter-based splitmix64: a uniform draw in [-1, 1) that depends only on its inputs.

    Drawing noise from (per-drone seed, step counter) keeps every drone's noise the same
    whatever the batch it is stepped in, which makes batched and single runs identical.
    """
    z = seed + counter * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)) * (2.0 / 9007199254740992.0) - 1.0


# Columns of the aerodynamic parameters (``Vehicles.aero``): the vehicle's, then the wind's
# (``WindConfig.packed``); the two ranges take two columns each, low and high.
AERO_ON, DRAG, ROTOR_RADIUS, CLEARANCE, WIND_SPEED = 0, 1, 2, 3, 4
TURBULENCE_ON, GUSTS_ON, GUST_INTERVAL, PEAK_RANGE, LENGTH_RANGE, MIN_AIRSPEED = 5, 6, 7, 8, 10, 12
VELOCITY_KI = 13


@njit(cache=True, inline="always")
def _between(low: float, high: float, draw: float) -> float:
    """A uniform draw in [-1, 1) mapped onto [low, high)."""
    return low + (high - low) * 0.5 * (draw + 1.0)


@njit(cache=True, inline="always")
def _exponential(mean: float, draw: float) -> float:
    """An exponential draw of ``mean`` from a uniform one in [-1, 1) (1 - u lies in (0, 1])."""
    return -mean * math.log(1.0 - 0.5 * (draw + 1.0))


@njit(cache=True, inline="always")
def _normal(seed: np.uint64, key: np.uint64) -> float:
    """A standard normal draw (Box–Muller) from the uniforms of keys ``key`` and ``key + 1``."""
    radius = math.sqrt(-2.0 * math.log(1.0 - 0.5 * (_uniform(seed, key) + 1.0)))
    return radius * math.cos(math.pi * (_uniform(seed, key + np.uint64(1)) + 1.0))


@njit(cache=True)
def reset_wind(wind, index, seeds, aero):
    """Draw the episode's wind for drones ``index``: the mean wind's direction, the wait for
    the first gust and turbulence states from their stationary (unit normal) law, so that
    an episode does not start in still air. Only the drone's seed is read."""
    speed = aero[WIND_SPEED]
    for i in index:
        seed = seeds[i] ^ WIND_STREAM
        direction = math.pi * _uniform(seed, EPISODE_KEY)
        wind[i, :] = 0.0
        wind[i, 0] = speed * math.cos(direction)
        wind[i, 1] = speed * math.sin(direction)
        for a in range(3):
            wind[i, ETA + a] = _normal(seed, EPISODE_KEY + np.uint64(1 + 2 * a))
        wind[i, GUST_X] = -1.0
        first = _uniform(seed, EPISODE_KEY + np.uint64(7))
        wind[i, GUST_WAIT] = _exponential(aero[GUST_INTERVAL], first)
        wind[i, AIR] = wind[i, 0]
        wind[i, AIR + 1] = wind[i, 1]


@njit(cache=True, inline="always")
def _airspeed(rx: float, ry: float, rz: float, floor: float) -> float:
    """The speed relative to the mean wind, at least ``floor``: the frozen field's speed."""
    return max(math.sqrt(rx * rx + ry * ry + rz * rz), floor)


@njit(cache=True, inline="always")
def air_velocity(w, aero, seed, counter, every, z, vx, vy, vz, dt):
    """Advance one drone's wind state ``w`` (a row of ``Vehicles.wind``) by ``dt`` at height
    ``z`` and velocity ``(vx, vy, vz)``; returns the air velocity at the drone (world frame).

    ``seed`` is the drone's seed XOR :data:`WIND_STREAM`, ``counter`` its physics step; the
    turbulence is stepped every ``every`` physics steps and held in between."""
    speed = aero[WIND_SPEED]
    mx, my = w[0], w[1]
    key = np.uint64(counter) * np.uint64(8)
    if aero[TURBULENCE_ON] > 0.0 and counter % every == 0:
        sigma_u, sigma_w, length_u, length_w = dryden_low_altitude(z, speed)
        held = _airspeed(vx - mx, vy - my, vz, aero[MIN_AIRSPEED]) * dt * every
        a_u = math.exp(-held / length_u)
        a_w = math.exp(-held / length_w)
        # √3: a uniform draw on [-1, 1) has variance 1/3, and the state must keep variance 1.
        b_u = math.sqrt(3.0 * (1.0 - a_u * a_u))
        b_w = math.sqrt(3.0 * (1.0 - a_w * a_w))
        w[ETA] = a_u * w[ETA] + b_u * _uniform(seed, key)
        w[ETA + 1] = a_u * w[ETA + 1] + b_u * _uniform(seed, key + np.uint64(1))
        w[ETA + 2] = a_w * w[ETA + 2] + b_w * _uniform(seed, key + np.uint64(2))
        along, across = sigma_u * w[ETA] / speed, sigma_u * w[ETA + 1] / speed
        w[TURBULENCE] = mx * along - my * across
        w[TURBULENCE + 1] = my * along + mx * across
        w[TURBULENCE + 2] = sigma_w * w[ETA + 2]
    wx, wy, wz = mx + w[TURBULENCE], my + w[TURBULENCE + 1], w[TURBULENCE + 2]
    if aero[GUSTS_ON] > 0.0:
        if w[GUST_X] < 0.0:
            w[GUST_WAIT] -= dt
            if w[GUST_WAIT] <= 0.0:  # the next gust arrives
                w[GUST_X] = 0.0
                peak = _uniform(seed, key + np.uint64(3))
                w[GUST_PEAK] = speed * _between(aero[PEAK_RANGE], aero[PEAK_RANGE + 1], peak)
                length = _uniform(seed, key + np.uint64(4))
                w[GUST_LENGTH] = _between(aero[LENGTH_RANGE], aero[LENGTH_RANGE + 1], length)
        if w[GUST_X] >= 0.0:
            gust = gust_speed(w[GUST_X], w[GUST_PEAK], w[GUST_LENGTH]) / speed
            wx += mx * gust
            wy += my * gust
            # The gust is a shape in space: the drone moves through it at its airspeed.
            w[GUST_X] += _airspeed(vx - mx, vy - my, vz, aero[MIN_AIRSPEED]) * dt
            if w[GUST_X] > 2.0 * w[GUST_LENGTH]:
                w[GUST_X] = -1.0
                wait = _uniform(seed, key + np.uint64(5))
                w[GUST_WAIT] = _exponential(aero[GUST_INTERVAL], wait)
    w[AIR], w[AIR + 1], w[AIR + 2] = wx, wy, wz
    return wx, wy, wz


def turbulence_every(dt: float, period: float) -> int:
    """Physics steps between two turbulence steps: ``period`` s, and at least one."""
    return max(1, round(period / dt))


@njit(cache=True)
def sample_wind(w, aero, seed, height, velocity, dt, every, n_steps):
    """The air velocity (n_steps, 3) that a drone held at ``height`` m with ``velocity``
    would feel from wind state ``w`` (updated in place), drawn exactly as the integrator
    draws it from steps 0, 1, ...: for tests and studies of the wind alone."""
    out = np.empty((n_steps, 3))
    stream = seed ^ WIND_STREAM
    for k in range(n_steps):
        wx, wy, wz = air_velocity(
            w, aero, stream, k, every, height, velocity[0], velocity[1], velocity[2], dt
        )
        out[k, 0], out[k, 1], out[k, 2] = wx, wy, wz
    return out


@njit(cache=True)
def integrate(
    state,
    command,
    n_steps,
    dt,
    params,
    seeds,
    counters,
    drift,
    drift_clock,
    floor_z,
    contact,
    contact_step,
    contact_vz,
    motors,
    record,
    record_every,
    aero,
    wind,
    every,
    integral,
):
    """Advance every drone ``i`` by ``n_steps[i]`` physics steps of ``dt`` under ``command[i]``.

    ``state``, ``counters``, ``drift``, ``drift_clock`` and ``contact`` are updated in place.
    A drone that reaches ``floor_z[i]`` rests there (contact set; ``contact_step[i]`` and
    ``contact_vz[i]`` keep the step and vertical speed of its first touch); one whose ``motors[i]``
    is off gets no thrust (a touchdown cut-off: it drops). When ``record`` has
    rows, the position and attitude are written every ``record_every`` steps. With
    ``aero[AERO_ON]`` set, drag on the velocity relative to the air and the ground effect
    act too, and ``integral`` (each drone's integrated velocity error, world frame) feeds
    the velocity loop; with a wind, ``wind`` (the drones' wind states) is advanced as well.
    """
    kp_v, kd_v, kp_a, kd_a, kp_yaw = params[0], params[1], params[2], params[3], params[4]
    ix, iy, iz, mass, g = params[5], params[6], params[7], params[8], params[9]
    max_tilt, max_thrust, noise_amp, drift_amp = params[10], params[11], params[12], params[13]
    drift_period, vmax_xy, vmax_z, rmax = params[14], params[15], params[16], params[17]
    motor_gain = min(1.0, dt / params[18])
    aero_on = aero[AERO_ON] > 0.0
    windy = aero_on and aero[WIND_SPEED] > 0.0
    drag, radius, clearance = aero[DRAG], aero[ROTOR_RADIUS], aero[CLEARANCE]
    ki_v = aero[VELOCITY_KI] if aero_on else 0.0
    # Anti-windup: the integral's share of each tilt set-point never exceeds the tilt cap
    # (per heading axis, as the cap acts), nor its vertical share half of g.
    trim_xy = g * max_tilt / ki_v if ki_v > 0.0 else 0.0
    trim_z = 0.5 * g / ki_v if ki_v > 0.0 else 0.0
    n = state.shape[0]
    n_record = record.shape[1]
    for i in range(n):
        s = state[i]
        w = wind[i]
        wind_seed = seeds[i] ^ WIND_STREAM
        for k in range(n_steps[i]):
            step = counters[i]
            if drift_amp > 0.0 and drift_clock[i] <= 0.0:
                # Its own stream (another seed): a key built from the step counter alone
                # would repeat the command noise's draws of the same step.
                drift_seed = seeds[i] ^ DRIFT_STREAM
                for a in range(4):
                    drift[i, a] = drift_amp * _uniform(
                        drift_seed, np.uint64(counters[i]) * np.uint64(4) + np.uint64(a)
                    )
                drift_clock[i] = drift_period
            drift_clock[i] -= dt
            cmd = np.empty(4)
            for a in range(4):
                c = command[i, a] + drift[i, a]
                if noise_amp > 0.0:
                    # Every operand uint64: numba promotes uint64 + int64 to float64, and the
                    # hash of a float counter drew from [-1, 0) only (docs: changelog).
                    key = np.uint64(counters[i]) * np.uint64(4) + np.uint64(a)
                    c += noise_amp * _uniform(seeds[i], key)
                cmd[a] = c
            counters[i] += 1
            cmd[0] = min(max(cmd[0], -vmax_xy), vmax_xy)
            cmd[1] = min(max(cmd[1], -vmax_xy), vmax_xy)
            cmd[2] = min(max(cmd[2], -vmax_z), vmax_z)
            cmd[3] = min(max(cmd[3], -rmax), rmax)

            roll, pitch, yaw = s[6], s[7], s[8]
            cy, sy = math.cos(yaw), math.sin(yaw)
            # Velocity and acceleration in the heading frame (yaw only).
            vhx = cy * s[3] + sy * s[4]
            vhy = -sy * s[3] + cy * s[4]
            ahx = cy * s[12] + sy * s[13]
            ahy = -sy * s[12] + cy * s[13]
            pitch_sp = (kp_v * (cmd[0] - vhx) - kd_v * ahx) / g
            roll_sp = -(kp_v * (cmd[1] - vhy) - kd_v * ahy) / g
            az_sp = kp_v * (cmd[2] - s[5]) - kd_v * s[14]
            if ki_v > 0.0:
                # Kept in the world frame, so that a turn does not turn the trim; capped in
                # the heading frame, where the tilt cap acts.
                ihx = cy * integral[i, 0] + sy * integral[i, 1]
                ihy = -sy * integral[i, 0] + cy * integral[i, 1]
                if s[2] > floor_z[i]:  # resting on a surface, the loop does not wind up
                    ihx = min(max(ihx + (cmd[0] - vhx) * dt, -trim_xy), trim_xy)
                    ihy = min(max(ihy + (cmd[1] - vhy) * dt, -trim_xy), trim_xy)
                    integral[i, 0] = cy * ihx - sy * ihy
                    integral[i, 1] = sy * ihx + cy * ihy
                    vertical = integral[i, 2] + (cmd[2] - s[5]) * dt
                    integral[i, 2] = min(max(vertical, -trim_z), trim_z)
                pitch_sp += ki_v * ihx / g
                roll_sp -= ki_v * ihy / g
                az_sp += ki_v * integral[i, 2]
            pitch_sp = min(max(pitch_sp, -max_tilt), max_tilt)
            roll_sp = min(max(roll_sp, -max_tilt), max_tilt)

            # Attitude loop: the plug-in commands torque = I * PD, so the PD term is the
            # angular acceleration; the rigid body adds its gyroscopic coupling.
            p_dot = kp_a * (roll_sp - roll) - kd_a * s[9] + (iy - iz) * s[10] * s[11] / ix
            q_dot = kp_a * (pitch_sp - pitch) - kd_a * s[10] + (iz - ix) * s[9] * s[11] / iy
            r_dot = kp_yaw * (cmd[3] - s[11]) + (ix - iy) * s[9] * s[10] / iz
            s[9] += p_dot * dt
            s[10] += q_dot * dt
            s[11] += r_dot * dt
            cr, sr = math.cos(roll), math.sin(roll)
            cp, sp = math.cos(pitch), math.sin(pitch)
            tp = sp / cp
            s[6] += (s[9] + sr * tp * s[10] + cr * tp * s[11]) * dt
            s[7] += (cr * s[10] - sr * s[11]) * dt
            s[8] += ((sr * s[10] + cr * s[11]) / cp) * dt

            thrust_sp = mass * (az_sp + g) / max(cr * cp, 0.2)
            thrust_sp = min(max(thrust_sp, 0.0), max_thrust) if motors[i] else 0.0
            s[15] += (thrust_sp - s[15]) * motor_gain
            t_over_m = s[15] / mass
            if aero_on:
                # The rotor plane sits at body height: `clearance` above the surface at rest.
                t_over_m *= ground_effect(s[2] - floor_z[i] + clearance, radius)
            ax = t_over_m * (cy * sp * cr + sy * sr)
            ay = t_over_m * (sy * sp * cr - cy * sr)
            az = t_over_m * cp * cr - g
            if aero_on:
                wx, wy, wz = 0.0, 0.0, 0.0
                if windy:
                    wx, wy, wz = air_velocity(
                        w, aero, wind_seed, step, every, s[2], s[3], s[4], s[5], dt
                    )
                ax -= drag * (s[3] - wx)
                ay -= drag * (s[4] - wy)
                az -= drag * (s[5] - wz)
            s[12], s[13], s[14] = ax, ay, az
            s[3] += ax * dt
            s[4] += ay * dt
            s[5] += az * dt
            s[0] += s[3] * dt
            s[1] += s[4] * dt
            s[2] += s[5] * dt
            if s[2] <= floor_z[i]:
                if not contact[i]:
                    contact_step[i] = k
                    contact_vz[i] = s[5]
                # Resting on the ground or deck: no sinking, no sliding.
                s[2] = floor_z[i]
                s[3] = 0.0
                s[4] = 0.0
                s[5] = max(s[5], 0.0)
                contact[i] = True
            if n_record > 0 and k % record_every == 0:
                r = min(k // record_every, n_record - 1)
                for a in range(6):
                    record[i, r, a] = s[a] if a < 3 else s[a + 3]


class Vehicles:
    """A batch of ``n`` drones sharing one configuration."""

    def __init__(
        self,
        n: int,
        config: VehicleConfig | None = None,
        *,
        noise: bool = True,
        drift: bool = True,
        wind: WindConfig | None = None,
        aerodynamics: bool = False,
        clearance: float = 0.1,
    ) -> None:
        """``wind``: the air (calm by default); ``aerodynamics``: drag and ground effect in
        calm air too (any wind turns them on, as the wind acts through the drag);
        ``clearance``: the rotor plane's height above the surface when the drone rests on
        its floor (the World's leg clearance)."""
        self.n = n
        self.config = config or VehicleConfig()
        self.params = self.config.packed(noise, drift)
        self.wind_config = wind or WindConfig()
        self.aerodynamics = bool(aerodynamics) or self.wind_config.speed > 0.0
        self.aero = np.array(
            [
                float(self.aerodynamics),
                self.config.drag,
                self.config.rotor_radius,
                clearance,
                *self.wind_config.packed(),
                self.config.velocity_ki,
            ]
        )
        self.wind = np.zeros((n, WIND_STATE_SIZE))
        """Each drone's wind: see the column layout in ``deckland.sim.wind``."""
        self.dt = 1.0 / self.config.physics_hz
        self.turbulence_every = turbulence_every(self.dt, self.wind_config.turbulence_period)
        self.state = np.zeros((n, STATE_SIZE))
        self.seeds = np.zeros(n, dtype=np.uint64)
        self.counters = np.zeros(n, dtype=np.int64)
        self.drift = np.zeros((n, 4))
        self.drift_clock = np.zeros(n)
        self.motors = np.ones(n, dtype=np.bool_)
        """Whether each drone's rotors run; switched off for a touchdown."""
        self._no_record = np.zeros((n, 0, 6))
        self.contact_seconds = np.zeros(n)
        self.contact_vz = np.zeros(n)
        self.integral = np.zeros((n, 3))
        """Each drone's integrated velocity error (m, world frame), with aerodynamics on."""

    STATE = (
        "state",
        "seeds",
        "counters",
        "drift",
        "drift_clock",
        "motors",
        "contact_seconds",
        "contact_vz",
        "wind",
        "integral",
    )
    """The arrays that change as the drones fly (the rest follows from the config)."""

    def get_state(self) -> dict[str, np.ndarray]:
        """Copies of the arrays of :attr:`STATE`, to continue exactly with :meth:`set_state`."""
        return {name: getattr(self, name).copy() for name in self.STATE}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`get_state` of a batch of the same size."""
        for name in self.STATE:
            if name == "wind" and name not in state and not self.wind_config.speed > 0.0:
                # Saved before the wind existed (a calm batch, whose wind is never read).
                self.wind[...] = 0.0
                continue
            if name == "integral" and name not in state and not self.aerodynamics:
                # Saved before the integral term existed (it is zero without aerodynamics).
                self.integral[...] = 0.0
                continue
            getattr(self, name)[...] = state[name]

    def reset(
        self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray, seeds: np.ndarray
    ) -> None:
        """Place drones ``index`` hovering at ``position`` with heading ``yaw``."""
        self.state[index] = 0.0
        self.state[index, POS] = position
        self.state[index, 8] = yaw
        self.state[index, THRUST] = self.config.mass * self.config.gravity  # hovering
        self.seeds[index] = seeds
        self.counters[index] = 0
        self.drift[index] = 0.0
        self.drift_clock[index] = 0.0
        self.motors[index] = True
        self.wind[index] = 0.0
        self.integral[index] = 0.0
        if self.wind_config.speed > 0.0:  # calm: no draws, the wind state stays zero
            reset_wind(self.wind, np.atleast_1d(np.arange(self.n)[index]), self.seeds, self.aero)
            if self.config.velocity_ki > 0.0:
                # The drone has hovered in this wind before the episode: its loop is trimmed
                # against the mean wind's drag (within the anti-windup cap).
                # Within the anti-windup cap of the heading frame (set by the yaw at reset).
                ki, yaw = self.config.velocity_ki, self.state[index, 8]
                trim = -self.config.drag * self.wind[index, MEAN] / ki
                c, s = np.cos(yaw), np.sin(yaw)
                cap = self.config.gravity * self.config.max_tilt / ki
                hx = np.clip(c * trim[..., 0] + s * trim[..., 1], -cap, cap)
                hy = np.clip(-s * trim[..., 0] + c * trim[..., 1], -cap, cap)
                self.integral[index, 0] = c * hx - s * hy
                self.integral[index, 1] = s * hx + c * hy

    def advance(
        self,
        command: np.ndarray,
        seconds: np.ndarray | float,
        floor_z: np.ndarray,
        record: np.ndarray | None = None,
        record_every: int = 1,
    ) -> np.ndarray:
        """Hold ``command`` (n, 4) for ``seconds``; returns which drones touched their floor.

        For those, :attr:`contact_seconds` (into this call) and :attr:`contact_vz` (m/s, the
        drone's vertical velocity) tell when and how fast they first touched."""
        n_steps = np.broadcast_to(np.rint(np.asarray(seconds) / self.dt), (self.n,)).astype(
            np.int64
        )
        contact = np.zeros(self.n, dtype=np.bool_)
        contact_step = np.zeros(self.n, dtype=np.int64)
        self.contact_vz = np.zeros(self.n)
        integrate(
            self.state,
            np.ascontiguousarray(command, dtype=np.float64),
            n_steps,
            self.dt,
            self.params,
            self.seeds,
            self.counters,
            self.drift,
            self.drift_clock,
            np.ascontiguousarray(floor_z, dtype=np.float64),
            contact,
            contact_step,
            self.contact_vz,
            self.motors,
            self._no_record if record is None else record,
            max(1, record_every),
            self.aero,
            self.wind,
            self.turbulence_every,
            self.integral,
        )
        self.contact_seconds = (contact_step + 1) * self.dt
        return contact

    @property
    def position(self) -> np.ndarray:
        return self.state[:, POS]

    @property
    def velocity(self) -> np.ndarray:
        return self.state[:, VEL]

    @property
    def attitude(self) -> np.ndarray:
        return self.state[:, ATT]


def normalised_to_setpoints(u: np.ndarray, config: VehicleConfig) -> np.ndarray:
    """Map the AR.Drone interface ``(roll, pitch, yaw, gaz)`` in [-1, 1] to set-points.

    As tum_simulator reads ``cmd_vel``: pitch is the forward speed, roll the lateral speed
    (positive = left), gaz the climb rate, in m/s, and yaw the yaw rate in rad/s, one unit
    each; the vehicle's caps (0.5 m/s vertical) then apply.
    """
    u = np.clip(np.asarray(u, dtype=np.float64), -1.0, 1.0)
    roll, pitch, yaw, gaz = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
    setpoints = np.stack([pitch, roll, gaz, yaw], axis=-1)
    caps = np.array(
        [config.max_speed_xy, config.max_speed_xy, config.max_speed_z, config.max_yaw_rate]
    )
    return np.clip(setpoints, -caps, caps)
