"""Differential-drive kinematics shared by the wheeled-robot environments.

A differential-drive robot (Khepera, e-puck, a rover) has two wheels on one axle, a distance
``axle`` apart, whose rim speeds ``v_left`` and ``v_right`` (m/s) fix its motion in the plane:

* forward speed ``v = (v_right + v_left) / 2`` along the heading,
* turn rate ``omega = (v_right - v_left) / axle`` (rad/s, positive = counter-clockwise = left).

Everything here is vectorised over robots (arrays of shape (n,)) and uses SI units. Two ways to
move robots are offered:

* :func:`body_velocities` gives the world-frame ``(vx, vy, omega)`` rows that
  :meth:`robo_arena.sim.world.BodyStates.write_velocities` takes, so that pymunk moves the
  bodies and resolves their contacts (the wheels are treated as ideal: the commanded velocity
  is re-imposed every physics sub-step, contacts only stop the robot from penetrating);
* :func:`integrate_pose` advances poses exactly along the circular arc the wheels describe
  during ``dt``, for simulations without physics (or for tests of the above).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.sim import compiled, robot_kernels

__all__ = [
    "DiffDriveSpec",
    "KHEPERA",
    "EPUCK",
    "wheel_speeds",
    "body_twist",
    "body_velocities",
    "commanded_velocities",
    "integrate_pose",
    "normalised_wheel_speeds",
]


@dataclass(frozen=True)
class DiffDriveSpec:
    """Geometry and limits of a two-wheeled robot (SI units)."""

    radius: float  # m, radius of the round body
    axle: float  # m, distance between the wheels' contact points
    wheel_radius: float  # m
    max_wheel_speed: float  # m/s, rim speed of a wheel at full command
    mass: float  # kg

    @property
    def max_wheel_rate(self) -> float:
        """rad/s of a wheel at full command."""
        return self.max_wheel_speed / self.wheel_radius

    @property
    def moment(self) -> float:
        """kg m^2, moment of inertia of a uniform disc of the body's radius and mass."""
        return 0.5 * self.mass * self.radius**2


# Khepera I (SPEC 9): 55 mm body (we use 55 mm), 53 mm between the wheels, 7.5 mm wheels, 80 g.
# Wheel speed: the Khepera's speed unit is 8 mm/s (one encoder pulse of 0.08 mm per 10 ms);
# the robot can reach about 1 m/s, but evolutionary-robotics set-ups with it run the motors
# in the range +-10 units, i.e. +-0.08 m/s, which is what we use.
KHEPERA = DiffDriveSpec(radius=0.0275, axle=0.053, wheel_radius=0.0075, max_wheel_speed=0.08, mass=0.08)
# e-puck (SPEC 9): 71 mm body, 52 mm axle, 20.5 mm wheels, 6.28 rad/s (0.129 m/s), 150 g.
EPUCK = DiffDriveSpec(radius=0.0355, axle=0.052, wheel_radius=0.0205, max_wheel_speed=6.28 * 0.0205, mass=0.15)


def wheel_speeds(commands: np.ndarray, max_wheel_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) commands in [-1, 1] (left, right) -> rim speeds (m/s) of the left and right wheels."""
    commands = np.asarray(commands, dtype=np.float64)
    return commands[:, 0] * max_wheel_speed, commands[:, 1] * max_wheel_speed


def body_twist(v_left: np.ndarray, v_right: np.ndarray, axle: float) -> tuple[np.ndarray, np.ndarray]:
    """Wheel rim speeds (m/s) -> forward speed (m/s) and turn rate (rad/s, > 0 turns left)."""
    return 0.5 * (v_left + v_right), (v_right - v_left) / axle


def body_velocities(heading: np.ndarray, v_left: np.ndarray, v_right: np.ndarray, axle: float) -> np.ndarray:
    """(n, 3) world-frame ``vx, vy, omega`` for robots with the given headings and wheel speeds."""
    v, omega = body_twist(v_left, v_right, axle)
    out = np.empty((len(v), 3))
    out[:, 0] = v * np.cos(heading)
    out[:, 1] = v * np.sin(heading)
    out[:, 2] = omega
    return out


def commanded_velocities(
    heading: np.ndarray, v_left: np.ndarray, v_right: np.ndarray, axle: float, moving: np.ndarray,
    correction: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(command, velocity)``, both (n, 3): :func:`body_velocities` with the rows of robots that
    are not ``moving`` (n,) bool set to 0, and ``command + correction`` (a contact correction to
    write to the bodies). One compiled call (:func:`robo_arena.sim.robot_kernels.diff_drive_velocities`,
    the same floats) where the kernels are on."""
    if compiled.enabled():
        command = np.empty((len(heading), 3))
        velocity = np.empty((len(heading), 3))
        robot_kernels.diff_drive_velocities(heading, v_left, v_right, float(axle), moving, correction, command,
                                            velocity)
        return command, velocity
    command = body_velocities(heading, v_left, v_right, axle)
    command[~moving] = 0.0
    return command, command + correction


def integrate_pose(
    position: np.ndarray, heading: np.ndarray, v_left: np.ndarray, v_right: np.ndarray, axle: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact pose after ``dt`` seconds at constant wheel speeds (arc of a circle, or a line).

    position (n, 2), heading (n,) -> new position (n, 2), new heading (n,) (not wrapped).
    """
    v, omega = body_twist(np.asarray(v_left, float), np.asarray(v_right, float), axle)
    turn = omega * dt
    # Chord length factors: sin(turn)/omega and (1 - cos(turn))/omega, with the straight-line
    # limit v * dt where the turn is tiny (series expansion to avoid 0/0).
    small = np.abs(turn) < 1e-9
    safe = np.where(small, 1.0, omega)
    along = np.where(small, dt * (1.0 - turn**2 / 6.0), np.sin(turn) / safe)
    across = np.where(small, dt * turn / 2.0, (1.0 - np.cos(turn)) / safe)
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    new = np.empty_like(np.asarray(position, float))
    new[:, 0] = position[:, 0] + v * (along * cos_h - across * sin_h)
    new[:, 1] = position[:, 1] + v * (along * sin_h + across * cos_h)
    return new, heading + turn


def normalised_wheel_speeds(commands: np.ndarray) -> np.ndarray:
    """(n, 2) commands in [-1, 1] -> [0, 1] (0 full backward, 1 full forward), as in seed 004 Eq. 5."""
    return 0.5 * (np.asarray(commands, dtype=np.float64) + 1.0)
