"""Vectorised 2-D ray casting against line segments (numpy, float64).

Shared by all environments for rangefinders / lasers.  Everything in the hot
path is a handful of large numpy operations; there are no Python loops over
rays, cars or segments (only an optional bounded chunking loop in the
brute-force path, to cap memory for very large ray x segment products).

Maths
-----
A ray is ``p + t d`` (origin ``p``, unit direction ``d``, ``t >= 0`` is the
distance along the ray).  A segment is ``a + u e`` with ``e = b - a`` and
``u in [0, 1]``.  With the 2-D cross product ``cross(x, y) = x0 y1 - x1 y0``
and ``w = a - p`` the intersection ``p + t d = a + u e`` solves to::

    den = cross(d, e)
    t   = cross(w, e) / den
    u   = cross(w, d) / den

A ray hits the segment when ``den != 0`` (parallel and collinear rays never
hit), ``0 <= t <= max_range`` and ``0 <= u <= 1``.  The nearest hit is the
minimum ``t`` over segments.  Tiny tolerances (``1e-9``) are applied to the
``u`` and ``t`` bounds so that rays through a shared polyline vertex cannot
slip between two segments and an origin lying exactly on a segment returns
distance ``0`` (negative ``t`` within tolerance is clamped to ``0``).

Implementation: all products above are bilinear in per-ray and per-segment
quantities, so they come out of *one* matrix product.  Each segment
contributes a column ``[ey, -ex, -ay, ax, cross(a, e), 1]``; each ray three
rows (``(3, C, A, 6)`` left-hand side) that produce ``h * den``,
``cross(w, d) - den/2`` and ``h * cross(w, e)`` with ``h = 1/2 + eps``.  Then
``t`` is one division and ``0 <= u <= 1`` is tested without a second division
as ``|cross(w, d) - den/2| <= h |den|``.  Invalid entries are set to ``inf`` and
the nearest hit is an ``argmin`` over the segment axis.  The product result is
laid out as three contiguous ``(C, A, K)`` blocks so that every elementwise
pass runs on contiguous memory.  About 30 numpy calls per cast in total.

Candidates / culling
--------------------
``candidates`` restricts the test to given segment indices (``-1`` =
padding).  Padding entries gather a NaN "sentinel" segment that never hits.
:class:`SegmentCuller` precomputes, for static geometry, a small candidate
set for each (station, heading bin); see its docstring for the exactness
conditions.  Its distance-only path (:meth:`SegmentCuller.fan_distances`)
uses no padding and no matrix of segment coefficients: it turns each fan's
own candidates into the fan's frame and tests the sides of the end points.
"""

from __future__ import annotations

import math

import numpy as np

from robo_arena.sim import compiled, raycast_kernels

__all__ = [
    "cast_rays",
    "segment_table",
    "cast_fans",
    "segment_distances",
    "nearest_segment_distance",
    "SegmentCuller",
    "ray_circle_distance",
]

_EPS_T = 1e-9  # metres: |t| < _EPS_T counts as a hit at distance 0
EPS_T = _EPS_T
_EPS_U = 1e-9  # segment parameter tolerance at the end points
_U_HALF = 0.5 + _EPS_U
# Brute force: cap on the number of float64 elements of one (fans x rays x 2M)
# intermediate; larger problems are processed in chunks of fans.
_CHUNK_ELEMS = 1 << 21


# --------------------------------------------------------------------------
# validation helpers (cheap: shape / ndim checks only)
# --------------------------------------------------------------------------
def _points(name, x):
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {arr.shape}")
    return arr


def _segments(seg_a, seg_b):
    a = _points("seg_a", seg_a)
    b = _points("seg_b", seg_b)
    if a.shape != b.shape:
        raise ValueError(f"seg_a and seg_b must have the same shape, got {a.shape} and {b.shape}")
    return a, b


def _range(max_range):
    r = float(max_range)
    if not r > 0.0:
        raise ValueError(f"max_range must be > 0, got {max_range!r}")
    return r


def _cands(candidates, n_rows, what):
    c = np.asarray(candidates)
    if c.ndim != 2 or c.shape[0] != n_rows:
        raise ValueError(f"candidates must have shape ({n_rows}, K) (one row per {what}), got {c.shape}")
    if c.dtype.kind not in "iu":
        raise ValueError(f"candidates must be an integer array, got dtype {c.dtype}")
    return c


# --------------------------------------------------------------------------
# segment tables
# --------------------------------------------------------------------------
class _SegTable:
    """Per-segment right-hand-side coefficients (see module docstring).

    Six coefficient rows per segment ``[ey, -ex, -ay, ax, cross(a, e), 1]``.
    ``full`` (6, M) is the right-hand side for brute force; ``flat`` holds the
    six rows, each followed by a sentinel column, raveled, and ``offs`` (6, 1)
    their start offsets so that ``flat[offs + idx]`` gathers segment ``idx``;
    ``idx = -1`` lands on the sentinel column of the previous row (of the last
    row for row 0).  Sentinel columns are NaN, so padding never hits.
    """

    __slots__ = ("m", "full", "flat", "offs")

    def __init__(self, a, b):
        m = a.shape[0]
        ax, ay = a[:, 0], a[:, 1]
        ex, ey = b[:, 0] - ax, b[:, 1] - ay
        t = np.full((6, m + 1), np.nan)
        t[0, :m] = ey
        t[1, :m] = -ex
        t[2, :m] = -ay
        t[3, :m] = ax
        t[4, :m] = ax * ey - ay * ex  # cross(a, e)
        t[5, :m] = 1.0
        self.m = m
        self.full = np.ascontiguousarray(t[:, :m])
        self.flat = t.ravel()
        self.offs = (np.arange(6, dtype=np.intp) * (m + 1))[:, None]

    def gather(self, cand):
        """cand (C, K) int, -1 padding -> right-hand side (C, 6, K)."""
        return self.flat.take(cand[:, None, :] + self.offs)


