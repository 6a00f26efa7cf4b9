"""Round robots in a walled rectangle with square boxes: the parts predator_prey_v0, rover_v0 and
phototaxis_v0 share.

* :func:`build_robot_space` builds the pymunk space of predator_prey_v0 and rover_v0: four wall
  segments just outside the ``width`` x ``height`` floor, every box as a static polygon, one round
  dynamic body per robot, a :class:`~robo_arena.sim.world.ContactLog` of robot-wall and
  robot-robot contacts and the robots' body states
  (:func:`~robo_arena.sim.fast_states.fast_body_states`). The shapes are added in that order, so
  a space built from the same arguments is the same solver state every time.
* :func:`rectangle_clearance` is the distance from points to the nearest wall or box surface,
  which all three environments use to check start poses (phototaxis_v0 also for its layouts).
* :func:`check_starts_apart` rejects ``options['start']`` poses that put two robots closer than
  a robot diameter.
* :func:`square_corners` turns a box row ``xmin, ymin, xmax, ymax`` into its four corners.

Boxes are rows ``xmin, ymin, xmax, ymax`` (metres), the floor's lower-left inner corner is the
origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk

from robo_arena.sim.drive import DiffDriveSpec
from robo_arena.sim.fast_states import FastBodyStates, fast_body_states
from robo_arena.sim.world import ROBOT, WALL, BodyStates, ContactLog, add_static_segments, make_space

ROBOT_FILTER = pymunk.ShapeFilter(categories=ROBOT, mask=WALL | ROBOT)  # robots hit walls, boxes and robots
NO_COLLISION = pymunk.ShapeFilter(categories=0, mask=0)  # a parked robot: collides with nothing
FRICTION = 0.2  # of the walls, boxes and robot bodies


@dataclass
class RobotSpace:
    """A space built by :func:`build_robot_space`; ``bodies[i]`` / ``shapes[i]`` are robot i's and
    ``body_index`` maps a body back to i."""

    space: pymunk.Space
    bodies: list[pymunk.Body]
    shapes: list[pymunk.Circle]
    body_index: dict[pymunk.Body, int]
    contacts: ContactLog
    states: FastBodyStates | BodyStates


def build_robot_space(
    width: float,
    height: float,
    box_corners: np.ndarray,
    poses: np.ndarray,
    spec: DiffDriveSpec,
    wall_radius: float,
    collision_slop: float,
) -> RobotSpace:
    """The walled floor with boxes (k, 4, 2 counter-clockwise corners) and one round body of
    ``spec`` (radius, mass, moment) at each of the (n, 3) ``poses`` ``x, y, heading``.

    The walls are segments of radius ``wall_radius`` whose inner faces are the floor's edges.
    """
    space = make_space(collision_slop=collision_slop)
    r = wall_radius
    corners = np.array([[-r, -r], [width + r, -r], [width + r, height + r], [-r, height + r]])
    add_static_segments(space, corners, np.roll(corners, -1, axis=0), r, category=WALL, friction=FRICTION)
    for box in box_corners:
        shape = pymunk.Poly(space.static_body, [tuple(map(float, c)) for c in box])
        shape.friction = FRICTION
        shape.collision_type = WALL
        shape.filter = pymunk.ShapeFilter(categories=WALL)
        space.add(shape)
    bodies: list[pymunk.Body] = []
    shapes: list[pymunk.Circle] = []
    for x, y, heading in poses:
        body = pymunk.Body(spec.mass, spec.moment)
        body.position = (float(x), float(y))
        body.angle = float(heading)
        shape = pymunk.Circle(body, spec.radius)
        shape.friction = FRICTION
        shape.collision_type = ROBOT
        shape.filter = ROBOT_FILTER
        space.add(body, shape)
        bodies.append(body)
        shapes.append(shape)
    body_index = {body: i for i, body in enumerate(bodies)}
    contacts = ContactLog(space, [(ROBOT, WALL), (ROBOT, ROBOT)])
    return RobotSpace(space, bodies, shapes, body_index, contacts, fast_body_states([space], [len(bodies)]))


def rectangle_clearance(points: np.ndarray, width: float, height: float, boxes: np.ndarray) -> np.ndarray:
    """(K,) metres from each point to the nearest wall or box surface (< 0 inside a box) of a
    ``width`` x ``height`` floor with (k, 4) ``boxes``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    x, y = p[:, 0], p[:, 1]
    wall = np.minimum(np.minimum(x, width - x), np.minimum(y, height - y))
    if len(boxes) == 0:
        return wall
    b = boxes
    dx = np.maximum(b[None, :, 0] - x[:, None], x[:, None] - b[None, :, 2])  # (K, k)
    dy = np.maximum(b[None, :, 1] - y[:, None], y[:, None] - b[None, :, 3])
    outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
    inside = np.minimum(np.maximum(dx, dy), 0.0)
    return np.minimum(wall, (outside + inside).min(axis=1))


def check_starts_apart(pose: np.ndarray, names: list[str], radius: float) -> None:
    """ValueError naming the closest two robots if two of the (n, 3) start ``pose`` rows
    (``options['start']``) are closer than a robot diameter."""
    d = pose[:, None, :2] - pose[None, :, :2]
    gap = np.hypot(d[..., 0], d[..., 1]) + np.eye(len(pose)) * 1e9
    i, j = np.unravel_index(np.argmin(gap), gap.shape)
    if gap[i, j] < 2 * radius:
        raise ValueError(f"options['start'] puts {names[i]} and {names[j]} closer than a robot "
                         f"diameter ({2 * radius} m)")


def square_corners(xmin: float, ymin: float, xmax: float, ymax: float) -> np.ndarray:
    """(4, 2) corners of a box, counter-clockwise from the lower left."""
    return np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=np.float64)
