"""Compiled (numba) kernels of phototaxis_v0: the layout draws, the motion, the sensors and the
per-step book-keeping.

* :func:`try_obstacles_kernel` and :func:`free_point_kernel` place the obstacles, the light and
  the starts as :mod:`robo_arena.envs.phototaxis.layout` does, drawing from the reset's
  generator itself (numba shares a ``numpy.random.Generator``'s state), one try at a time: the
  same places and the same generator state afterwards, without drawing every try's numbers
  at once and putting the generator back;
* :func:`step_kernel` is ``PhototaxisSimulation.step`` after the clipping of the actions: the
  turn and the move (:func:`robo_arena.sim.drive.integrate_pose` for wheel commands), the
  blocking (``Layout.overlaps`` and the robots' fixed point), Eq. 2's counts, the reward, and
  the sensors (:func:`~robo_arena.envs.phototaxis.sensors.distance_readings`,
  :func:`~robo_arena.envs.phototaxis.sensors.light_readings`).

Each repeats its numpy reference operation by operation (numpy's complex products and
absolute values through :mod:`robo_arena.sim.compiled`'s helpers), so both give the same
floats; ``tests/test_phototaxis_kernels.py`` checks them against each other on thousands of
random states. The callers pick one with :func:`robo_arena.sim.compiled.enabled`.
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.envs.phototaxis import sensors
from robo_arena.sim.robot_kernels import numpy_maximum, numpy_minimum, ray_circle_hit
from robo_arena.sim.compiled import complex_abs, complex_product, njit

N_DISTANCE = sensors.N_DISTANCE
N_LIGHT = sensors.N_LIGHT
DISTANCE_ANGLES = sensors.DISTANCE_ANGLES.copy()
AT = np.ascontiguousarray(np.stack([sensors.SENSOR_OFFSETS.real, sensors.SENSOR_OFFSETS.imag]))  # (2, 4)
LOOK_BACK = np.ascontiguousarray(np.stack([sensors.LOOK_BACK.real, sensors.LOOK_BACK.imag]))
INV_HALF_DISTANCE = 1.0 / sensors.LIGHT_HALF_DISTANCE
TWO_PI = 2.0 * np.pi


# ------------------------------------------------------------------------------ layouts
@njit
def try_obstacles_kernel(rng, n, width, height, gap, side_lo, side_hi, max_tries):
    """``layout._try_obstacles``: up to ``n`` obstacles (k, 4), fewer when one found no place."""
    boxes = np.empty((n, 4))
    k = 0
    for _ in range(n):
        found = False
        for _ in range(max_tries):
            w = side_lo + (side_hi - side_lo) * rng.random()
            h = side_lo + (side_hi - side_lo) * rng.random()
            x0 = gap + (numpy_maximum(gap, width - gap - w) - gap) * rng.random()
            y0 = gap + (numpy_maximum(gap, height - gap - h) - gap) * rng.random()
            x1, y1 = x0 + w, y0 + h
            fits = x1 <= width - gap and y1 <= height - gap
            for b in range(k):
                if not fits:
                    break
                fits = (x0 >= boxes[b, 2] + gap or boxes[b, 0] >= x1 + gap or y0 >= boxes[b, 3] + gap
                        or boxes[b, 1] >= y1 + gap)
            if fits:
                boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3] = x0, y0, x1, y1
                k += 1
                found = True
                break
        if not found:
            break
    return boxes[:k].copy()


@njit
def clearance_kernel(x, y, width, height, boxes):
    """``robots.rectangle_clearance`` of one point: metres to the nearest wall or box surface."""
    wall = numpy_minimum(numpy_minimum(x, width - x), numpy_minimum(y, height - y))
    if boxes.shape[0] == 0:
        return wall
    nearest = 0.0
    for b in range(boxes.shape[0]):
        dx = numpy_maximum(boxes[b, 0] - x, x - boxes[b, 2])
        dy = numpy_maximum(boxes[b, 1] - y, y - boxes[b, 3])
        outside = math.hypot(numpy_maximum(dx, 0.0), numpy_maximum(dy, 0.0))
        inside = numpy_minimum(numpy_maximum(dx, dy), 0.0)
        value = outside + inside
        nearest = value if b == 0 else numpy_minimum(nearest, value)
    return numpy_minimum(wall, nearest)


@njit
def free_point_kernel(rng, width, height, boxes, clearance, keep_off, keep_off_distance, max_tries):
    """``layout._free_point``: ``(True, x, y)`` for the first uniform point at least ``clearance``
    from every wall and box and ``keep_off_distance[i]`` from each ``keep_off[i]`` (m, 2);
    ``(False, 0, 0)`` after ``max_tries`` tries."""
    low_x, low_y, high_x, high_y = clearance, clearance, width - clearance, height - clearance
    for _ in range(max_tries):
        x = rng.uniform(low_x, high_x)
        y = rng.uniform(low_y, high_y)
        if clearance_kernel(x, y, width, height, boxes) < clearance:
            continue
        free = True
        for i in range(keep_off.shape[0]):
            if not math.hypot(x - keep_off[i, 0], y - keep_off[i, 1]) >= keep_off_distance[i]:
                free = False
                break
        if free:
            return True, x, y
    return False, 0.0, 0.0


# ------------------------------------------------------------------------------ sensors
@njit
def _ray_box(ox, oy, dx, dy, lo, hi):
    """``sensors.ray_box_distance`` of one ray: ``lo``/``hi`` (1 + k, 2), the arena first."""
    ix = 1.0 / dx if dx != 0.0 else math.copysign(np.inf, dx)
    iy = 1.0 / dy if dy != 0.0 else math.copysign(np.inf, dy)
    wall = 0.0
    nearest = np.inf
    for b in range(lo.shape[0]):
        tx_lo, tx_hi = (lo[b, 0] - ox) * ix, (hi[b, 0] - ox) * ix
        ty_lo, ty_hi = (lo[b, 1] - oy) * iy, (hi[b, 1] - oy) * iy
        enter = numpy_maximum(numpy_minimum(tx_lo, tx_hi), numpy_minimum(ty_lo, ty_hi))
        leave = numpy_minimum(numpy_maximum(tx_lo, tx_hi), numpy_maximum(ty_lo, ty_hi))
        if b == 0:
            wall = leave  # the origin is inside the arena: the ray leaves it at a wall
            continue
        t = enter if (enter <= leave and enter >= 0.0) else np.inf
        nearest = t if b == 1 else numpy_minimum(nearest, t)
    if lo.shape[0] == 1:
        return wall
    return numpy_minimum(wall, nearest)


@njit
def distance_kernel(position, heading, present, radius, lo, hi, sensor_range, out):
    """``sensors.distance_readings`` into ``out`` (n, 3)."""
    n = position.shape[0]
    n_present = 0
    if n > 1:
        for j in range(n):
            n_present += 1 if present[j] else 0
    r2 = radius * radius
    for i in range(n):
        ox, oy = position[i, 0], position[i, 1]
        for a in range(N_DISTANCE):
            angle = heading[i] + DISTANCE_ANGLES[a]
            dx, dy = math.cos(angle), math.sin(angle)
            distance = _ray_box(ox, oy, dx, dy, lo, hi)
            if n_present > 1:
                to_robot = np.inf
                first = True
                for j in range(n):
                    if not present[j]:
                        continue
                    # a robot does not see itself
                    t = np.inf if j == i else ray_circle_hit(ox, oy, dx, dy, position[j, 0], position[j, 1], r2)
                    to_robot = t if first else numpy_minimum(to_robot, t)
                    first = False
                distance = numpy_minimum(distance, to_robot)
            out[i, a] = numpy_minimum(numpy_maximum(1.0 - (distance - radius) / sensor_range, 0.0), 1.0)


@njit
def light_kernel(position, heading, light, radius, out):
    """``sensors.light_readings`` into ``out`` (n, 4), in numpy's complex arithmetic."""
    for i in range(position.shape[0]):
        zr, zi = math.cos(heading[i]), math.sin(heading[i])  # exp(1j * heading)
        rr, ri = radius * zr, radius * zi
        base_re, base_im = light[0] - position[i, 0], light[1] - position[i, 1]
        for k in range(N_LIGHT):
            ar, ai = complex_product(rr, ri, AT[0, k], AT[1, k])
            o_re, o_im = base_re - ar, base_im - ai
            d = complex_abs(o_re, o_im)
            br, bi = complex_product(zr, -zi, LOOK_BACK[0, k], LOOK_BACK[1, k])
            projected, _ = complex_product(o_re, o_im, br, bi)
            cosine = projected / numpy_maximum(d, 1e-12)
            q = d * INV_HALF_DISTANCE
            out[i, k] = numpy_maximum(cosine, 0.0) / (1.0 + q * q)


