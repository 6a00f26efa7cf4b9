"""Car dynamics of race_v0: a single-track (bicycle) model with gears, brakes and finite grip.

All cars are integrated together in numpy. The model computes, for one physics sub-step, the
velocity change that the tyres and the engine give each car; pymunk then moves the bodies
with that velocity and resolves contacts (walls, other cars). Reading the velocities back
from pymunk each sub-step is what carries collision impulses into the dynamics.

Model, per car, in the car frame (u forward speed, w lateral speed, omega yaw rate):

* Engine: gears 1-6 (and reverse in manual mode). Gear g drives up to its top speed
  ``GEAR_TOP_SPEED[g]``; below it the wheel force follows a torque curve scaled so that the
  power at the rev limit is ``engine_power``; past it the rev limiter cuts the force.
  The automatic gearbox picks the lowest gear whose top speed is above the current speed
  (with 5 % headroom). Drive goes to the rear axle only, so acceleration is limited by the
  rear tyres' grip.
* Brakes: deceleration ``brake * grip * g``, never reversing the car within a step.
* Resistance: aerodynamic drag ``0.5 rho Cd A u|u|`` and rolling resistance.
* Steering: the front wheel angle is ``steer * max_steer`` (steer > 0 turns left). The
  kinematic yaw rate ``u tan(delta) / wheelbase`` is what the car would do with infinite grip;
  the tyres can give at most ``sqrt((mu g)^2 - a_x^2)`` of lateral acceleration (friction
  circle), so the yaw rate that keeps the velocity on the car's heading is capped at that
  lateral acceleration divided by the speed. Taking a curve too fast therefore makes the car
  slide out on a wider circle than the one it steers for.
* Side slip: the lateral tyre force cancels any sideways speed (after a collision, or when
  the heading changed faster than the grip allowed), within the same grip budget.

Parameters are loosely those of a TORCS ``car1-trb1``-class car (1.2 t, ~250 kW).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.race import kernels
from robo_arena.sim import compiled

GRAVITY = 9.81  # m/s^2
AIR_DENSITY = 1.2  # kg/m^3

# Top speed of each gear at the rev limit, m/s; index 0 is reverse, index 1-6 the forward gears.
GEAR_TOP_SPEED = np.array([14.0, 18.0, 30.0, 42.0, 54.0, 66.0, 80.0])
# Automatic gearbox: shift up when the speed passes this fraction of the gear's top speed.
SHIFT_UP_FRACTION = 0.95


@dataclass(frozen=True)
class CarSpec:
    """Physical constants of a race car. Defaults are used by race_v0."""

    length: float = 4.5  # m, body length
    width: float = 1.9  # m, body width
    mass: float = 1200.0  # kg
    cg_to_front: float = 1.25  # m, centre of gravity to front axle
    cg_to_rear: float = 1.45  # m, centre of gravity to rear axle
    max_steer: float = 0.785  # rad, front wheel angle at full lock (TORCS SCR: about 0.785)
    engine_power: float = 250e3  # W at the rev limit
    grip: float = 1.5  # tyre friction coefficient mu
    drag_area: float = 0.75  # m^2, Cd * frontal area
    rolling_resistance: float = 0.015  # dimensionless coefficient
    slip_recovery_time: float = 0.05  # s, time constant with which the tyres cancel side slip

    @property
    def wheelbase(self) -> float:
        return self.cg_to_front + self.cg_to_rear

    @property
    def moment(self) -> float:
        """Yaw moment of inertia of a uniform box, kg m^2 (the same formula pymunk uses)."""
        return self.mass * (self.length**2 + self.width**2) / 12.0

    @property
    def rear_axle_load_fraction(self) -> float:
        return self.cg_to_front / self.wheelbase

    def top_speed(self) -> float:
        """The highest forward speed the dynamics can reach, m/s (6th gear's rev limit or the
        speed where drag and rolling resistance eat all the power, whichever is lower)."""
        drag = 0.5 * AIR_DENSITY * self.drag_area
        roll = self.rolling_resistance * GRAVITY
        speeds = np.linspace(1.0, GEAR_TOP_SPEED[-1], 4000)
        surplus = self.engine_power / speeds - (drag * speeds**2 + roll * self.mass)
        reachable = speeds[surplus > 0]
        return float(reachable.max()) if reachable.size else 0.0


def automatic_gear(forward_speed: np.ndarray) -> np.ndarray:
    """Gear 1-6 for each forward speed (m/s): the lowest gear with headroom left."""
    thresholds = SHIFT_UP_FRACTION * GEAR_TOP_SPEED[1:6]
    return 1 + np.searchsorted(thresholds, forward_speed, side="right")


# Per gear index (gear + 1: reverse, neutral, 1..6): top speed and full-throttle force scale.
_GEAR_TOP = np.concatenate([[GEAR_TOP_SPEED[0], 1.0], GEAR_TOP_SPEED[1:]])
_GEAR_SIGN = np.array([-1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])


def engine_force(spec: CarSpec, gear: np.ndarray, forward_speed: np.ndarray) -> np.ndarray:
    """Wheel force at full throttle, N (negative in reverse), before the grip limit.

    Torque curve ``0.75 + 0.5 x - 0.5 x^2`` of the rev fraction x = speed / gear top speed,
    scaled so the power at the rev limit (x = 1) is ``engine_power``; zero past the limit.
    """
    index = np.asarray(gear) + 1
    top = _GEAR_TOP[index]
    x = np.abs(forward_speed) / top
    scale = (spec.engine_power / 0.75) * _GEAR_SIGN[index] / top
    return scale * (0.75 + x * (0.5 - 0.5 * x)) * (x < 1.0)


class _Constants:
    """Per-spec numbers of :func:`substep_velocities`, computed once (tables by gear + 1)."""

    def __init__(self, spec: CarSpec):
        self.max_accel = spec.grip * GRAVITY
        self.drive_limit = self.max_accel * spec.rear_axle_load_fraction
        self.inv_top = 1.0 / _GEAR_TOP
        # engine_force / mass = scale * (0.75 + x (0.5 - 0.5 x)) = half_scale * (1.5 + x (1 - x))
        self.half_accel = 0.5 * (spec.engine_power / 0.75) * _GEAR_SIGN / _GEAR_TOP / spec.mass
        self.drag = 0.5 * AIR_DENSITY * spec.drag_area / spec.mass
        self.rolling = spec.rolling_resistance * GRAVITY
        self.steer_gain = spec.max_steer
        self.inv_wheelbase = 1.0 / spec.wheelbase
        self.yaw_accel = self.max_accel * spec.mass * spec.wheelbase / spec.moment
        self.slip_recovery_time = spec.slip_recovery_time
        self.shift_up = SHIFT_UP_FRACTION * GEAR_TOP_SPEED[1:6]


_CONSTANTS: dict[CarSpec, _Constants] = {}
_LAST: list = [None, None]  # the last spec asked for and its constants (hashing a CarSpec costs more than looking it up)


def tyre_constants(spec: CarSpec) -> _Constants:
    """The per-spec numbers the tyre model's kernels read (computed once per spec)."""
    if spec is _LAST[0]:
        return _LAST[1]
    constants = _CONSTANTS.get(spec)
    if constants is None:
        constants = _CONSTANTS[spec] = _Constants(spec)
    _LAST[:] = spec, constants
    return constants


