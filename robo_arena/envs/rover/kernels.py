"""Compiled (numba) kernels of the rover step: the sensors and the per-step book-keeping.

:func:`sense_kernel` gives what :meth:`RoverSimulation._sense
<robo_arena.envs.rover.simulation.RoverSimulation._sense>` gives with numpy (the proximity rays
of :class:`~robo_arena.envs.rover.sensors.ProximityRays`, the ground points of
:func:`~robo_arena.envs.rover.sensors.ground_points` and the line query of
:meth:`~robo_arena.envs.rover.arena.Floor.query`, the light of
:func:`~robo_arena.envs.rover.sensors.light_reading`); :func:`account_kernel` repeats the
book-keeping of a control step after the physics (time on the line, route, closest approaches,
seed 002 Eq. 1-3, the zone, the potential and the reward). Each repeats its numpy reference
operation by operation, in numpy's order (numpy sums fewer than eight numbers from left to
right and more with eight partial sums, :func:`numpy_sum`), so both give the same floats;
``tests/test_rover_kernels.py`` checks them against each other on thousands of random poses.
The simulation picks one with :func:`robo_arena.sim.compiled.enabled`.
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.envs.rover import sensors
from robo_arena.envs.rover.arena import EDGE_BLUR, LINE_WIDTH, ROUTE_CORRIDOR
from robo_arena.sim.robot_kernels import numpy_maximum, numpy_minimum, ray_circle_hit
from robo_arena.sim.compiled import njit

N_PROXIMITY = sensors.N_PROXIMITY
N_GROUND = sensors.N_GROUND
N_CONE = len(sensors.PROXIMITY_CONE)
PROXIMITY_RANGE = sensors.PROXIMITY_RANGE
GROUND_FORWARD = sensors.GROUND_FORWARD
HALF_LINE = 0.5 * LINE_WIDTH
INV_BLUR = 1.0 / EDGE_BLUR
CORRIDOR2 = ROUTE_CORRIDOR**2
LIGHT2 = sensors.LIGHT_HALF_DISTANCE**2
THIRD = 1.0 / N_GROUND


class RoverGeometry:
    """The static arrays the kernels read, packed into few arrays (each argument of a kernel
    call costs a type check): built once per simulation from its
    :class:`~robo_arena.envs.rover.arena.Floor` and
    :class:`~robo_arena.envs.rover.sensors.ProximityRays`.

    * ``rays`` (4, 24): each ray's start on the rim (x, y) and direction (x, y), robot frame;
    * ``slabs`` (8, 1 + k): column 0 the floor, then the boxes; rows 0-3 their ``xmin, ymin,
      xmax, ymax``, rows 4-7 the same moved by the sensors' reach (inwards for the floor,
      outwards for the boxes), beyond which no sensor reads anything;
    * ``table`` (2, 5): the proximity response's distances and readings;
    * ``segments`` (6, M): the line segments' start (x, y), direction (x, y), inverse squared
      length and length; ``route_s[name]`` (M,): arclength of each segment's start along that
      route (0 off it), ``bounds[name]`` (6,): the segment ranges of branch A, branch B and route
      ``name``;
    * ``points`` (2 + m, 2): the beacon, the zone's centre and the m objects of Eq. 3;
    * ``scalars``: the rovers' radius and the squared distance under which another rover is in
      reach.
    """

    def __init__(self, floor, rays, objects: np.ndarray):
        self.rays = np.ascontiguousarray(np.vstack([rays.rim_points, rays.ray_directions]))
        near_lo = np.column_stack([rays.inner_lo, rays.box_lo])
        near_hi = np.column_stack([rays.inner_hi, rays.box_hi])
        self.slabs = np.ascontiguousarray(np.vstack([rays.lo, rays.hi, near_lo, near_hi]))
        self.table = np.ascontiguousarray(np.vstack([sensors.PROXIMITY_TABLE_DISTANCE, rays.response_table]))
        self.lateral = sensors.GROUND_LATERAL.copy()
        self.segments = np.ascontiguousarray(np.stack([floor.ax, floor.ay, floor.ex, floor.ey, floor.inv_l2,
                                                       floor.seg_length]))
        self.route_s, self.bounds = {}, {}
        for name, part in floor.slices.items():
            along = np.zeros(self.segments.shape[1])
            along[part] = floor.seg_start_s[name]
            self.route_s[name] = along
            self.bounds[name] = np.array([*_bounds(floor.branch_slices["A"]), *_bounds(floor.branch_slices["B"]),
                                          *_bounds(part)], dtype=np.int64)
        self.points = np.ascontiguousarray(np.vstack([floor.beacon, floor.goal, objects]), dtype=np.float64)
        self.radius = float(rays.radius)
        self.robot_reach2 = (rays.reach + rays.radius) ** 2


def _bounds(part: slice) -> tuple[int, int]:
    return int(part.start), int(part.stop)


# ------------------------------------------------------------------ numpy's own arithmetic
@njit
def numpy_sum(values):
    """``values.sum()`` of a 1-d float64 array as numpy rounds it: left to right below eight
    numbers, eight partial sums (pairwise) from eight on (numpy's ``pairwise_sum`` for fewer than
    128 numbers)."""
    n = values.shape[0]
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[i]
        return total
    r = values[:8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += values[i + j]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        total += values[i]
        i += 1
    return total


@njit
def _fmin(a, b):
    """``np.fmin``: the smaller, ignoring a NaN."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


