"""TORCS's damage rules, for race_v0's ``damage_model="torcs"``.

TORCS's simuv2 (``collide.cpp``, revision 1.32) charges damage from the speed of approach
only, in whole points, every simulation step:

* a track barrier (``SimCarCollideXYScene``): each car corner beyond the barrier, while that
  corner moves into it, costs ``int(kDammage * |0.5 * d**2| * skill)`` with
  ``d = (v . n)**2 / max(1, |v|)``, ``v`` the velocity of the car's centre of gravity and ``n``
  the barrier's normal (:func:`barrier_damage`; ours: the normal of the wall segment touched,
  :func:`wall_normal`);
* another car (``SimCarCollideResponse``): while the two contact points approach, each car
  costs ``int(0.1 * |j| * f * skill)`` with ``j = (1 + e) (v_rel . n) / (1/m_a + 1/m_b +
  rpn_a**2 / I_a + rpn_b**2 / I_b)``, ``rpn`` the contact point's lever ``r . n`` as TORCS
  writes it (:func:`car_collision_impulse`) and ``f`` 1.5 when the point lies within 60° of
  the car's nose, else 1 (:func:`front_factor`, :func:`car_damage`).

So a slow push costs nothing (the barrier term is quartic in the normal speed and truncated),
one hard hit costs hundreds, and riding a wall costs speed, not damage. TORCS's constants:
``kDammage`` = 10 (the track loader's default surface damage), ``skill`` = 1.0 (``simDammageFactor`` of a pro driver), ``CAR_DAMMAGE``
= 0.1; TORCS's e = 1 is replaced by the restitution of our collision (:func:`car_collision_impulse`).

:func:`torcs_damage` applies the rules to the contacts of one physics sub-step of
:class:`~robo_arena.envs.race.simulation.RaceSimulation`, from the velocities the simulation set
before that sub-step (pymunk's pre-solve velocities) and the geometry of each arbiter (its
normal and contact points, :class:`~robo_arena.sim.world.Contact` with ``geometry=True``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import pymunk

from robo_arena.sim.world import Contact

BARRIER_DAMAGE = 10.0  # TORCS kDammage of a barrier surface (the track loader's default)
SKILL_FACTOR = 1.0  # TORCS simDammageFactor of a pro driver
CAR_DAMAGE = 0.1  # TORCS CAR_DAMMAGE: points per N s of a car-car impulse
FRONT_FACTOR = 1.5  # TORCS damFactor of a hit within FRONT_HALF_ANGLE of the car's nose
FRONT_HALF_ANGLE = math.pi / 3.0

Vector = Sequence[float]


def barrier_damage(velocity: Vector, normal: Vector, k_damage: float = BARRIER_DAMAGE,
                   skill: float = SKILL_FACTOR) -> int:
    """Points one car corner that moves into a barrier costs in one step (TORCS's rule):
    ``int(k_damage * |0.5 * d**2| * skill)``, ``d = (v . n)**2 / max(1, |v|)``.

    ``velocity`` is the car's centre-of-gravity velocity (m/s), ``normal`` the barrier's unit
    normal (either sign: ``d`` is even in it). Whether the corner moves into the barrier is
    the caller's test (:func:`moves_into`).
    """
    normal_speed = velocity[0] * normal[0] + velocity[1] * normal[1]
    speed = max(1.0, math.hypot(velocity[0], velocity[1]))
    dmg_dot = normal_speed * (normal_speed / speed)  # GCgnormvel * cosa
    return int(k_damage * abs(0.5 * dmg_dot * dmg_dot) * skill)


def point_velocity(velocity: Vector, omega: float, r: Vector) -> tuple[float, float]:
    """Velocity of the body point at ``r`` from the centre of gravity (world axes):
    ``v + omega x r``."""
    return velocity[0] - omega * r[1], velocity[1] + omega * r[0]


def moves_into(point_speed: Vector, normal: Vector) -> bool:
    """Whether a point with this velocity moves along ``normal`` (towards what the normal
    points at): ``v . n > 0``."""
    return point_speed[0] * normal[0] + point_speed[1] * normal[1] > 0.0


def car_collision_impulse(closing_speed: float, rpn_a: float, rpn_b: float, inv_mass_a: float,
                          inv_mass_b: float, inv_moment_a: float, inv_moment_b: float,
                          restitution: float) -> float:
    """TORCS's car-car impulse magnitude (N s): ``(1 + e) v / (1/m_a + 1/m_b + rpn_a**2 / I_a
    + rpn_b**2 / I_b)``.

    ``closing_speed`` is the approach speed of the two contact points along the normal (m/s),
    ``rpn_a`` / ``rpn_b`` the levers ``r . n`` of the contact points from each car's centre of
    gravity (TORCS takes the dot product where a rigid-body impulse has the cross product),
    ``restitution`` the ``e`` (TORCS: 1).
    """
    return (1.0 + restitution) * abs(closing_speed) / (
        inv_mass_a + inv_mass_b + rpn_a * rpn_a * inv_moment_a + rpn_b * rpn_b * inv_moment_b)


def front_factor(r_local: Vector) -> float:
    """TORCS's ``damFactor``: 1.5 when the contact point (car frame, x forward) lies within
    ±60° of the nose (``|atan2(y, x)| < pi / 3``), else 1."""
    return FRONT_FACTOR if abs(math.atan2(r_local[1], r_local[0])) < FRONT_HALF_ANGLE else 1.0


def car_damage(impulse: float, r_local: Vector, skill: float = SKILL_FACTOR) -> int:
    """Points one car costs from a car-car impulse at its contact point ``r_local`` (car
    frame): ``int(0.1 * |j| * front_factor * skill)``."""
    return int(CAR_DAMAGE * abs(impulse) * front_factor(r_local) * skill)


def wall_normal(segment: pymunk.Segment, car_position: Vector) -> tuple[float, float]:
    """The unit normal of a wall segment (world axes), pointing from the car's side of it
    into the wall.

    TORCS's barrier has one normal per side of the track; ours is a chain of segments whose
    arbiter normal turns along the wall where a car's corner passes the end of a segment, so
    a car sliding along the wall would be charged as if it hit the segment's end head-on.
    """
    normal = segment.normal.rotated(segment.body.angle)
    start = segment.body.local_to_world(segment.a)
    if normal.x * (start.x - car_position[0]) + normal.y * (start.y - car_position[1]) < 0.0:
        return -normal.x, -normal.y
    return normal.x, normal.y


def _to_car_frame(r: Vector, angle: float) -> tuple[float, float]:
    cos, sin = math.cos(angle), math.sin(angle)
    return cos * r[0] + sin * r[1], -sin * r[0] + cos * r[1]


def _corner(r_local: Vector) -> tuple[bool, bool]:
    """Which corner of the car (front/back, left/right) a point of its body is nearest to."""
    return r_local[0] >= 0.0, r_local[1] >= 0.0


def torcs_damage(contacts: Iterable[Contact], body_index: Mapping[pymunk.Body, int],
                 bodies: Sequence[pymunk.Body], velocities: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Damage (n,) the contacts of one physics sub-step add to each racing car, by TORCS's rules.

    ``contacts`` come from a :class:`~robo_arena.sim.world.ContactLog` with ``geometry=True``;
    ``velocities`` (n, 3) holds each car's ``vx, vy, omega`` as set before the sub-step (the
    velocities of approach: pymunk's post-solve velocities already have the hit taken out);
    the bodies' positions and angles are those at which pymunk found the contacts.

    A car-wall arbiter's contact points stand for the car's corners beyond the barrier: each
    corner that moves into the wall (along the segment's :func:`wall_normal`) costs
    :func:`barrier_damage`, once per sub-step (a corner touching two wall segments at once is
    charged the larger). A car-car arbiter costs each car
    :func:`car_damage` once per sub-step, at the centre of its contact points, while they approach.
    """
    damage = np.zeros(len(alive))
    corner_hits: dict[tuple[int, tuple[bool, bool]], int] = {}
    for contact in contacts:
        index_a, index_b = body_index.get(contact.body_a), body_index.get(contact.body_b)
        if index_a is not None and index_b is not None:
            _car_car(contact, index_a, index_b, bodies, velocities, alive, damage)
            continue
        car, side = (index_a, 0) if index_a is not None else (index_b, 1)
        if car is None or not alive[car]:
            continue
        body = bodies[car]
        position, angle = body.position, body.angle
        velocity, omega = velocities[car, :2], float(velocities[car, 2])
        wall = contact.shapes[1 - side]
        if isinstance(wall, pymunk.Segment):
            normal = wall_normal(wall, (position.x, position.y))
        else:  # the arbiter's normal, from shape a to shape b, turned towards the wall
            sign = 1.0 if side == 0 else -1.0
            normal = (sign * contact.normal[0], sign * contact.normal[1])
        for pair in contact.points:
            point = pair[side]
            r = (point[0] - position.x, point[1] - position.y)
            if not moves_into(point_velocity(velocity, omega, r), normal):
                continue
            key = (car, _corner(_to_car_frame(r, angle)))
            corner_hits[key] = max(corner_hits.get(key, 0), barrier_damage(velocity, normal))
    for (car, _), points in corner_hits.items():
        damage[car] += points
    return damage