# -------------------------------------------------------------------------------- step
@njit
def _overlaps(x, y, solids, r2):
    """``Layout.overlaps`` of one point: ``solids`` (4 + k, 4) rows ``xmin, ymin, xmax, ymax``."""
    for b in range(solids.shape[0]):
        gx = x - numpy_minimum(numpy_maximum(x, solids[b, 0]), solids[b, 2])
        gy = y - numpy_minimum(numpy_maximum(y, solids[b, 1]), solids[b, 3])
        if gx * gx + gy * gy < r2:
            return True
    return False


@njit
def step_kernel(actions, angle_mode, max_deviation, travel, max_wheel_speed, axle, dt, radius, solids, lo, hi, light,
                sensor_range, light_radius, min_gain, steps, max_steps, fitness_reward, reach_bonus, stuck_penalty,
                alive, position, heading, distance, start_distance, reached, reach_step, stuck_steps, progress_steps,
                elapsed, commands, new_alive, new_position, new_heading, new_distance, blocked, reward, reached_now,
                distance_obs, light_obs):
    """``PhototaxisSimulation.step`` from the actions on, for every robot.

    Reads the state at the step's start (``alive``, ``position``, ``heading``, ``distance``),
    updates ``reached``, ``reach_step``, ``stuck_steps``, ``progress_steps`` and ``elapsed`` in
    place and writes the clipped ``commands``, the new state, ``blocked``, ``reward``,
    ``reached_now`` and the sensor readings of the new state; ``steps`` is the step's number
    (1 for the first). Returns how many robots are still in the run."""
    n = position.shape[0]
    for i in range(n):
        live = 1.0 if alive[i] else 0.0
        for k in range(commands.shape[1]):
            commands[i, k] = numpy_minimum(numpy_maximum(actions[i, k], -1.0), 1.0) * live
        if angle_mode:
            turned = heading[i] + commands[i, 0] * max_deviation
            step_length = travel * live
            new_position[i, 0] = position[i, 0] + math.cos(turned) * step_length
            new_position[i, 1] = position[i, 1] + math.sin(turned) * step_length
        else:  # drive.integrate_pose
            v_left = commands[i, 0] * max_wheel_speed
            v_right = commands[i, 1] * max_wheel_speed
            v = 0.5 * (v_left + v_right)
            omega = (v_right - v_left) / axle
            turn = omega * dt
            if abs(turn) < 1e-9:
                along = dt * (1.0 - turn * turn / 6.0)
                across = dt * turn / 2.0
            else:
                along = math.sin(turn) / omega
                across = (1.0 - math.cos(turn)) / omega
            cos_h, sin_h = math.cos(heading[i]), math.sin(heading[i])
            new_position[i, 0] = position[i, 0] + v * (along * cos_h - across * sin_h)
            new_position[i, 1] = position[i, 1] + v * (along * sin_h + across * cos_h)
            turned = heading[i] + turn
        new_heading[i] = (turned + np.pi) % TWO_PI - np.pi
    # The move: blocked by a wall or obstacle, then (several robots) by the robots' final places.
    r2 = radius * radius
    for i in range(n):
        blocked[i] = _overlaps(new_position[i, 0], new_position[i, 1], solids, r2)
    if n > 1:
        moving = np.empty(n, np.bool_)
        for i in range(n):
            moving[i] = alive[i] and (new_position[i, 0] != position[i, 0] or new_position[i, 1] != position[i, 1])
            blocked[i] = blocked[i] and moving[i]
        contact = 2.0 * radius
        for _ in range(n):  # blocking only grows, so this settles in at most n rounds
            newly = np.zeros(n, np.bool_)
            any_new = False
            for i in range(n):
                if not moving[i] or blocked[i]:
                    continue
                for j in range(n):
                    if j == i or not alive[j]:
                        continue
                    fx = position[j, 0] if blocked[j] else new_position[j, 0]
                    fy = position[j, 1] if blocked[j] else new_position[j, 1]
                    if math.hypot(new_position[i, 0] - fx, new_position[i, 1] - fy) < contact:
                        newly[i] = True
                        any_new = True
                        break
            if not any_new:
                break
            for i in range(n):
                blocked[i] = blocked[i] or newly[i]
    for i in range(n):
        if blocked[i]:
            new_position[i, 0], new_position[i, 1] = position[i, 0], position[i, 1]
    # Eq. 2's counts, the light, the reward.
    t_max = float(max_steps)
    n_alive = 0
    for i in range(n):
        live = alive[i]
        new_distance[i] = math.hypot(new_position[i, 0] - light[0], new_position[i, 1] - light[1])
        counted = live and not blocked[i] and (distance[i] - new_distance[i] >= min_gain)
        arrived = live and new_distance[i] <= light_radius
        reached_now[i] = arrived
        stuck_steps[i] += 1 if blocked[i] else 0
        progress_steps[i] += 1 if counted else 0
        elapsed[i] += 1 if live else 0
        if arrived:
            reached[i] = True
            reach_step[i] = steps
        new_alive[i] = live and not arrived
        n_alive += 1 if new_alive[i] else 0
        if fitness_reward:
            reward[i] = ((1.0 if counted else 0.0) + (1.0 if arrived else 0.0) * (t_max - steps)) / t_max
        else:
            gain = (distance[i] - new_distance[i]) / start_distance[i]
            reward[i] = (gain + reach_bonus * (1.0 if arrived else 0.0) - stuck_penalty * (1.0 if blocked[i] else 0.0)) \
                * (1.0 if live else 0.0)
    distance_kernel(new_position, new_heading, new_alive, radius, lo, hi, sensor_range, distance_obs)
    light_kernel(new_position, new_heading, light, radius, light_obs)
    return n_alive


@njit
def fitness_kernel(reached, reach_step, progress_steps, max_steps, out):
    """``PhototaxisSimulation.fitness`` into ``out`` (n,): seed 001 Eq. 2 so far over ``max_steps``."""
    for i in range(reached.shape[0]):
        after = max_steps - reach_step[i] if reached[i] else 0
        out[i] = (progress_steps[i] + after) / float(max_steps)