@njit
def _fmax(a, b):
    """``np.fmax``: the larger, ignoring a NaN."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


@njit
def numpy_interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for one ``x`` (``xp`` increasing), in numpy's arithmetic."""
    if x != x:
        return x
    last = xp.shape[0] - 1
    if x > xp[last]:
        return fp[last]
    if x < xp[0]:
        return fp[0]
    j = 0
    while j < last and xp[j + 1] <= x:
        j += 1
    if j == last or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if value != value:
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if value != value and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


# ------------------------------------------------------------------------------- sensors
@njit
def _anything_near(position, sensed, slabs, robot_reach2):
    """``ProximityRays._anything_near``."""
    n = position.shape[0]
    for i in range(n):
        if (position[i, 0] < slabs[4, 0] or position[i, 1] < slabs[5, 0] or position[i, 0] > slabs[6, 0]
                or position[i, 1] > slabs[7, 0]):
            return True
    for i in range(n):
        x, y = position[i, 0], position[i, 1]
        for b in range(1, slabs.shape[1]):
            if x > slabs[4, b] and x < slabs[6, b] and y > slabs[5, b] and y < slabs[7, b]:
                return True
    if n > 1:
        for i in range(n):
            for j in range(n):
                if sensed[j] and j != i:
                    dx = position[i, 0] - position[j, 0]
                    dy = position[i, 1] - position[j, 1]
                    if dx * dx + dy * dy < robot_reach2:
                        return True
    return False


@njit
def _cast_in_boxes(ox, oy, dx, dy, slabs, max_range):
    """``sensors.cast_in_boxes`` for one ray (``slabs`` rows 0-3)."""
    ix = 1.0 / dx if dx != 0.0 else math.copysign(np.inf, dx)
    iy = 1.0 / dy if dy != 0.0 else math.copysign(np.inf, dy)
    nearest_box = max_range
    wall = 0.0
    for b in range(slabs.shape[1]):
        tx1 = (slabs[0, b] - ox) * ix
        tx2 = (slabs[2, b] - ox) * ix
        ty1 = (slabs[1, b] - oy) * iy
        ty2 = (slabs[3, b] - oy) * iy
        near = _fmax(_fmin(tx1, tx2), _fmin(ty1, ty2))
        far = _fmin(_fmax(tx1, tx2), _fmax(ty1, ty2))
        if b == 0:
            wall = far
            continue
        near_box = numpy_maximum(near, 0.0)
        to_box = near_box if far >= near_box else np.inf
        nearest_box = numpy_minimum(nearest_box, to_box)
    return numpy_minimum(numpy_minimum(wall, nearest_box), max_range)