def _lhs(px, py, dx, dy):
    """px, py (C,); dx, dy (C, A) -> left-hand side (3, C, A, 6).

    Against the segment rows ``[ey, -ex, -ay, ax, cross(a, e), 1]`` and with
    ``h = 1/2 + eps_u``, block 0 gives ``h * cross(d, e)``, block 1 gives
    ``cross(a - p, d) - cross(d, e) / 2`` and block 2 gives
    ``h * cross(a - p, e)`` (the same for every ray of a fan).
    """
    c, a = dx.shape
    lhs = np.zeros((3, c, a, 6))
    np.multiply(dx, _U_HALF, out=lhs[0, :, :, 0])
    np.multiply(dy, _U_HALF, out=lhs[0, :, :, 1])
    np.multiply(dx, -0.5, out=lhs[1, :, :, 0])
    np.multiply(dy, -0.5, out=lhs[1, :, :, 1])
    lhs[1, :, :, 2] = dx
    lhs[1, :, :, 3] = dy
    cpd = lhs[1, :, :, 5]
    np.multiply(py[:, None], dx, out=cpd)
    cpd -= px[:, None] * dy  # -cross(p, d)
    lhs[2, :, :, 0] = (-_U_HALF * px)[:, None]
    lhs[2, :, :, 1] = (-_U_HALF * py)[:, None]
    lhs[2, :, :, 4] = _U_HALF
    return lhs