def _car_car(contact: Contact, index_a: int, index_b: int, bodies: Sequence[pymunk.Body],
             velocities: np.ndarray, alive: np.ndarray, damage: np.ndarray) -> None:
    if not contact.points:
        return
    normal = contact.normal  # from car a towards car b
    count = len(contact.points)
    levers, point_speeds = [], []
    for index, side in ((index_a, 0), (index_b, 1)):
        body = bodies[index]
        centre = (sum(pair[side][0] for pair in contact.points) / count,
                  sum(pair[side][1] for pair in contact.points) / count)
        r = (centre[0] - body.position.x, centre[1] - body.position.y)
        levers.append(r)
        point_speeds.append(point_velocity(velocities[index, :2], float(velocities[index, 2]), r))
    relative = (point_speeds[0][0] - point_speeds[1][0], point_speeds[0][1] - point_speeds[1][1])
    if not moves_into(relative, normal):  # moving apart (or sliding): no damage
        return
    closing = relative[0] * normal[0] + relative[1] * normal[1]
    body_a, body_b = bodies[index_a], bodies[index_b]
    rpn = [r[0] * normal[0] + r[1] * normal[1] for r in levers]
    impulse = car_collision_impulse(closing, rpn[0], rpn[1], 1.0 / body_a.mass, 1.0 / body_b.mass,
                                    1.0 / body_a.moment, 1.0 / body_b.moment, contact.restitution)
    for index, body, r in ((index_a, body_a, levers[0]), (index_b, body_b, levers[1])):
        if alive[index]:
            damage[index] += car_damage(impulse, _to_car_frame(r, body.angle))
