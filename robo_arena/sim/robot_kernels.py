"""Compiled (numba) building blocks of the wheeled-robot environments' sensors and drive.

Each function repeats, for one ray, one body or one reading, the arithmetic of a numpy function
the environments use, so that a kernel built from them gives that function's floats:

* :func:`ray_segment_table_distance`: one ray against the rows of
  :func:`robo_arena.sim.raycast.segment_table` (``(6, M)``: ``ey, -ex, -ay, ax, cross(a, e),
  1`` per segment), what :func:`robo_arena.sim.raycast.cast_rays` gives without candidates.
  numpy takes the three products of that cast from one BLAS matrix product of length-6 rows;
  :data:`FUSED_SEGMENT_DOT` (found by a probe at import time) says whether this BLAS rounds them
  as a chain of fused multiply-adds (OpenBLAS's kernels on FMA-capable CPUs do) or as plain
  products and sums, and :func:`segment_row_dot` follows it;
* :func:`ray_circle_hit`: one ray against one round body, an entry of
  :func:`robo_arena.sim.raycast.ray_circle_distance`;
* :func:`interp_clamped`: ``np.interp(x, xp, fp, right=right)`` of one value (with ``xp``
  increasing and the table's slopes precomputed by :func:`interp_slopes`);
* :func:`diff_drive_velocities`: :func:`robo_arena.sim.drive.body_velocities` of every robot,
  the rows of robots that are not ``moving`` set to 0 and ``correction`` added, into ``out``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from robo_arena.sim import compiled
from robo_arena.sim.compiled import njit


def _numpy_fuses_segment_dots() -> bool:
    """Whether ``np.dot`` of (R, 6) rows with (6, M) columns (the rays' product) rounds each
    entry as ``fma(l5, r5, ... fma(l1, r1, l0 r0))``: checked exactly, with fractions, on a
    seeded sample where the fused and the plain chain differ."""
    rng = np.random.default_rng(0)
    lhs = rng.normal(size=(48, 6))
    rhs = rng.normal(size=(6, 20))
    product = np.dot(lhs, rhs)
    fused_matches = plain_matches = True
    for i in range(0, 48, 3):
        for j in range(0, 20, 3):
            fused = plain = lhs[i, 0] * rhs[0, j]
            for k in range(1, 6):
                fused = float(Fraction(lhs[i, k]) * Fraction(rhs[k, j]) + Fraction(fused))
                plain = plain + lhs[i, k] * rhs[k, j]
            fused_matches &= fused == product[i, j]
            plain_matches &= plain == product[i, j]
    return bool(fused_matches and not plain_matches)


FUSED_SEGMENT_DOT = _numpy_fuses_segment_dots()

if compiled.AVAILABLE:
    from robo_arena.sim.compiled import fma

if compiled.AVAILABLE and FUSED_SEGMENT_DOT:
    @njit
    def segment_row_dot(l0, l1, l2, l3, l4, l5, rhs, m):
        """``sum_k l_k rhs[k, m]`` as numpy's ``dot`` rounds it (a chain of fused multiply-adds)."""
        acc = l0 * rhs[0, m]
        acc = fma(l1, rhs[1, m], acc)
        acc = fma(l2, rhs[2, m], acc)
        acc = fma(l3, rhs[3, m], acc)
        acc = fma(l4, rhs[4, m], acc)
        return fma(l5, rhs[5, m], acc)
else:
    @njit
    def segment_row_dot(l0, l1, l2, l3, l4, l5, rhs, m):
        """``sum_k l_k rhs[k, m]`` as numpy's ``dot`` rounds it (products summed in order)."""
        acc = l0 * rhs[0, m]
        acc = acc + l1 * rhs[1, m]
        acc = acc + l2 * rhs[2, m]
        acc = acc + l3 * rhs[3, m]
        acc = acc + l4 * rhs[4, m]
        return acc + l5 * rhs[5, m]


@njit
def ray_segment_table_distance(px, py, dx, dy, rhs, max_range, eps_t, u_half):
    """Distance along the ray ``(px, py) + t (dx, dy)`` to the nearest of the segments of
    ``rhs`` (6, M): ``max_range`` where none is hit within it, 0 where ``t < eps_t``.

    The three products of :func:`robo_arena.sim.raycast._lhs`' rows: ``h cross(d, e)``,
    ``cross(a - p, d) - cross(d, e) / 2`` and ``h cross(a - p, e)`` with ``h = u_half``.
    """
    l00 = dx * u_half
    l01 = dy * u_half
    l10 = dx * -0.5
    l11 = dy * -0.5
    l15 = py * dx - px * dy
    l20 = -u_half * px
    l21 = -u_half * py
    best = np.inf
    for m in range(rhs.shape[1]):
        den = segment_row_dot(l00, l01, 0.0, 0.0, 0.0, 0.0, rhs, m)
        if den == 0.0:  # parallel: numpy's t / 0 is inf or NaN, a miss either way
            continue
        un = segment_row_dot(l10, l11, dx, dy, 0.0, l15, rhs, m)
        t = segment_row_dot(l20, l21, 0.0, 0.0, u_half, 0.0, rhs, m) / den
        if abs(un) <= abs(den) and t >= -eps_t and t < best:
            best = t
    dist = best if best <= max_range else max_range
    return 0.0 if dist < eps_t else dist


@njit
def numpy_minimum(a, b):
    """``np.minimum`` of two floats: the smaller, NaN if either is."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit
def numpy_maximum(a, b):
    """``np.maximum`` of two floats: the larger, NaN if either is."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit
def ray_circle_hit(ox, oy, dx, dy, cx, cy, r2):
    """Distance along the unit ray from ``(ox, oy)`` along ``(dx, dy)`` to the circle of squared
    radius ``r2`` at ``(cx, cy)``: inf if missed, 0 if the ray starts inside."""
    wx = ox - cx
    wy = oy - cy
    b = wx * dx + wy * dy
    c = (wx * wx + wy * wy) - r2
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc >= 0.0:
        t = -b - math.sqrt(disc)
        if t >= 0.0:
            return t
    return np.inf


def interp_slopes(xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """The slopes ``np.interp`` uses between the points of an increasing table."""
    xp = np.asarray(xp, dtype=np.float64)
    fp = np.asarray(fp, dtype=np.float64)
    return (fp[1:] - fp[:-1]) / (xp[1:] - xp[:-1])


@njit
def interp_clamped(x, xp, fp, slopes, right):
    """``np.interp(x, xp, fp, right=right)`` of one value (``left`` is ``fp[0]``)."""
    n = xp.shape[0]
    if x != x:
        return x
    if x > xp[n - 1]:
        return right
    if x < xp[0]:
        return fp[0]
    j = 0
    while j < n - 1 and xp[j + 1] <= x:
        j += 1
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = slopes[j]
    value = slope * (x - xp[j]) + fp[j]
    if value != value:  # numpy's fallback from the other end of the interval
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if value != value and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


@njit
def diff_drive_velocities(heading, v_left, v_right, axle, moving, correction, command, out):
    """Robot ``i``'s world-frame ``vx, vy, omega`` (as :func:`robo_arena.sim.drive.body_velocities`)
    into ``command[i]`` (0 where ``moving[i]`` is False), ``command[i] + correction[i]`` into ``out[i]``."""
    for i in range(heading.shape[0]):
        if moving[i]:
            v = 0.5 * (v_left[i] + v_right[i])
            command[i, 0] = v * math.cos(heading[i])
            command[i, 1] = v * math.sin(heading[i])
            command[i, 2] = (v_right[i] - v_left[i]) / axle
        else:
            command[i, 0] = 0.0
            command[i, 1] = 0.0
            command[i, 2] = 0.0
        for k in range(3):
            out[i, k] = command[i, k] + correction[i, k]


@njit
def wheel_commands(commands, moving, max_wheel_speed, clipped, v_left, v_right):
    """Wheel commands (n, 2) clipped to [-1, 1] (0 where ``moving[i]`` is False) into
    ``clipped``, and the rim speeds ``clipped * max_wheel_speed`` of the left and right wheels
    into ``v_left``, ``v_right`` (as :func:`robo_arena.sim.drive.wheel_speeds`)."""
    for i in range(commands.shape[0]):
        for k in range(2):
            clipped[i, k] = min(max(commands[i, k], -1.0), 1.0) if moving[i] else 0.0
        v_left[i] = clipped[i, 0] * max_wheel_speed
        v_right[i] = clipped[i, 1] * max_wheel_speed