def steer_yaw_gain(spec: CarSpec, steer: np.ndarray) -> np.ndarray:
    """(n,) kinematic yaw rate per m/s of forward speed, ``tan(steer * max_steer) / wheelbase``."""
    return np.tan(steer * spec.max_steer) * (1.0 / spec.wheelbase)


def substep_velocities(
    spec: CarSpec,
    heading: np.ndarray,
    velocity: np.ndarray,
    yaw_rate: np.ndarray,
    yaw_gain: np.ndarray,
    throttle: np.ndarray,
    brake: np.ndarray,
    gear: np.ndarray | None,
    dt: float,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`velocity_update` with the steering given as :func:`steer_yaw_gain` (computed once
    per control step) and ``velocity`` as an (n,) complex array ``vx + i vy``; writes the new
    ``vx, vy, omega`` into ``out`` (n, 3) if given. Complex numbers turn the world-frame
    velocity into the car frame and back with one multiplication each."""
    k = tyre_constants(spec)
    turn = np.exp(1j * heading)  # the car's axis as a unit complex number
    car_frame = velocity * turn.conjugate()
    if compiled.enabled():
        return _compiled_substep(k, turn, velocity, car_frame, yaw_rate, yaw_gain, throttle, brake, gear, dt, out)
    u = car_frame.real  # forward speed
    w = car_frame.imag  # lateral speed (left positive)
    max_accel = k.max_accel
    if gear is None:
        gear = 1 + k.shift_up.searchsorted(u, side="right")  # automatic_gear(u)
    index = gear + 1

    # Longitudinal: engine (rear-axle grip limited), resistance, brakes.
    speed = np.abs(u)
    x = speed * k.inv_top[index]  # rev fraction
    drive = (throttle * k.half_accel[index]) * (1.5 + x * (1.0 - x)) * (x < 1.0)
    drive = np.minimum(np.maximum(drive, -k.drive_limit), k.drive_limit)
    resistance = k.drag * u * speed + k.rolling * np.tanh(u)  # tanh: smooth sign(u) near standstill
    u_after_drive = u + (drive - resistance) * dt
    u_new = np.copysign(np.maximum(np.abs(u_after_drive) - brake * (max_accel * dt), 0.0), u_after_drive)
    accel_x = (u_new - u) * (1.0 / dt)

    # Lateral: friction circle; the yaw rate the tyres can hold at this speed.
    lateral_capacity = np.sqrt(np.maximum(max_accel * max_accel - accel_x * accel_x, 0.0))
    yaw_limit = lateral_capacity / np.maximum(np.abs(u_new), 1e-3)
    target_yaw = np.minimum(np.maximum(u_new * yaw_gain, -yaw_limit), yaw_limit)
    # Yaw acceleration is grip-limited too (front and rear axles push in opposite senses).
    max_yaw_change = k.yaw_accel * dt
    yaw_new = yaw_rate + np.minimum(np.maximum(target_yaw - yaw_rate, -max_yaw_change), max_yaw_change)

    # Lateral tyre force: follow the turn (u * omega) and cancel side slip, within capacity.
    # (The body turns by yaw * dt during the step, so a_y = u * yaw keeps w at 0 and the
    # extra term relaxes existing slip; stable because the time constant is >= dt.)
    desired_lateral = u_new * yaw_new - w * (1.0 / max(k.slip_recovery_time, dt))
    accel_y = np.minimum(np.maximum(desired_lateral, -lateral_capacity), lateral_capacity)

    # Integrate in the world frame: forward change along the heading, tyre force sideways.
    new_velocity = velocity + (accel_x + 1j * accel_y) * (turn * dt)
    if out is None:
        out = np.empty((len(heading), 3))
    out[:, 0] = new_velocity.real
    out[:, 1] = new_velocity.imag
    out[:, 2] = yaw_new
    return out, gear


def _compiled_substep(k, turn, velocity, car_frame, yaw_rate, yaw_gain, throttle, brake, gear, dt, out):
    """:func:`substep_velocities` by the numba kernel (the same floats): numpy gives the
    car-frame velocity and ``tanh`` (numpy's ``tanh`` is not libm's, bit for bit)."""
    n = len(turn)
    if out is None:
        out = np.empty((n, 3))
    automatic = gear is None
    gear_out = np.empty(n, np.int64)
    gear_in = gear_out if automatic else np.asarray(gear, dtype=np.int64)
    kernels.substep_velocities_kernel(
        turn, velocity, car_frame, np.tanh(car_frame.real), yaw_rate, yaw_gain, throttle, brake, gear_in,
        automatic, k.shift_up, k.inv_top, k.half_accel, k.drive_limit, k.drag, k.rolling, k.max_accel,
        k.yaw_accel, 1.0 / max(k.slip_recovery_time, dt), dt, out, gear_out,
    )
    return out, gear_out if automatic else gear


def substep_from_state(spec: CarSpec, state: np.ndarray, steer_tan: np.ndarray, controls: np.ndarray,
                       gear: np.ndarray | None, racing: np.ndarray, dt: float, out: np.ndarray, gear_out: np.ndarray,
                       scratch: np.ndarray) -> None:
    """:func:`substep_velocities` from a (n, 6) state read (``angle, x, y, vx, vy, omega``) by
    the compiled kernels, the same floats: ``steer_tan`` (n,) = ``tan(steer * max_steer)`` (numpy's),
    ``controls`` (n, 4) steer, throttle, brake, gear; ``gear`` (n,) int, or None for the
    automatic gearbox. Writes ``vx, vy, omega`` into ``out`` (n, 3), 0 in the rows of cars that
    are not ``racing`` (parked), and the gears into ``gear_out``; ``scratch`` is an (n,) buffer.
    Only where :func:`robo_arena.sim.compiled.enabled`."""
    k = tyre_constants(spec)
    automatic = gear is None
    kernels.forward_speed_kernel(state, scratch)
    np.tanh(scratch, out=scratch)  # numpy's tanh (not libm's)
    kernels.substep_kernel(state, scratch, steer_tan, 1.0 / spec.wheelbase, controls, gear_out if automatic else gear,
                           automatic, racing, k.shift_up, k.inv_top, k.half_accel, k.drive_limit, k.drag, k.rolling,
                           k.max_accel, k.yaw_accel, 1.0 / max(k.slip_recovery_time, dt), dt, out, gear_out)


def velocity_update(
    spec: CarSpec,
    heading: np.ndarray,
    velocity: np.ndarray,
    yaw_rate: np.ndarray,
    steer: np.ndarray,
    throttle: np.ndarray,
    brake: np.ndarray,
    gear: np.ndarray | None,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One sub-step of ``dt`` s: returns the new (n, 3) ``vx, vy, omega`` and the gears used.

    ``heading`` (n,) rad, ``velocity`` (n, 2) m/s, ``yaw_rate`` (n,) rad/s; controls (n,):
    ``steer`` in [-1, 1] (> 0 left), ``throttle`` and ``brake`` in [0, 1], ``gear`` int in
    {-1, 0, 1..6}, or None for the automatic gearbox. (Written with few numpy calls: at 1-16
    cars the call overhead, not the arithmetic, is the cost; the simulation calls
    :func:`substep_velocities` directly, with the steering term computed once per step.)
    """
    velocity = np.asarray(velocity, dtype=np.float64)
    complex_velocity = velocity[:, 0] + 1j * velocity[:, 1]
    gear = None if gear is None else np.asarray(gear)
    return substep_velocities(
        spec, np.asarray(heading, dtype=np.float64), complex_velocity, yaw_rate,
        steer_yaw_gain(spec, np.asarray(steer, dtype=np.float64)), throttle, brake, gear, dt,
    )
