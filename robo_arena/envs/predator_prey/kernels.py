"""Compiled (numba) kernels of predator_prey_v0's sensors, the same floats as the numpy path.

* :func:`ir_kernel`: the IR proximity readings of every robot
  (:func:`robo_arena.envs.predator_prey.sensors.sense` without lamps): per robot and sensor the
  rim position and the three rays of its cone, each against the walls and boxes (the rows of
  :func:`robo_arena.sim.raycast.segment_table`) and the other sensed robots' bodies, the nearest
  hit through the response table, the largest of the three readings;
* :func:`rod_kernel`: the rod camera images (:func:`~robo_arena.envs.predator_prey.sensors.bearings`
  and :func:`~robo_arena.envs.predator_prey.sensors.rod_camera`) of every robot;
* :func:`sense_kernel`: both, written into the observation rows as well;
* :func:`light_kernel`: the ambient light readings (the lamps' rays of
  :func:`~robo_arena.envs.predator_prey.sensors.sense`);
* :func:`nearest_opponent_kernel`: the distance from each robot to its nearest present opponent.

Each repeats its numpy counterpart's arithmetic operation by operation
(``tests/test_predator_prey_kernels.py`` compares them on thousands of random poses).
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.sim.compiled import njit
from robo_arena.sim.robot_kernels import interp_clamped, ray_circle_hit, ray_segment_table_distance


@njit
def ir_kernel(state, sensed, radius, r2, position_angles, directions, cone, rhs, max_range, eps_t, u_half,
              table_d, table_v, slopes, out):
    """IR readings (n, S) into ``out`` for robots with rows ``heading, x, y, ...`` of ``state``.

    Sensor ``s`` sits on the rim at ``heading + position_angles[s]`` and points along
    ``heading + directions[s]``; its rays are that axis plus each angle of ``cone``. A ray sees
    the segments of ``rhs`` (within ``max_range``) and the bodies (squared radius ``r2``) of
    the robots ``j != i`` with ``sensed[j]``; its reading is ``np.interp(d, table_d, table_v,
    right=0)`` of the nearest hit ``d``.
    """
    n = state.shape[0]
    for i in range(n):
        h = state[i, 0]
        px = state[i, 1]
        py = state[i, 2]
        for s in range(position_angles.shape[0]):
            rim = h + position_angles[s]
            ox = px + radius * math.cos(rim)
            oy = py + radius * math.sin(rim)
            axis = h + directions[s]
            reading = -np.inf
            for c in range(cone.shape[0]):
                angle = axis + cone[c]
                dx = math.cos(angle)
                dy = math.sin(angle)
                d = ray_segment_table_distance(ox, oy, dx, dy, rhs, max_range, eps_t, u_half)
                for j in range(n):
                    if j != i and sensed[j]:
                        d = min(d, ray_circle_hit(ox, oy, dx, dy, state[j, 1], state[j, 2], r2))
                value = interp_clamped(d, table_d, table_v, slopes, 0.0)
                if value > reading:
                    reading = value
            out[i, s] = reading


@njit
def rod_kernel(state, opponents, alive, half, pixel_width, out):
    """Rod camera images into ``out`` (n, P), zeroed first: robot ``i`` sees robot ``j`` where
    ``opponents[i, j]`` and ``alive[j]``, in the pixel of its bearing within ``+-half``."""
    n = state.shape[0]
    n_pixels = out.shape[1]
    two_pi = 2.0 * np.pi
    for i in range(n):
        for k in range(n_pixels):
            out[i, k] = 0.0
        for j in range(n):
            if not (opponents[i, j] and alive[j]):
                continue
            bearing = math.atan2(state[j, 2] - state[i, 2], state[j, 1] - state[i, 1]) - state[i, 0]
            bearing = (bearing + np.pi) % two_pi - np.pi
            if bearing <= half and bearing > -half:
                k = int(math.floor((half - bearing) / pixel_width))
                out[i, min(max(k, 0), n_pixels - 1)] = 1.0


@njit
def sense_kernel(state, alive, opponents, radius, r2, position_angles, directions, cone, rhs, max_range, eps_t,
                 u_half, table_d, table_v, slopes, half, pixel_width, n_pixels, ir, obs):
    """:func:`ir_kernel` (the robots with ``alive`` sensed) into ``ir`` (n, S) and, as float32,
    into ``obs[:, :S]``; :func:`rod_kernel` (``n_pixels`` pixels) into ``obs[:, S:S + n_pixels]``."""
    n_ir = ir.shape[1]
    ir_kernel(state, alive, radius, r2, position_angles, directions, cone, rhs, max_range, eps_t, u_half,
              table_d, table_v, slopes, ir)
    rod_kernel(state, opponents, alive, half, pixel_width, obs[:, n_ir:n_ir + n_pixels])
    for i in range(ir.shape[0]):
        for s in range(n_ir):
            obs[i, s] = ir[i, s]


@njit
def light_kernel(state, lamps, radius, position_angles, directions, rhs, min_range, eps_t, u_half, half_distance,
                 out):
    """Ambient light readings (n, S) into ``out``: sensor ``s`` of robot ``i`` (on the rim as in
    :func:`ir_kernel`) sums, over the lamps on the robots ``j`` with ``lamps[i, j]`` (in
    ascending ``j``), ``cos / (1 + (d / half_distance)^2)`` of each lamp in front of it
    (``cos > 0``) that the segments of ``rhs`` do not hide, clipped to 1. The rays to the lamps
    are cast to the farthest lit lamp's distance + 1e-6 (at least ``min_range``), as the numpy
    path casts them all together."""
    n = state.shape[0]
    n_sensors = position_angles.shape[0]
    max_range = -np.inf
    for i in range(n):
        for s in range(n_sensors):
            ox, oy, ax, ay = _rim_sensor(state, i, s, radius, position_angles, directions)
            for j in range(n):
                if lamps[i, j]:
                    tx = state[j, 1] - ox
                    ty = state[j, 2] - oy
                    d = math.hypot(tx, ty)
                    scale = max(d, 1e-12)
                    if max(tx / scale * ax + ty / scale * ay, 0.0) > 0.0 and d > max_range:
                        max_range = d
    max_range = max(min_range, max_range + 1e-6)
    for i in range(n):
        for s in range(n_sensors):
            ox, oy, ax, ay = _rim_sensor(state, i, s, radius, position_angles, directions)
            reading = 0.0
            for j in range(n):
                if not lamps[i, j]:
                    continue
                tx = state[j, 1] - ox
                ty = state[j, 2] - oy
                d = math.hypot(tx, ty)
                scale = max(d, 1e-12)
                ux = tx / scale
                uy = ty / scale
                cosine = max(ux * ax + uy * ay, 0.0)
                if cosine > 0.0:
                    hit = ray_segment_table_distance(ox, oy, ux, uy, rhs, max_range, eps_t, u_half)
                    if hit >= d - 1e-9:
                        ratio = d / half_distance
                        reading += cosine / (1.0 + ratio * ratio)
            out[i, s] = min(reading, 1.0)


@njit
def _rim_sensor(state, i, s, radius, position_angles, directions):
    """Rim position and axis direction ``(ox, oy, ax, ay)`` of sensor ``s`` of robot ``i``."""
    h = state[i, 0]
    rim = h + position_angles[s]
    axis = h + directions[s]
    return (state[i, 1] + radius * math.cos(rim), state[i, 2] + radius * math.sin(rim), math.cos(axis),
            math.sin(axis))


@njit
def nearest_opponent_kernel(state, opponents, present, out):
    """Metres from robot ``i`` to its nearest opponent ``j`` with ``present[j]`` into ``out[i]``
    (0 where there is none)."""
    n = state.shape[0]
    for i in range(n):
        best = np.inf
        for j in range(n):
            if opponents[i, j] and present[j]:
                best = min(best, math.hypot(state[i, 1] - state[j, 1], state[i, 2] - state[j, 2]))
        out[i] = best if best < np.inf else 0.0