@njit
def proximity_kernel(position, heading, sensed, rays, slabs, table, radius, robot_reach2, out):
    """``ProximityRays.read``: writes the (n, 8) readings into ``out``."""
    n = position.shape[0]
    out[:, :] = 0.0
    if not _anything_near(position, sensed, slabs, robot_reach2):
        return
    any_sensed = False
    for j in range(n):
        any_sensed = any_sensed or sensed[j]
    others = n > 1 and any_sensed
    r2 = radius * radius
    for i in range(n):
        c = math.cos(heading[i])
        s = math.sin(heading[i])
        px, py = position[i, 0], position[i, 1]
        for k in range(N_PROXIMITY):
            nearest = 0.0
            for m in range(N_CONE):
                q = k * N_CONE + m
                rx, ry, ux, uy = rays[0, q], rays[1, q], rays[2, q], rays[3, q]
                ox = px + c * rx - s * ry
                oy = py + s * rx + c * ry
                dx = c * ux - s * uy
                dy = s * ux + c * uy
                distance = _cast_in_boxes(ox, oy, dx, dy, slabs, PROXIMITY_RANGE)
                if others:
                    to_robot = np.inf
                    first = True
                    for j in range(n):
                        if not sensed[j]:
                            continue
                        # a robot does not see itself
                        t = np.inf if j == i else ray_circle_hit(ox, oy, dx, dy, position[j, 0], position[j, 1], r2)
                        to_robot = t if first else numpy_minimum(to_robot, t)
                        first = False
                    distance = numpy_minimum(distance, to_robot)
                nearest = distance if m == 0 else numpy_minimum(nearest, distance)
            reading = numpy_interp(nearest, table[0], table[1])
            out[i, k] = reading if nearest < PROXIMITY_RANGE else 0.0


@njit
def _segment_distance(px, py, segments, j):
    """Squared distance from (px, py) to line segment ``j`` and the position along it (``Floor._distances``)."""
    wx = px - segments[0, j]
    wy = py - segments[1, j]
    along = (wx * segments[2, j] + wy * segments[3, j]) * segments[4, j]
    along = numpy_minimum(numpy_maximum(along, 0.0), 1.0)
    wx -= along * segments[2, j]
    wy -= along * segments[3, j]
    return wx * wx + wy * wy, along


@njit
def line_kernel(position, heading, segments, lateral, route_s, bounds, ground, branch, progress):
    """Ground-sensor reflectance (n, 3) into ``ground``, and each centre's branch (n,) and
    metres along the route (``Floor.query`` of ``ground_points``)."""
    n = position.shape[0]
    m = segments.shape[1]
    for i in range(n):
        c = math.cos(heading[i])
        s = math.sin(heading[i])
        px, py = position[i, 0], position[i, 1]
        for k in range(N_GROUND):
            gx = px + GROUND_FORWARD * c - lateral[k] * s
            gy = py + GROUND_FORWARD * s + lateral[k] * c
            best = np.inf
            for j in range(m):
                d2, _ = _segment_distance(gx, gy, segments, j)
                best = d2 if j == 0 else numpy_minimum(best, d2)
            value = (math.sqrt(best) - HALF_LINE) * INV_BLUR + 0.5
            ground[i, k] = numpy_minimum(numpy_maximum(value, 0.0), 1.0)
        near_a = np.inf
        near_b = np.inf
        best = np.inf
        best_j = -1
        best_along = 0.0
        for j in range(m):
            d2, along = _segment_distance(px, py, segments, j)
            if bounds[0] <= j < bounds[1]:
                near_a = d2 if j == bounds[0] else numpy_minimum(near_a, d2)
            if bounds[2] <= j < bounds[3]:
                near_b = d2 if j == bounds[2] else numpy_minimum(near_b, d2)
            if bounds[4] <= j < bounds[5] and (best_j < 0 or d2 < best):
                best, best_j, best_along = d2, j, along
        branch[i] = 2 if near_b <= CORRIDOR2 else (1 if near_a <= CORRIDOR2 else 0)
        progress[i] = route_s[best_j] + best_along * segments[5, best_j]


