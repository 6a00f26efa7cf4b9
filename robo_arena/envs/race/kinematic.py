"""Seed 003's motion controller for race_v0: a kinematic car (``dynamics="kinematic"``).

Seed 003 (section 3.2.2) moves each car once a frame by::

    directionAngle <- directionAngle + RotationAngleFromAgent
    speed          <- speed + AccelerationSpeedFromAgent
    transform(currentPosition, directionAngle, speed)

with no mass and no grip ("mass ... not counted", section 1.2). Here, each control step:

* heading += ``turn * radians(turn_step_deg)``, ``turn`` in [-1, 1] (> 0 left; the discrete and
  threshold action sets give -1, 0 or +1, so the heading changes by exactly one increment);
* speed += ``accel * speed_step``, ``accel`` in [-1, 1], then clipped to [0, ``max_speed``];
* the car then moves along its new heading at the new speed for the whole step (1 / control_hz s).

The car is still a pymunk body, so that walls and other cars stop it: the heading is set on the
body at the start of the step and the velocity (speed along the heading, no rotation) is written
into the body before each physics sub-step. Sub-steps are chosen so that no car moves more than
:data:`robo_arena.envs.race.simulation.MAX_SUBSTEP_TRAVEL` in one, less than half the car's width
plus the wall's half thickness, so a car cannot pass through a wall at any speed it can reach.
A contact changes the body's position (pymunk pushes it out), not the commanded speed.
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.envs.race.sensors import LASER_PRESETS
from robo_arena.envs.race.track_sensing import CULL_RANGE
from robo_arena.errors import UserError
from robo_arena.sim.validation import check_choice, check_number, finite_numbers

DYNAMICS = ("single_track", "kinematic")

TURN_STEP_DEG = 5.0  # degrees of heading per step at full turn (100 deg/s at 20 Hz)
SPEED_STEP = 0.5  # m/s of speed per step at full acceleration (10 m/s^2 at 20 Hz)
MAX_SPEED = 15.0  # m/s, the speed cap
MAX_SPEED_LIMIT = 100.0  # m/s, the largest max_speed accepted


def check_seed003_options(config) -> None:
    """Validate the kinematic-car, threshold-action and laser-range arguments of a
    :class:`~robo_arena.envs.race.config.RaceConfig`.

    :class:`~robo_arena.errors.UserError` (a ValueError; TypeError for a non-number) naming the
    argument, the value and what is allowed. The defaults are justified on docs/envs/race.md.
    """
    check_choice("dynamics", config.dynamics, DYNAMICS)
    check_number("turn_step_deg", config.turn_step_deg, 0.0, 90.0)
    check_number("speed_step", config.speed_step, 0.0, MAX_SPEED_LIMIT)
    _check_positive("max_speed", config.max_speed, MAX_SPEED_LIMIT, "m/s")
    if config.dynamics == "kinematic" and config.gearbox == "manual":
        raise UserError(
            "gearbox='manual' needs dynamics='single_track' (the kinematic car has no gears); "
            "use gearbox='automatic' with dynamics='kinematic'"
        )
    if config.gearbox == "manual" and config.action_type == "thresholds":
        raise UserError(
            "gearbox='manual' needs action_type='continuous' (the thresholds actions have no gear); "
            "use gearbox='automatic' with action_type='thresholds'"
        )
    if config.laser_range is not None:
        if config.sensors not in LASER_PRESETS:
            raise UserError(
                f"laser_range={config.laser_range!r} applies to sensors in {LASER_PRESETS}, not "
                f"sensors={config.sensors!r}; leave laser_range=None (the preset's own range)"
            )
        _check_positive("laser_range", config.laser_range, CULL_RANGE, "m")


def _check_positive(name: str, value, high: float, unit: str) -> None:
    check_number(name, value)  # a finite number
    if not 0.0 < value <= high:
        raise UserError(f"{name}={value!r} is not allowed; allowed: {finite_numbers(0.0, high, False)} ({unit})")


class KinematicCars:
    """The speed of every car (the heading is the pymunk body's angle) and the step rule."""

    def __init__(self, n: int, turn_step_deg: float, speed_step: float, max_speed: float):
        self.turn_step = math.radians(turn_step_deg)  # rad per step at turn = 1
        self.speed_step = speed_step
        self.max_speed = max_speed
        self.speed = np.zeros(n)

    def restart(self, cars) -> None:
        """Cars ``cars`` (indices or a boolean mask) stand still."""
        self.speed[cars] = 0.0

    def step(self, heading: np.ndarray, turn: np.ndarray, accel: np.ndarray,
             alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply one step's increments: returns the new headings (n,) and the velocity rows
        (n, 3) ``vx, vy, omega`` to hold during the step (zero for cars not ``alive``)."""
        turn = np.minimum(np.maximum(turn, -1.0), 1.0)
        new_heading = np.where(alive, heading + turn * self.turn_step, heading)
        self.speed = np.where(alive, next_speed(self.speed, accel, self.speed_step, self.max_speed), 0.0)
        velocity = np.zeros((len(heading), 3))
        velocity[:, 0] = self.speed * np.cos(new_heading)
        velocity[:, 1] = self.speed * np.sin(new_heading)
        return new_heading, velocity


def next_speed(speed, accel, speed_step: float, max_speed: float):
    """A kinematic car's speed after one step: ``speed + accel * speed_step`` (``accel`` clipped
    to [-1, 1]), clipped to [0, ``max_speed``]; the race BBR reckons its speed with it too."""
    accel = np.minimum(np.maximum(accel, -1.0), 1.0)
    return np.minimum(np.maximum(speed + accel * speed_step, 0.0), max_speed)


def kinematic_turn_and_accel(controls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 4) steer, throttle, brake, gear controls -> the kinematic car's ``turn`` (the
    steer) and ``accel`` (throttle minus brake), each in [-1, 1]."""
    return controls[:, 0], controls[:, 1] - controls[:, 2]
