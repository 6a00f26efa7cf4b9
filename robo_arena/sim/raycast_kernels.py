"""Compiled (numba) kernel of :meth:`robo_arena.sim.raycast.SegmentCuller.fan_distances`.

A loop over fans and their own candidates (the culling table's row for the fan's station and
heading bin), with the numpy path's arithmetic: the segment's end points turned into the fan's
frame, the sides ``c_a, c_b`` of the ray's line they lie on, ``1 / t = (c_a - c_b) /
cross(w_a, w_b)`` where they straddle it, the nearest hit the largest ``1 / t``.
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.sim.compiled import complex_product, njit, two_term_product


@njit
def fan_distances_kernel(ox, oy, heading, station, sin_a, neg_cos_a, ends, table, counts, bin_scale, n_bins,
                         max_range, eps_t, out):
    """Distances (C, A) into ``out``: fan ``f`` from ``(ox[f], oy[f])`` along ``heading[f] + a``
    (``sin_a``, ``neg_cos_a`` = sin a, -cos a), against the segments of
    ``table[station[f], bin]``; ``ends`` (M, 4) holds ``ax, ay, bx, by`` of each segment."""
    n_rays = sin_a.shape[0]
    best = np.empty(n_rays)
    for f in range(ox.shape[0]):
        h = heading[f]
        b = int(np.rint(h * bin_scale)) % n_bins
        st = station[f]
        count = counts[st, b]
        c = math.cos(-h)  # exp(-i h)
        s = math.sin(-h)
        for r in range(n_rays):
            best[r] = 0.0
        for q in range(count):
            m = table[st, b, q]
            wax = ends[m, 0] - ox[f]
            way = ends[m, 1] - oy[f]
            wbx = ends[m, 2] - ox[f]
            wby = ends[m, 3] - oy[f]
            zax, zay = complex_product(wax, way, c, s)
            zbx, zby = complex_product(wbx, wby, c, s)
            cross_ab = zax * zby - zay * zbx
            if cross_ab == 0.0:
                cross_ab = 1e-300
            inv_cross = 1.0 / cross_ab
            for r in range(n_rays):
                ca = two_term_product(sin_a[r], zax, neg_cos_a[r], zay)
                cb = two_term_product(sin_a[r], zbx, neg_cos_a[r], zby)
                if ca * cb > 0.0:
                    continue
                inv_t = (ca - cb) * inv_cross
                if inv_t > best[r]:
                    best[r] = inv_t
        for r in range(n_rays):
            inv_t = best[r]
            d = 1.0 / inv_t if inv_t * max_range > 1.0 else max_range
            out[f, r] = 0.0 if d < eps_t else d