@njit
def light_kernel(position, beacon, lit, out):
    """``sensors.light_reading`` into ``out`` (n,)."""
    for i in range(position.shape[0]):
        if not lit:
            out[i] = 0.0
            continue
        dx = position[i, 0] - beacon[0]
        dy = position[i, 1] - beacon[1]
        out[i] = 1.0 / (1.0 + (dx * dx + dy * dy) / LIGHT2)


@njit
def sense_kernel(position, heading, sensed, lit, rays, slabs, table, radius, robot_reach2, segments, lateral,
                 route_s, bounds, points, proximity, ground, branch, progress, light):
    """Every sensor of every rover into the output arrays (``RoverSimulation._sense``)."""
    proximity_kernel(position, heading, sensed, rays, slabs, table, radius, robot_reach2, proximity)
    line_kernel(position, heading, segments, lateral, route_s, bounds, ground, branch, progress)
    light_kernel(position, points[0], lit, light)


@njit
def observe_kernel(ground, proximity, columns, light, out):
    """The (n, 3 + len(columns) + 1) float32 observation (``RoverSimulation.observe``)."""
    for i in range(ground.shape[0]):
        for k in range(N_GROUND):
            out[i, k] = ground[i, k]
        for k in range(columns.shape[0]):
            out[i, N_GROUND + k] = proximity[i, columns[k]]
        out[i, N_GROUND + columns.shape[0]] = light[i]


@njit
def drive_kernel(commands, alive, max_wheel_speed, axle, clipped, speed, turn):
    """Wheel commands clipped to [-1, 1] (0 for parked rovers) into ``clipped``, and each body's
    forward speed and turn rate (``drive.wheel_speeds`` then ``drive.body_twist``)."""
    for i in range(commands.shape[0]):
        for k in range(2):
            clipped[i, k] = numpy_minimum(numpy_maximum(commands[i, k], -1.0), 1.0) if alive[i] else 0.0
        v_left = clipped[i, 0] * max_wheel_speed
        v_right = clipped[i, 1] * max_wheel_speed
        speed[i] = 0.5 * (v_left + v_right)
        turn[i] = (v_right - v_left) / axle


