"""Sensors of phototaxis_v0, computed for all robots at once (numpy, SI units inside).

Seed 001 2.1: "three distance sensors separated 45 degrees one from another in the frontal
half of the robot and four light sensors. Distance sensor outputs a positive value if there is
an obstacle in its direction and within 15 length units of the robots. Light sensor's output
value is negatively correlated to the angle between the sensor and the source, and also to the
distance between robot and source." The figure with the layout is not in the text; ours:

* **Distance** 0-2: rays from the rim at 45, 0 and -45 degrees (left, front, right; positive =
  left of the heading) against walls, obstacles and the other robots still in the run. The
  reading is ``1 - d / sensor_range`` for a hit at ``d`` metres from the rim (1 at contact),
  and 0 when nothing is within ``sensor_range`` (0.15 m: one length unit read as 1 cm).
  Radial rays, so they are cast from the centre and the radius subtracted.
* **Light** 3-6: at four of the Khepera's ambient-light positions (SPEC 9: on the rim at 68,
  13, -13, -68 degrees, axes at 90, 10, -10, -90 degrees). A sensor reads
  ``max(cos a, 0) / (1 + (d / LIGHT_HALF_DISTANCE)^2)``, ``a`` the angle between its axis and
  the light, ``d`` the sensor-light distance: it falls with the angle (0 from 90 degrees on)
  and with the distance, as the seed says (the same form as predator_prey's lamps). Obstacles
  do not shade the light (the seed's simulator is an idealised one; the light is read as a
  lamp above the obstacles); a light straight behind the robot is seen by none of the four,
  as the seed's robot "lost the light source ... because the robot light-sensors did not
  receive these stimuli".
"""

from __future__ import annotations

import numpy as np

from robo_arena.sim.raycast import ray_circle_distance

N_DISTANCE = 3
N_LIGHT = 4
DISTANCE_ANGLES = np.deg2rad([45.0, 0.0, -45.0])  # left, front, right
LIGHT_POSITION_ANGLES = np.deg2rad([68.0, 13.0, -13.0, -68.0])  # Khepera sensors 0, 2, 3, 5
LIGHT_DIRECTIONS = np.deg2rad([90.0, 10.0, -10.0, -90.0])
LIGHT_HALF_DISTANCE = 0.25  # m, the light straight ahead at this distance reads 0.5


def distance_readings(position: np.ndarray, heading: np.ndarray, present: np.ndarray, radius: float,
                      layout, sensor_range: float) -> np.ndarray:
    """(n, 3) readings in [0, 1]; ``present`` (n,) marks the robots others can see."""
    n = len(position)
    angles = heading[:, None] + DISTANCE_ANGLES
    directions = np.empty((n, N_DISTANCE, 2))
    np.cos(angles, out=directions[..., 0])
    np.sin(angles, out=directions[..., 1])
    distance = ray_box_distance(position, directions, layout)  # (n, 3) from the centres
    others = np.flatnonzero(present) if n > 1 else ()
    if len(others) > 1:
        to_robot = ray_circle_distance(np.repeat(position, N_DISTANCE, axis=0), directions.reshape(-1, 2),
                                       position[others], radius)
        owner = np.repeat(np.arange(n), N_DISTANCE)
        to_robot[owner[:, None] == others[None, :]] = np.inf  # a robot does not see itself
        distance = np.minimum(distance, to_robot.min(axis=1).reshape(n, N_DISTANCE))
    return np.minimum(np.maximum(1.0 - (distance - radius) / sensor_range, 0.0), 1.0)


def ray_box_distance(origins: np.ndarray, directions: np.ndarray, layout) -> np.ndarray:
    """(n, A) distance along unit rays ``directions`` (n, A, 2) from ``origins`` (n, 2) inside
    the arena to the first wall or obstacle.

    The walls and obstacles are axis-aligned rectangles, so this is the slab test (one
    entry and one exit distance per rectangle and axis) in about 20 numpy calls; it gives
    what :func:`robo_arena.sim.raycast.cast_fans` gives on ``layout.segments()`` (a test checks
    it), at a third of the cost. Rays that run exactly along an obstacle's edge line count as
    missing it.
    """
    lo, hi = layout.slabs()  # (1 + k, 2): the arena first, then the obstacles
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / directions[:, :, None, :]  # (n, A, 1, 2)
        t_lo = (lo - origins[:, None, :])[:, None] * inverse  # (n, A, 1 + k, 2)
        t_hi = (hi - origins[:, None, :])[:, None] * inverse
    near, far = np.minimum(t_lo, t_hi), np.maximum(t_lo, t_hi)
    enter = np.maximum(near[..., 0], near[..., 1])  # (n, A, 1 + k)
    leave = np.minimum(far[..., 0], far[..., 1])
    wall = leave[:, :, 0]  # the origin is inside the arena: the ray leaves it at a wall
    if lo.shape[0] == 1:
        return wall
    enter = enter[:, :, 1:]
    enter = np.where((enter <= leave[:, :, 1:]) & (enter >= 0.0), enter, np.inf)
    return np.minimum(wall, enter.min(axis=2))


def light_readings(position: np.ndarray, heading: np.ndarray, light: np.ndarray, radius: float) -> np.ndarray:
    """(n, 4) readings in [0, 1] of the light at ``light`` (2,).

    Complex arithmetic: a robot's heading is the unit ``z``, a sensor sits at
    ``centre + radius z e^(i position angle)`` and looks along ``z e^(i direction)``."""
    z = np.exp(1j * heading)[:, None]
    offset = complex(light[0], light[1]) - (position[:, 0] + 1j * position[:, 1])[:, None] - radius * z * SENSOR_OFFSETS
    d = np.abs(offset)
    cosine = (offset * (z.conjugate() * LOOK_BACK)).real / np.maximum(d, 1e-12)
    return np.maximum(cosine, 0.0) / (1.0 + (d * (1.0 / LIGHT_HALF_DISTANCE)) ** 2)


SENSOR_OFFSETS = np.exp(1j * LIGHT_POSITION_ANGLES)  # sensor positions on the unit rim, robot frame
LOOK_BACK = np.exp(-1j * LIGHT_DIRECTIONS)  # rotates a world offset into each sensor's axis frame