def _nearest(lhs, rhs, max_range, need_index=True):
    """Nearest hit per ray.

    lhs (3, C, A, 6); rhs (6, K) shared by all fans or (C, 6, K) per fan.
    Returns (dist (C, A), argmin over the K columns (C, A) or None without
    ``need_index``, hit mask (C, A)).
    All large intermediates are contiguous (C, A, K) blocks of one buffer.
    """
    _, c, a, _ = lhs.shape
    k = rhs.shape[-1]
    if rhs.ndim == 2:
        out = np.dot(lhs.reshape(3 * c * a, 6), rhs).reshape(3, c, a, k)
    else:
        out = np.matmul(lhs, rhs)  # (3, C, A, K)
    den, un, t = out[0], out[1], out[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(t, den, out=t)  # distance along the ray
    # 0 <= u <= 1  <=>  |cross(w, d) - den/2| <= h |den|   (no second division)
    np.abs(un, out=un)
    np.abs(den, out=den)
    miss = np.less_equal(un, den)  # parallel (den = 0) / NaN sentinel -> False
    miss &= np.greater_equal(t, -_EPS_T)  # NaN t -> False
    np.logical_not(miss, out=miss)
    np.copyto(t, np.inf, where=miss)
    if need_index:
        arg = np.argmin(t, axis=2)
        tmin = np.take_along_axis(t, arg[:, :, None], axis=2)[:, :, 0]
    else:
        arg, tmin = None, t.min(axis=2)
    hit = tmin <= max_range
    dist = np.where(hit, tmin, max_range)
    np.copyto(dist, 0.0, where=dist < _EPS_T)  # on the segment (within rounding) -> 0
    return dist, arg, hit


def _miss(shape, max_range):
    return np.full(shape, max_range), np.full(shape, -1, dtype=np.intp)


def _cast_core(px, py, dx, dy, table, max_range, cand=None, need_index=True):
    """Shared driver.  px, py (C,); dx, dy (C, A); cand None or (C, K).

    Without ``need_index`` (candidates only) the segment indices are not computed and
    None is returned in their place.
    """
    c, a = dx.shape
    if cand is None:
        m = table.m
        if m == 0 or c == 0 or a == 0:
            return _miss((c, a), max_range)
        per_fan = 3 * a * m
        step = max(1, _CHUNK_ELEMS // per_fan)
        if step >= c:
            dist, arg, hit = _nearest(_lhs(px, py, dx, dy), table.full, max_range)
            return dist, np.where(hit, arg, -1)
        dist = np.empty((c, a))
        idx = np.empty((c, a), dtype=np.intp)
        for s in range(0, c, step):  # bounded-memory chunking only
            sl = slice(s, s + step)
            d_, a_, h_ = _nearest(_lhs(px[sl], py[sl], dx[sl], dy[sl]), table.full, max_range)
            dist[sl] = d_
            idx[sl] = np.where(h_, a_, -1)
        return dist, idx
    k = cand.shape[1]
    if k == 0 or c == 0 or a == 0:
        return _miss((c, a), max_range)
    dist, arg, hit = _nearest(_lhs(px, py, dx, dy), table.gather(cand), max_range, need_index)
    if not need_index:
        return dist, None
    idx = np.take_along_axis(cand, arg, axis=1)
    return dist, np.where(hit, idx, -1)


# --------------------------------------------------------------------------
# public casting API
# --------------------------------------------------------------------------
def segment_table(seg_a, seg_b):
    """The coefficient table of segments ``seg_a, seg_b`` (M, 2) that :func:`cast_rays` builds
    on every call: build it once for static segments and pass it as ``cast_rays(..., table=)``.
    Its ``full`` attribute (6, M) holds each segment's ``ey, -ex, -ay, ax, cross(a, e), 1``."""
    return _SegTable(*_segments(seg_a, seg_b))


def cast_rays(origins, directions, seg_a, seg_b, max_range, candidates=None, table=None):
    """Nearest hit of R independent rays against M segments.

    Parameters
    ----------
    origins : (R, 2) float
    directions : (R, 2) float, unit vectors (distances are in units of |d|)
    seg_a, seg_b : (M, 2) float, segment end points
    max_range : float > 0
    candidates : None (test all M segments) or int array (R, K) of segment
        indices per ray; ``-1`` entries are padding and ignored.  Other
        indices must lie in ``[0, M)`` (not checked).
    table : None, or :func:`segment_table` of ``seg_a, seg_b`` (not checked against them)

    Returns
    -------
    distance : (R,) float64 -- ``max_range`` where nothing is hit within range
    index : (R,) intp -- hit segment index, ``-1`` for no hit.  Ties (e.g. a
        shared vertex) resolve to the lowest index (first candidate column).
    """
    o = _points("origins", origins)
    d = _points("directions", directions)
    if d.shape[0] != o.shape[0]:
        raise ValueError(f"origins and directions must have the same length, got {o.shape[0]} and {d.shape[0]}")
    if table is None:
        table = _SegTable(*_segments(seg_a, seg_b))
    r = _range(max_range)
    cand = None if candidates is None else _cands(candidates, o.shape[0], "ray")
    dist, idx = _cast_core(o[:, 0], o[:, 1], d[:, 0:1], d[:, 1:2], table, r, cand)
    return dist[:, 0], idx[:, 0]


def _fan_dirs(headings, ray_angles, c):
    h = np.asarray(headings, dtype=np.float64)
    ang = np.asarray(ray_angles, dtype=np.float64)
    if h.shape != (c,):
        raise ValueError(f"headings must have shape ({c},) to match origins, got {h.shape}")
    if ang.ndim != 1:
        raise ValueError(f"ray_angles must have shape (A,), got {ang.shape}")
    phi = h[:, None] + ang
    return np.cos(phi), np.sin(phi)


def cast_fans(origins, headings, ray_angles, seg_a, seg_b, max_range, candidates=None):
    """C fans of A rays each (e.g. one rangefinder fan per car).

    Parameters
    ----------
    origins : (C, 2) float, fan origins
    headings : (C,) float, radians
    ray_angles : (A,) float, radians relative to the heading
    seg_a, seg_b : (M, 2) float
    max_range : float > 0
    candidates : None or int array (C, K) of segment indices per fan (shared by
        all A rays of that fan), ``-1`` padding.

    Returns
    -------
    distances : (C, A) float64, ``max_range`` for no hit
    indices : (C, A) intp, ``-1`` for no hit
    """
    o = _points("origins", origins)
    a, b = _segments(seg_a, seg_b)
    r = _range(max_range)
    dx, dy = _fan_dirs(headings, ray_angles, o.shape[0])
    cand = None if candidates is None else _cands(candidates, o.shape[0], "fan")
    return _cast_core(o[:, 0], o[:, 1], dx, dy, _SegTable(a, b), r, cand)


# --------------------------------------------------------------------------
# point-segment distances
# --------------------------------------------------------------------------
def _point_seg_dist(px, py, ax, ay, ex, ey, inv_l2):
    wx = px - ax
    wy = py - ay
    s = (wx * ex + wy * ey) * inv_l2
    np.clip(s, 0.0, 1.0, out=s)
    return np.hypot(wx - s * ex, wy - s * ey)


def segment_distances(points, seg_a, seg_b):
    """Euclidean distance from every point to every segment.

    points (K, 2), seg_a/seg_b (M, 2) -> (K, M) float64.  Degenerate
    (zero-length) segments are treated as points.
    """
    p = _points("points", points)
    a, b = _segments(seg_a, seg_b)
    e = b - a
    l2 = np.einsum("ij,ij->i", e, e)
    inv = np.divide(1.0, l2, out=np.zeros_like(l2), where=l2 > 0)
    return _point_seg_dist(p[:, 0:1], p[:, 1:2], a[:, 0], a[:, 1], e[:, 0], e[:, 1], inv)


def nearest_segment_distance(points, seg_a, seg_b, candidates=None, return_index=False):
    """Distance from each point to its nearest segment ("distance to the wall").

    points (K, 2); seg_a/seg_b (M, 2); candidates None or int (K, L) segment
    indices per point (``-1`` padding).  Returns (K,) float64 (``inf`` if a
    point has no valid candidate / there are no segments), and, with
    ``return_index=True``, also the (K,) nearest segment index (``-1`` if none).
    """
    p = _points("points", points)
    a, b = _segments(seg_a, seg_b)
    k, m = p.shape[0], a.shape[0]
    if candidates is None:
        if m == 0:
            d, i = np.full(k, np.inf), np.full(k, -1, dtype=np.intp)
        else:
            dm = segment_distances(p, a, b)
            i = np.argmin(dm, axis=1)
            d = dm[np.arange(k), i]
    else:
        cand = _cands(candidates, k, "point")
        if cand.shape[1] == 0 or m == 0:
            d, i = np.full(k, np.inf), np.full(k, -1, dtype=np.intp)
        else:
            e = b - a
            l2 = np.einsum("ij,ij->i", e, e)
            inv = np.divide(1.0, l2, out=np.zeros_like(l2), where=l2 > 0)
            # trailing sentinel so that index -1 gathers NaN -> +inf
            ext = np.full((5, m + 1), np.nan)
            ext[0, :m], ext[1, :m] = a[:, 0], a[:, 1]
            ext[2, :m], ext[3, :m] = e[:, 0], e[:, 1]
            ext[4, :m] = inv
            g = ext[:, cand]  # (5, K, L)
            dm = _point_seg_dist(p[:, 0:1], p[:, 1:2], g[0], g[1], g[2], g[3], g[4])
            dm[np.isnan(dm)] = np.inf
            j = np.argmin(dm, axis=1)
            d = dm[np.arange(k), j]
            i = np.where(np.isfinite(d), cand[np.arange(k), j], -1)
    return (d, i) if return_index else d


# --------------------------------------------------------------------------
# culling
# --------------------------------------------------------------------------
def _polylines(a, b, breaks, tol):
    """Per-segment polyline start, length and closed flag.

    Polylines are maximal runs of consecutive segments with
    ``seg_b[i] == seg_a[i+1]`` (within ``tol``), additionally split at the
    given ``breaks`` (start indices).  A polyline is closed when its last end
    point equals its first start point.
    """
    m = a.shape[0]
    starts = np.zeros(m, dtype=bool)
    if m:
        starts[0] = True
        gap = np.abs(b[:-1] - a[1:]).max(axis=1) > tol
        starts[1:] = gap
        if breaks is not None:
            br = np.asarray(breaks, dtype=np.intp).ravel()
            br = br[(br > 0) & (br < m)]
            starts[br] = True
    st_idx = np.flatnonzero(starts)
    ends = np.append(st_idx[1:], m)
    pid = np.cumsum(starts) - 1
    pstart = st_idx[pid]
    plen = (ends - st_idx)[pid]
    closed_p = np.abs(b[ends - 1] - a[st_idx]).max(axis=1) <= tol if m else np.zeros(0, bool)
    closed_p &= (ends - st_idx) > 2
    return pid, pstart, plen, closed_p[pid] if m else np.zeros(0, bool)


def _first_hits_sparse(pts, ray_pt, ray_phi, a, b, max_range):
    """Exact first-hit segment of many rays from few origins (build time only).

    Ray ``r`` starts at ``pts[ray_pt[r]]`` in direction ``ray_phi[r]``.
    Instead of testing every (ray, segment) pair, each (origin, segment) pair
    is mapped to the angular interval the segment subtends from the origin;
    only the rays of that origin whose angle falls inside it (binary search in
    the angle-sorted ray list) are intersected.  Work is proportional to the
    number of actual crossings, not rays x segments.  Returns (R,) indices,
    -1 for no hit within ``max_range``.
    """
    two_pi = 2.0 * math.pi
    r_count = ray_pt.size
    out = np.full(r_count, -1, dtype=np.intp)
    if r_count == 0 or a.shape[0] == 0:
        return out
    ph = np.mod(ray_phi, two_pi)
    order = np.lexsort((ph, ray_pt))
    keys = ray_pt[order] * 8.0 + ph[order]  # 2 pi < 8: origins never overlap
    ax, ay = a[:, 0], a[:, 1]
    ex, ey = b[:, 0] - ax, b[:, 1] - ay
    m = a.shape[0]
    origins = np.unique(ray_pt)
    pad = 1e-7  # radians; candidates are verified exactly below
    chunk = max(1, (1 << 20) // m)
    for s in range(0, origins.size, chunk):
        on = origins[s:s + chunk]
        p = pts[on]
        vax = ax - p[:, 0:1]
        vay = ay - p[:, 1:2]
        tha = np.arctan2(vay, vax)
        thb = np.arctan2(vay + ey, vax + ex)
        dlt = np.mod(thb - tha + math.pi, two_pi) - math.pi
        start = np.mod(np.where(dlt >= 0, tha, thb), two_pi) - pad
        stop = start + np.abs(dlt) + 2 * pad
        near = segment_distances(p, a, b)
        on_seg = near <= 1e-9
        start = np.where(on_seg, 0.0, start)
        stop = np.where(on_seg, two_pi, stop)
        ok = near <= max_range
        pi_, mi_ = np.nonzero(ok)
        st_, sp_ = start[pi_, mi_], stop[pi_, mi_]
        base = on[pi_] * 8.0
        # up to three pieces of the (possibly wrapping) interval
        lo_k = np.concatenate([base + np.maximum(st_, 0.0), base + st_ + two_pi, base])
        hi_k = np.concatenate([base + np.minimum(sp_, two_pi), base + two_pi, base + sp_ - two_pi])
        valid_piece = np.concatenate([np.ones(st_.size, bool), st_ < 0, sp_ > two_pi])
        lo = np.searchsorted(keys, lo_k, side="left")
        hi = np.searchsorted(keys, hi_k, side="right")
        cnt = np.where(valid_piece, np.maximum(hi - lo, 0), 0)
        total = int(cnt.sum())
        if total == 0:
            continue
        piece = np.repeat(np.arange(cnt.size), cnt)
        first = np.cumsum(cnt) - cnt
        ridx = order[lo[piece] + (np.arange(total) - first[piece])]
        seg = np.tile(mi_, 3)[piece]
        org = pts[ray_pt[ridx]]
        dx, dy = np.cos(ph[ridx]), np.sin(ph[ridx])
        sex, sey = ex[seg], ey[seg]
        wx, wy = ax[seg] - org[:, 0], ay[seg] - org[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            den = dx * sey - dy * sex
            t = (wx * sey - wy * sex) / den
            u = (wx * dy - wy * dx) / den
        good = (np.abs(u - 0.5) <= _U_HALF) & (t >= -_EPS_T) & (t <= max_range)
        ridx, seg, t = ridx[good], seg[good], t[good]
        # nearest per ray: sort by (ray, t), keep the first of each ray
        o2 = np.lexsort((seg, t, ridx))
        ridx, seg = ridx[o2], seg[o2]
        firsts = np.ones(ridx.size, bool)
        firsts[1:] = ridx[1:] != ridx[:-1]
        out[ridx[firsts]] = seg[firsts]
    return out


class SegmentCuller:
    """Precomputed per-(station, heading bin) candidate segments for static walls.

    Parameters
    ----------
    seg_a, seg_b : (M, 2) wall segments, ordered along polylines.
    station_points : (S, P, 2) sample points of S "stations" -- regions where
        a ray origin can be (e.g. P points across the track at each of S
        centreline points).
    max_range : ray range used at build time (runtime ranges must be <= this).
    n_heading_bins : heading bins over the full circle; bin ``b`` is centred at
        ``b * 2 pi / n`` and a heading is mapped to the nearest centre.
    fan_half_angle : half opening of the fans cast at runtime (rays at
        ``heading + alpha`` with ``|alpha| <= fan_half_angle``).
    pad_neighbours : add segment index neighbours +-k (within the segment's
        polyline, cyclically for closed polylines, clipped for open ones).

    Keyword-only
    ------------
    polyline_breaks : optional start indices of polylines.  Polylines are also
        auto-detected from end-point connectivity (``seg_b[i] == seg_a[i+1]``).
    closed_stations : station ``s-1`` of ``0`` is ``S-1`` (closed track).  If
        False the neighbours are clipped.
    angle_step_deg : direction sampling step of the brute-force build (0.5 deg).
    refine_levels, refine_factor : adaptive refinement (see below).

    Build algorithm
    ---------------
    From every sample point rays are cast (brute force) in ``360 /
    angle_step_deg`` directions.  For each pair of consecutive directions:

    * both first hits on the same polyline: every segment between them along
      the polyline (the shorter way around) is recorded -- while the
      direction sweeps between the two samples the hit point moves
      continuously along the wall, so this closes the gaps at grazing
      incidence, where far segments subtend much less than the sampling step;
    * otherwise (occlusion jump to another wall, or hit -> no hit at the range
      limit) the angular interval is subdivided ``refine_factor`` times,
      recursively ``refine_levels`` times (0.5 deg / 512 by default), and the
      same rule is applied to the refined pairs.

    Every first hit is recorded too.  A record counts for the station of its
    sample point and for both neighbouring stations (s-1, s+1), and for every
    heading bin whose fan window covers its direction.  The window of bin
    ``b`` is the bin's heading range widened on each side by
    ``fan_half_angle`` + half a bin (+ one sampling step).  Finally index
    neighbours +-``pad_neighbours`` are added.  The result is a padded table
    ``(S, n_heading_bins, K)`` of ascending segment indices with ``-1``
    padding, ``K`` = the largest count.

    Exactness / safety margins
    --------------------------
    Culling is exact (identical to brute force) only for ray origins inside
    the sampled regions -- i.e. within the cells spanned by a station's sample
    points and those of its neighbours -- when the caller passes the station
    the origin belongs to (e.g. nearest centreline point), for rays within
    ``fan_half_angle`` of the heading and ranges ``<= max_range``.  Origins
    are continuous but samples are discrete; the margins that absorb this:

    * neighbour stations: an origin assigned to station s lies between the
      sample points of s-1, s, s+1, so what it sees is "interpolated" by what
      those points see (hit points move by about the origin offset);
    * index padding: parallax between a sample point and the real origin
      moves a hit point by a few segments along the same wall;
    * widened angles: half a bin (plus a sample step) covers heading
      quantisation and parallax in direction;
    * gap filling / refinement: handle grazing rays and occlusion edges.

    It is a *conservative heuristic*, not a proof: origins outside the
    sampled corridor (e.g. a car off the track), a wrong station index, wider
    fans or thin features smaller than the sample spacing may miss a segment
    (the result is then a too-long distance, never a too-short one).
    """

    def __init__(self, seg_a, seg_b, station_points, max_range, n_heading_bins=16,
                 fan_half_angle=np.pi / 2, pad_neighbours=2, *, polyline_breaks=None,
                 closed_stations=True, angle_step_deg=0.5, refine_levels=3,
                 refine_factor=8, connect_tol=1e-9):
        a, b = _segments(seg_a, seg_b)
        sp = np.asarray(station_points, dtype=np.float64)
        if sp.ndim != 3 or sp.shape[2] != 2 or sp.shape[0] == 0 or sp.shape[1] == 0:
            raise ValueError(f"station_points must have shape (S, P, 2) with S, P >= 1, got {sp.shape}")
        if int(n_heading_bins) < 1:
            raise ValueError("n_heading_bins must be >= 1")
        if int(pad_neighbours) < 0:
            raise ValueError("pad_neighbours must be >= 0")
        if not angle_step_deg > 0:
            raise ValueError("angle_step_deg must be > 0")
        self.seg_a, self.seg_b = a, b
        self.max_range = _range(max_range)
        self.n_heading_bins = nb = int(n_heading_bins)
        self.fan_half_angle = float(fan_half_angle)
        self.pad_neighbours = int(pad_neighbours)
        self.closed_stations = bool(closed_stations)
        self.bin_scale = nb / (2.0 * math.pi)  # heading (rad) -> heading bin
        self._table = _SegTable(a, b)
        self._ends = np.stack([a[:, 0] + 1j * a[:, 1], b[:, 0] + 1j * b[:, 1]])  # (2, M) complex
        self._fan_lhs = {}  # ray angles -> (A, 2) [sin, -cos] rows (see fan_distances)
        s_count, p_count = sp.shape[:2]
        m = a.shape[0]
        self.n_stations = s_count
        if m == 0:
            self.table = np.full((s_count, nb, 0), -1, dtype=np.intp)
            return

        self._pid, self._pstart, self._plen, self._pclosed = _polylines(a, b, polyline_breaks, connect_tol)
        pts = sp.reshape(-1, 2)
        n_dir = max(8, int(round(360.0 / float(angle_step_deg))))
        step = 2.0 * math.pi / n_dir
        self._recs = []  # list of (point, angle, lo, hi) arrays

        # --- uniform sweep -------------------------------------------------
        phi = np.arange(n_dir) * step
        n_pts = pts.shape[0]
        pt_idx = np.repeat(np.arange(n_pts), n_dir)
        phi_all = np.tile(phi, n_pts)
        hits = _first_hits_sparse(pts, pt_idx, phi_all, a, b, self.max_range).reshape(n_pts, n_dir)
        self._add_hits(pt_idx, phi_all, hits.ravel())
        h_lo, h_hi = hits, np.roll(hits, -1, axis=1)
        jump = self._add_pairs(pt_idx, phi_all, h_lo.ravel(), h_hi.ravel())

        # --- adaptive refinement of occlusion / range-limit jumps ----------
        ip, iphi = pt_idx[jump], phi_all[jump]
        ilo, ihi = h_lo.ravel()[jump], h_hi.ravel()[jump]
        width = step
        f = max(2, int(refine_factor))
        for _ in range(int(refine_levels)):
            if ip.size == 0:
                break
            width /= f
            ks = np.arange(1, f)
            sub_phi = (iphi[:, None] + ks * width).ravel()
            sub_p = np.repeat(ip, f - 1)
            sub_h = _first_hits_sparse(pts, sub_p, sub_phi, a, b, self.max_range)
            seq = np.concatenate([ilo[:, None], sub_h.reshape(-1, f - 1), ihi[:, None]], axis=1)
            self._add_hits(sub_p, sub_phi, sub_h)
            seq_phi = iphi[:, None] + np.arange(f) * width
            pp = np.repeat(ip, f)
            pphi = seq_phi.ravel()
            plo, phi_ = seq[:, :-1].ravel(), seq[:, 1:].ravel()
            jump = self._add_pairs(pp, pphi, plo, phi_)
            ip, iphi, ilo, ihi = pp[jump], pphi[jump], plo[jump], phi_[jump]

        self._build_table(s_count, p_count, step)
        del self._recs

    # -- build helpers ------------------------------------------------------
    def _add_hits(self, p, phi, h):
        keep = h >= 0
        self._recs.append((p[keep], phi[keep], h[keep], h[keep]))

    def _add_pairs(self, p, phi, h1, h2):
        """Record fill ranges for same-polyline pairs; return mask of jump pairs."""
        both = (h1 >= 0) & (h2 >= 0)
        h1c, h2c = np.where(both, h1, 0), np.where(both, h2, 0)
        same = both & (self._pid[h1c] == self._pid[h2c]) & (h1 != h2)
        jump = (h1 != h2) & ~same
        if np.any(same):
            p, phi, x, y = p[same], phi[same], h1[same], h2[same]
            st, ln, cl = self._pstart[x], self._plen[x], self._pclosed[x]
            fwd = np.mod(y - x, ln)  # steps from x forward to y
            use_fwd = fwd <= ln - fwd
            lo = np.where(cl, np.where(use_fwd, x, y), np.minimum(x, y))
            d = np.where(cl, np.where(use_fwd, fwd, ln - fwd), np.abs(y - x))
            end = lo + d  # inclusive, may run past the polyline end (wrap)
            over = end - (st + ln - 1)
            wrap = over > 0
            self._recs.append((p, phi, lo, np.where(wrap, st + ln - 1, end)))
            if np.any(wrap):
                self._recs.append((p[wrap], phi[wrap], st[wrap], st[wrap] + over[wrap] - 1))
        return jump

    def _build_table(self, s_count, p_count, step):
        m = self._table.m
        nb = self.n_heading_bins
        n_sub = 4 * nb
        sub_w = 2.0 * math.pi / n_sub
        p = np.concatenate([r[0] for r in self._recs])
        phi = np.concatenate([r[1] for r in self._recs])
        lo = np.concatenate([r[2] for r in self._recs])
        hi = np.concatenate([r[3] for r in self._recs])
        st = p // p_count
        g = np.floor(np.mod(phi, 2.0 * math.pi) / sub_w).astype(np.intp) % n_sub
        # dedupe (station, subbin, lo, hi)
        key = ((st * n_sub + g) * (m + 1) + lo) * (m + 1) + hi
        key = np.unique(key)
        hi = key % (m + 1)
        key //= m + 1
        lo = key % (m + 1)
        key //= m + 1
        g = key % n_sub
        st = key // n_sub  # sorted by station
        # which sub-bins fall in each heading bin's fan window
        w = 2.0 * math.pi / nb
        reach = w + self.fan_half_angle + step + 0.5 * sub_w
        mids = (np.arange(n_sub) + 0.5) * sub_w
        diff = np.angle(np.exp(1j * (mids[None, :] - np.arange(nb)[:, None] * w)))
        in_win = np.abs(diff) <= reach if reach < math.pi else np.ones((nb, n_sub), bool)
        # segment index neighbours (within polyline)
        k = self.pad_neighbours
        offs = np.arange(-k, k + 1)
        j = np.arange(m)[:, None] + offs
        rel = j - self._pstart[:, None]
        ln = self._plen[:, None]
        nbr = np.where(self._pclosed[:, None], self._pstart[:, None] + np.mod(rel, ln),
                       self._pstart[:, None] + np.clip(rel, 0, ln - 1))

        budget = 1 << 22
        block = max(1, min(s_count, budget // (n_sub * (m + 1))))
        rows, counts = [], []
        for s0 in range(0, s_count, block):
            s1 = min(s_count, s0 + block)
            src = np.arange(s0 - 1, s1 + 1)
            if self.closed_stations:
                src = np.mod(src, s_count)
            else:
                src = np.clip(src, 0, s_count - 1)
            nloc = src.size
            beg = np.searchsorted(st, src, side="left")
            end = np.searchsorted(st, src, side="right")
            sel = np.concatenate([np.arange(x, y) for x, y in zip(beg, end)]).astype(np.intp)
            loc = np.repeat(np.arange(nloc), end - beg)
            base = (loc * n_sub + g[sel]) * (m + 1)
            size = nloc * n_sub * (m + 1)
            acc = np.bincount(base + lo[sel], minlength=size)[:size]
            acc -= np.bincount(base + hi[sel] + 1, minlength=size + 1)[:size]
            mark = np.cumsum(acc.reshape(nloc, n_sub, m + 1), axis=2)[:, :, :m] > 0
            mark = mark[:-2] | mark[1:-1] | mark[2:]  # neighbour stations
            mb = np.empty((s1 - s0, nb, m), dtype=bool)
            for bb in range(nb):
                np.any(mark[:, in_win[bb]], axis=1, out=mb[:, bb])
            mb = mb[:, :, nbr].any(axis=3)
            cnt = mb.sum(axis=2)
            order = np.argsort(~mb, axis=2, kind="stable")[:, :, : max(1, int(cnt.max()))]
            rows.append(order)
            counts.append(cnt)
        kmax = max(int(c.max()) for c in counts)
        table = np.full((s_count, nb, kmax), -1, dtype=np.intp)
        for s0, (order, cnt) in zip(range(0, s_count, block), zip(rows, counts)):
            s1 = s0 + order.shape[0]
            kk = min(kmax, order.shape[2])
            blk = order[:, :, :kk].copy()
            blk[np.arange(kk) >= cnt[:, :, None]] = -1
            table[s0:s1, :, :kk] = blk
        self.table = table
        self.counts = np.concatenate(counts, axis=0)  # (S, n_heading_bins)
        self.counts_positive = bool(self.counts.all())  # every (station, bin) has candidates

    # -- file form ----------------------------------------------------------
    FILE_FORMAT = 1  # version of the file :meth:`save` writes; :meth:`load` reads only this one

    def save(self, file, **extra):
        """Write the built table to ``file`` (a path or a binary file object) as an uncompressed
        ``.npz`` of plain arrays (no objects): the wall segments, the table and the runtime
        parameters, and the caller's ``extra`` arrays beside them (:meth:`load` ignores those).
        :meth:`load` gives a culler that casts the same rays."""
        np.savez(
            file, **extra,
            format=np.array(self.FILE_FORMAT, dtype=np.int64),
            seg_a=self.seg_a, seg_b=self.seg_b, table=self.table.astype(np.int64, copy=False),
            max_range=np.array(self.max_range), fan_half_angle=np.array(self.fan_half_angle),
            n_heading_bins=np.array(self.n_heading_bins, dtype=np.int64),
            pad_neighbours=np.array(self.pad_neighbours, dtype=np.int64),
            closed_stations=np.array(self.closed_stations),
        )

    @classmethod
    def load(cls, file):
        """A culler from a file of :meth:`save`, read with numpy only (``allow_pickle=False``).

        Raises ``ValueError`` for a file that is not such a table (other format version, missing
        or ill-shaped arrays, segment indices out of range); a damaged file raises too (a member's
        CRC-32 does not match: ``zipfile.BadZipFile``, or ``OSError`` / ``EOFError``)."""
        with np.load(file, allow_pickle=False) as data:
            try:
                version = int(data["format"])
                if version != cls.FILE_FORMAT:
                    raise ValueError(f"culler file format {version}, this version reads {cls.FILE_FORMAT}")
                a, b = _segments(data["seg_a"], data["seg_b"])
                table = np.asarray(data["table"]).astype(np.intp, copy=False)
                max_range = _range(float(data["max_range"]))
                fan_half_angle = float(data["fan_half_angle"])
                nb = int(data["n_heading_bins"])
                pad_neighbours = int(data["pad_neighbours"])
                closed_stations = bool(data["closed_stations"])
            except KeyError as error:
                raise ValueError(f"culler file lacks {error}") from None
        m = a.shape[0]
        if table.ndim != 3 or table.shape[0] < 1 or table.shape[1] != nb or nb < 1:
            raise ValueError(f"culler table must have shape (S, {nb}, K), got {table.shape}")
        if table.size and (table.min() < -1 or table.max() >= m):
            raise ValueError(f"culler table holds segment indices outside [-1, {m})")
        valid = table >= 0
        if np.any(valid[:, :, 1:] & ~valid[:, :, :-1]):
            raise ValueError("culler table has candidates after its -1 padding")
        self = cls.__new__(cls)
        self.seg_a, self.seg_b = a, b
        self.max_range = max_range
        self.n_heading_bins = nb
        self.fan_half_angle = fan_half_angle
        self.pad_neighbours = pad_neighbours
        self.closed_stations = closed_stations
        self.bin_scale = nb / (2.0 * math.pi)
        self._table = _SegTable(a, b)
        self._ends = np.stack([a[:, 0] + 1j * a[:, 1], b[:, 0] + 1j * b[:, 1]])
        self._fan_lhs = {}
        self.n_stations = table.shape[0]
        self.table = table
        if m:
            self.counts = valid.sum(axis=2)
            self.counts_positive = bool(self.counts.all())
        return self

    # -- runtime ------------------------------------------------------------
    @property
    def width(self):
        """K, the padded candidate width."""
        return self.table.shape[2]

    def heading_bin(self, heading):
        """(C,) headings (radians) -> (C,) heading bin indices."""
        return np.rint(np.asarray(heading, dtype=np.float64) * self.bin_scale).astype(np.intp) % self.n_heading_bins

    def candidates(self, station_index, heading):
        """station_index (C,) int in [0, S), heading (C,) radians -> (C, K) int, -1 padded.

        Pure indexing.  Station indices are not range-checked (negative
        values wrap like numpy indexing).
        """
        return self.table[station_index, self.heading_bin(heading)]

    def cast_fans(self, origins, headings, ray_angles, station_index, max_range=None, return_index=True):
        """Culled :func:`cast_fans` using the culler's cached segment tables.

        ``max_range`` defaults to (and must not exceed) the build range.
        Returns distances (C, A) and segment indices (C, A) (None with
        ``return_index=False``, which is about twice as fast: see
        :meth:`fan_distances`).
        """
        r = self.max_range if max_range is None else _range(max_range)
        if r > self.max_range * (1 + 1e-12):
            raise ValueError(f"max_range {r} exceeds the culler's build range {self.max_range}")
        o = _points("origins", origins)
        if not return_index and self._table.m:
            h = np.asarray(headings, dtype=np.float64)
            ang = np.asarray(ray_angles, dtype=np.float64)
            st = np.asarray(station_index)
            if h.shape != (o.shape[0],):
                raise ValueError(f"headings must have shape ({o.shape[0]},) to match origins, got {h.shape}")
            if ang.ndim != 1:
                raise ValueError(f"ray_angles must have shape (A,), got {ang.shape}")
            if st.shape != (o.shape[0],):
                raise ValueError("station_index must have shape (C,) matching origins")
            return self.fan_distances(o, h, ang, st, r), None
        dx, dy = _fan_dirs(headings, ray_angles, o.shape[0])
        b = self.heading_bin(headings)
        if b.shape != (o.shape[0],):
            raise ValueError(f"headings must have shape ({o.shape[0]},) to match origins, got {b.shape}")
        kq = int(self.counts[station_index, b].max()) if b.size else 0  # trim padding columns
        cand = self.table[:, :, :kq][station_index, b]
        if cand.shape[0] != o.shape[0]:
            raise ValueError("station_index must have shape (C,) matching origins")
        return _cast_core(o[:, 0], o[:, 1], dx, dy, self._table, r, cand, need_index=return_index)

    def fan_distances(self, o, h, ang, st, max_range):
        """Distances only, (C, A): every fan's own candidates, without padding, in its car frame.

        No argument checks (:meth:`cast_fans` with ``return_index=False`` checks, then calls
        this): ``o`` (C, 2) float64 origins, ``h`` (C,) float64 headings, ``ang`` (A,)
        float64 ray angles, ``st`` (C,) int stations, ``max_range`` <= the build range.

        The candidates of all fans are laid end to end (S = the sum of the fans' counts, not
        C x the largest count) and turned into each fan's frame, where the rays' directions
        ``(cos a, sin a)`` are the same for every fan. With ``w_a, w_b`` the segment's end
        points relative to the origin and ``c_x = cross(w_x, d)``, a ray hits the segment when
        ``c_a c_b <= 0`` (the end points lie on both sides of the ray's line; a shared vertex
        gives both of its segments the same value, so no ray slips through a polyline) and
        ``1 / t = (c_a - c_b) / cross(w_a, w_b) > 0``; the nearest hit is the largest
        ``1 / t``: one segmented ``fmax.reduceat`` over the (A, S) blocks. About 30 numpy
        calls, on about half as many (ray, segment) pairs as the padded (C, A, K) product.
        """
        c = o.shape[0]
        a = ang.shape[0]
        if c == 0 or a == 0:
            return np.full((c, a), max_range)
        bins = np.rint(h * self.bin_scale).astype(np.intp) % self.n_heading_bins
        count = self.counts[st, bins]
        if not self.counts_positive and not count.all():
            # a fan without candidates: reduceat needs non-empty runs; the padded kernel copes
            dist, _ = _cast_core(o[:, 0], o[:, 1], *_fan_dirs(h, ang, c), self._table, max_range,
                                 self.table[st, bins], need_index=False)
            return dist
        if compiled.enabled():
            return self._compiled_fan_distances(o, h, ang, st, max_range)
        key = ang.tobytes()
        lhs = self._fan_lhs.get(key)
        if lhs is None:
            lhs = self._fan_lhs[key] = np.stack([np.sin(ang), -np.cos(ang)], axis=1)  # (A, 2)
        cand = self.table[st, bins]
        sel = cand[cand >= 0]  # fan after fan, ascending within each
        origin = np.ascontiguousarray(o).view(np.complex128)[:, 0]
        # end points relative to the origin, turned by -heading: (2, S) complex, a then b
        z = (self._ends.take(sel, axis=1) - np.repeat(origin, count)) * np.repeat(np.exp(-1j * h), count)
        zf = z.view(np.float64).reshape(2, -1, 2)  # (2, S, [x, y])
        side = np.matmul(lhs, zf.transpose(0, 2, 1))  # (2, A, S): cross(w, d) = wx dy - wy dx
        ca, cb = side[0], side[1]
        cross_ab = zf[0, :, 0] * zf[1, :, 1] - zf[0, :, 1] * zf[1, :, 0]  # cross(w_a, w_b)
        cross_ab[cross_ab == 0.0] = 1e-300  # origin on the segment's line: no 0 * inf below
        straddle = ca * cb
        np.subtract(ca, cb, out=ca)
        ca *= 1.0 / cross_ab  # 1 / t along the ray (< 0: behind)
        np.putmask(ca, straddle > 0.0, 0.0)  # both end points on one side: no hit
        inv_t = np.fmax.reduceat(ca, np.cumsum(count) - count, axis=1).T  # (C, A) largest 1 / t
        dist = np.full((c, a), max_range)
        np.divide(1.0, inv_t, out=dist, where=inv_t * max_range > 1.0)  # hits within range
        np.copyto(dist, 0.0, where=dist < _EPS_T)
        return dist

    def kernel_rays(self, ang):
        """``(sin a, -cos a, ends)`` that :func:`~robo_arena.sim.raycast_kernels.fan_distances_kernel`
        reads for ray angles ``ang``: ``ends`` (M, 4) holds each segment's ``ax, ay, bx, by``."""
        key = ("kernel", ang.tobytes())
        rays = self._fan_lhs.get(key)
        if rays is None:
            ends = np.ascontiguousarray(np.concatenate([self.seg_a, self.seg_b], axis=1))
            rays = self._fan_lhs[key] = (np.sin(ang), -np.cos(ang), ends)
        return rays

    def _compiled_fan_distances(self, o, h, ang, st, max_range):
        """:meth:`fan_distances` by the numba kernel (the same floats)."""
        sin_a, neg_cos_a, ends = self.kernel_rays(ang)
        dist = np.empty((o.shape[0], ang.shape[0]))
        raycast_kernels.fan_distances_kernel(o[:, 0], o[:, 1], h, st, sin_a, neg_cos_a, ends, self.table, self.counts,
                             self.bin_scale, self.n_heading_bins, max_range, _EPS_T, dist)
        return dist


# ------------------------------------------------------------------ round bodies
def ray_circle_distance(origins: np.ndarray, directions: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """(R, C) distance along each unit ray (origins and directions (R, 2)) to each circle of
    ``radius`` at ``centres`` (C, 2): inf if missed, 0 if the ray starts inside."""
    w = origins[:, None, :] - centres[None, :, :]  # (R, C, 2)
    b = np.einsum("rck,rk->rc", w, directions)
    c = np.einsum("rck,rck->rc", w, w) - radius * radius
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((disc >= 0.0) & (t >= 0.0), t, np.inf)
    return np.where(c <= 0.0, 0.0, t)