# --------------------------------------------------------------------------- book-keeping
@njit
def account_kernel(alive_before, alive, reached, commands, proximity, ground, branch, progress, position, points,
                   object_min, object_start, elapsed, time_on_line, phi_sum, phi_steps, route_before,
                   potential_before, new_collisions, dt, on_line, correct, route_length, goal_radius, goal_bonus,
                   penalty_weight, fitness_reward, truncated, collision_penalty, route, potential, fitness, reward,
                   reached_now):
    """The book-keeping of ``RoverSimulation.step`` after the sensors, for every rover.

    Updates ``elapsed``, ``time_on_line``, ``object_min``, ``phi_sum``, ``phi_steps``, ``alive``
    and ``reached`` in place (a rover that entered the zone is marked parked: its body is the
    caller's) and writes the new ``route``, ``potential``, ``fitness``, ``reward`` and
    ``reached_now`` (n,); returns how many rovers reached the zone. ``points`` rows: the beacon,
    the zone's centre, the objects of Eq. 3."""
    n = position.shape[0]
    m = points.shape[0] - 2
    ratios = np.empty(m)
    arrivals = 0
    for i in range(n):
        live = alive_before[i]
        px, py = position[i, 0], position[i, 1]
        elapsed[i] += dt * (1.0 if live else 0.0)
        time_on_line[i] += dt * (1.0 if (live and ground[i, 1] < on_line) else 0.0)
        # The first branch entered is the route taken.
        route[i] = branch[i] if (live and route_before[i] == 0 and branch[i] > 0) else route_before[i]
        for k in range(m):
            object_min[i, k] = numpy_minimum(object_min[i, k], math.hypot(px - points[2 + k, 0], py - points[2 + k, 1]))
        # seed 002 Eq. 1-2 (RoverSimulation._accumulate_phi)
        left, right = commands[i, 0], commands[i, 1]
        forward = 0.5 * (left + right)
        turning = 0.5 * abs(left - right)
        front_right = numpy_maximum(numpy_maximum(proximity[i, 0], proximity[i, 1]), proximity[i, 2])
        front_left = numpy_maximum(numpy_maximum(proximity[i, 5], proximity[i, 6]), proximity[i, 7])
        nearest = numpy_maximum(front_right, front_left)
        rho = 1.0 - (ground[i, 0] + ground[i, 1] + ground[i, 2]) * THIRD
        phi_sum[i] += forward * (1.0 - math.sqrt(turning)) * (1.0 - nearest) * rho
        phi_steps[i] += 1 if live else 0
        arrived = live and math.hypot(px - points[1, 0], py - points[1, 1]) <= goal_radius
        reached_now[i] = arrived
        if arrived:
            alive[i] = False
            reached[i] = True
            arrivals += 1
    for i in range(n):
        fraction = progress[i] / route_length
        wrong = route[i] > 0 and route[i] != correct
        potential[i] = potential_before[i] if wrong else fraction
        gain = potential[i] - potential_before[i] if alive_before[i] else 0.0
        mean = phi_sum[i] / max(phi_steps[i], 1)
        bonus = 1.0 + goal_bonus if (reached[i] and route[i] == correct) else 1.0
        for k in range(m):
            ratios[k] = object_min[i, k] / object_start[i, k]
        ratio = numpy_sum(ratios) / m
        fitness[i] = mean * bonus - penalty_weight * abs(mean) * ratio
        if fitness_reward:
            reward[i] = fitness[i] if (reached_now[i] or (alive_before[i] and truncated)) else 0.0
        else:
            success_now = reached_now[i] and route[i] == correct
            reward[i] = gain + 1.0 * (1.0 if success_now else 0.0) - collision_penalty * new_collisions[i]
    return arrivals


@njit
def step_kernel(position, heading, lit, rays, slabs, table, radius, robot_reach2, segments, lateral, route_s, bounds,
                points, proximity, ground, branch, progress, light, alive_before, alive, reached, commands,
                object_min, object_start, elapsed, time_on_line, phi_sum, phi_steps, route_before, potential_before,
                new_collisions, dt, on_line, correct, route_length, goal_radius, goal_bonus, penalty_weight,
                fitness_reward, truncated, collision_penalty, route, potential, fitness, reward, reached_now):
    """:func:`sense_kernel` (the rovers still running at the step's start are sensed) then
    :func:`account_kernel`: everything of a control step after the physics, in one call;
    returns how many rovers reached the zone."""
    sense_kernel(position, heading, alive_before, lit, rays, slabs, table, radius, robot_reach2, segments, lateral,
                 route_s, bounds, points, proximity, ground, branch, progress, light)
    return account_kernel(alive_before, alive, reached, commands, proximity, ground, branch, progress, position, points,
                   object_min, object_start, elapsed, time_on_line, phi_sum, phi_steps, route_before,
                   potential_before, new_collisions, dt, on_line, correct, route_length, goal_radius, goal_bonus,
                   penalty_weight, fitness_reward, truncated, collision_penalty, route, potential, fitness, reward,
                   reached_now)
