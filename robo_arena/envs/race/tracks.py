"""Race tracks as plain data: a closed centreline polyline plus a constant width.

A :class:`Track` is immutable.  Everything the simulation needs is derived
once in ``__post_init__`` and stored as read-only numpy arrays:

* arc length (``length``, ``cumulative``), edge directions (``tangent``,
  ``edge_heading``) and signed vertex curvature (``curvature``);
* the two walls (``left_wall``, ``right_wall``), offset by ``width / 2`` along
  the miter (bisector) normal of each vertex, so every wall edge is parallel
  to its centreline edge at exactly ``width / 2``;
* fast, vectorised queries: :meth:`Track.project` (world points -> arc length,
  signed lateral offset, track heading) and :meth:`Track.point_at`
  (arc length -> position, heading).

Conventions
-----------
* SI units throughout: metres, radians.
* The centreline is closed (the last point is *not* a repeat of the first),
  runs counter-clockwise, and the direction of travel is increasing index.
  Point 0 lies on the start/finish line.
* Edge ``i`` runs from point ``i`` to point ``(i + 1) % N``.
* ``lateral`` is positive to the left of the direction of travel; so
  ``track_pos = lateral / (width / 2)`` is +1 at the left wall and -1 at the
  right wall (the TORCS convention).  For a counter-clockwise track the left
  wall is the inner wall.

Builders
--------
:func:`circuit` (a ~441 m club circuit with an 11 m hairpin), :func:`oval`
(a 1.9 km speedway), ``"kth_circuit"`` and ``"a_speedway"`` (the reconstructions of seed 003's
and seed 000's tracks, in their own modules), :func:`random_track` (procedural, from a numpy
``Generator``) and :func:`make_track` (by name).  Only numpy is needed.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = [
    "TRACK_NAMES",
    "Track",
    "TrackProjection",
    "circuit",
    "make_track",
    "oval",
    "random_track",
]

# --------------------------------------------------------------------------
# Validation constants
# --------------------------------------------------------------------------
MIN_POINTS = 8  # fewest centreline points accepted
MIN_EDGE_LENGTH = 1e-6  # m, shorter edges count as zero-length (repeated points)
RADIUS_MARGIN = 1.2  # min radius of curvature must exceed RADIUS_MARGIN * width / 2
CLOSURE_TOLERANCE = 1e-6  # m, how exactly a built track must close on itself
_INTERSECT_CHUNK = 256  # wall edges per block in the O(M^2) intersection check

# --------------------------------------------------------------------------
# Built-in track designs
# --------------------------------------------------------------------------
CIRCUIT_WIDTH = 10.0  # m, wall to wall
CIRCUIT_SPACING = 1.0  # m, target centreline sample spacing
CIRCUIT_HAIRPIN_RADIUS = 11.0  # m, centreline radius of the 180 deg hairpin
CIRCUIT_HAIRPIN_S = 90.0  # m, arc length from the start line to the hairpin entry

OVAL_LENGTH = 1900.0  # m, lap length
OVAL_STRAIGHT = 450.0  # m, length of each straight
OVAL_RADIUS = (OVAL_LENGTH - 2.0 * OVAL_STRAIGHT) / (2.0 * math.pi)  # m, ~159.15
OVAL_WIDTH = 15.0  # m, wall to wall
OVAL_SPACING = 2.0  # m, target centreline sample spacing

RANDOM_CONTROL_POINTS = (8, 14)  # inclusive range of spline control points
RANDOM_LAP = (400.0, 1200.0)  # m, lap length range
RANDOM_WIDTH = (10.0, 12.0)  # m, width range
RANDOM_SPACING = 2.0  # m, target centreline sample spacing
RANDOM_MIN_RADIUS = 15.0  # m, design minimum radius of curvature (stricter than validity)
RANDOM_MAX_TRIES = 100  # attempts before random_track gives up
RANDOM_RADIUS_MIN_FRACTION = 0.3  # control point radius drawn from [this, 1] x the loop scale
RANDOM_GRID_BEHIND = 80.0  # m, straight-ish track wanted behind the start line
RANDOM_GRID_AHEAD = 20.0  # m, ... and ahead of it
_RANDOM_DENSE_PER_SEGMENT = 200  # spline samples per control segment (arc-length table)


def _wrap_angle(a):
    """Wrap angles (radians) into [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _signed_curvature(points: np.ndarray) -> np.ndarray:
    """Signed curvature (1/m, + = left turn) at each vertex of a closed polyline.

    Uses the circumscribed circle of each vertex and its two neighbours
    (exact for points sampled on a circle): kappa = 2 cross(a, b) / (|a||b||a+b|).
    """
    a = points - np.roll(points, 1, axis=0)  # incoming edge
    b = np.roll(points, -1, axis=0) - points  # outgoing edge
    c = a + b
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    denom = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(denom > 0.0, 2.0 * cross / denom, np.inf)
    return kappa


def _first_crossing(a0, a1, b0, b1, exclude_adjacent: bool):
    """Find a proper crossing between segments a0[i]-a1[i] and b0[j]-b1[j].

    Returns ``(i, j)`` of one crossing or ``None``.  Segments that only touch
    at an end point or are collinear do not count (adjacent edges share
    end points).  With ``exclude_adjacent`` the two sets are the same closed
    polyline and pairs with ``|i - j| <= 1 (mod M)`` are skipped.
    """
    m = len(b0)
    ex, ey = (b1 - b0).T  # (M,)
    for start in range(0, len(a0), _INTERSECT_CHUNK):
        p0 = a0[start : start + _INTERSECT_CHUNK, None, :]  # (C, 1, 2)
        p1 = a1[start : start + _INTERSECT_CHUNK, None, :]
        dx = p1[..., 0] - p0[..., 0]  # (C, 1)
        dy = p1[..., 1] - p0[..., 1]
        # which side of segment j the end points of segment i lie on
        s1 = ex * (p0[..., 1] - b0[:, 1]) - ey * (p0[..., 0] - b0[:, 0])
        s2 = ex * (p1[..., 1] - b0[:, 1]) - ey * (p1[..., 0] - b0[:, 0])
        # which side of segment i the end points of segment j lie on
        s3 = dx * (b0[:, 1] - p0[..., 1]) - dy * (b0[:, 0] - p0[..., 0])
        s4 = dx * (b1[:, 1] - p0[..., 1]) - dy * (b1[:, 0] - p0[..., 0])
        hit = (s1 * s2 < 0.0) & (s3 * s4 < 0.0)
        if exclude_adjacent:
            i = np.arange(start, start + hit.shape[0])[:, None]
            gap = np.abs(i - np.arange(m)[None, :])
            hit &= (gap > 1) & (gap < m - 1)
        if hit.any():
            ci, j = np.argwhere(hit)[0]
            return int(start + ci), int(j)
    return None


def _merge_collinear(loop: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Greedy merge of a closed polyline's edges; returns segment starts and ends."""
    n = len(loop)
    closed = np.concatenate([loop, loop[:1]])
    keep = [0]
    start = 0
    while start < n:
        end = start + 1
        while end < n:
            candidate = end + 1
            chord = closed[candidate] - closed[start]
            length = float(np.hypot(*chord))
            inner = closed[start + 1 : candidate] - closed[start]
            offset = np.abs(inner[:, 0] * chord[1] - inner[:, 1] * chord[0]) / length
            if offset.max() > tolerance:
                break
            end = candidate
        keep.append(end)
        start = end
    vertices = closed[keep]
    return vertices[:-1].copy(), vertices[1:].copy()


class TrackProjection(NamedTuple):
    """Result of :meth:`Track.project` for K query points (all arrays of shape (K,))."""

    index: np.ndarray  # int, index of the nearest centreline edge
    s: np.ndarray  # m, arc length of the nearest centreline point, in [0, length)
    lateral: np.ndarray  # m, signed distance from the centreline, + = left of travel
    heading: np.ndarray  # rad, track direction at that point, in [-pi, pi)
    track_pos: np.ndarray  # lateral / (width / 2): +1 left wall, 0 axis, -1 right wall


@dataclass(frozen=True, eq=False, repr=False)
class Track:
    """A closed race track: a centreline polyline plus a constant width (wall to wall).

    Parameters
    ----------
    name:
        Human-readable name (also part of :attr:`key`).
    centreline:
        (N, 2) points in metres, N >= 8, closed (last point NOT repeated),
        counter-clockwise; point 0 is on the start/finish line and the
        direction of travel is increasing index.
    width:
        Track width in metres, wall to wall.

    Raises
    ------
    ValueError
        If the geometry is invalid: too few / non-finite points, width <= 0,
        zero-length edges, a clockwise loop, a corner tighter than
        ``1.2 * width / 2`` (the walls could not be offset), or walls that
        intersect themselves or each other.

    Derived attributes (read-only arrays)
    -------------------------------------
    length (m), cumulative (N+1,), tangent (N, 2), edge_length (N,),
    edge_heading (N,), curvature (N,) signed 1/m at each vertex (+ = left),
    left_wall / right_wall (N, 2), start_point (2,), start_heading, bounds,
    key.

    Two tracks compare equal (and hash equal) when their :attr:`key` is equal.
    """

    name: str
    centreline: np.ndarray
    width: float

    # ------------------------------------------------------------------ setup
    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        try:
            width = float(self.width)
        except (TypeError, ValueError):
            raise ValueError(f"width must be a number of metres > 0, got {self.width!r}") from None
        if not math.isfinite(width) or width <= 0.0:
            raise ValueError(f"width must be a finite number of metres > 0, got {self.width!r}")
        try:
            pts = np.array(self.centreline, dtype=np.float64, copy=True)
        except (TypeError, ValueError):
            raise ValueError("centreline must be an (N, 2) array of numbers (metres)") from None
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"centreline must have shape (N, 2), got shape {pts.shape}")
        n = pts.shape[0]
        if n < MIN_POINTS:
            raise ValueError(f"centreline must have at least {MIN_POINTS} points, got {n}")
        bad = ~np.isfinite(pts).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"centreline point {i} is not finite ({pts[i].tolist()}); all coordinates must be finite"
            )

        edges = np.roll(pts, -1, axis=0) - pts
        edge_length = np.hypot(edges[:, 0], edges[:, 1])
        short = edge_length <= MIN_EDGE_LENGTH
        if short.any():
            i = int(np.flatnonzero(short)[0])
            hint = " (do not repeat the first point at the end)" if i == n - 1 else ""
            raise ValueError(
                f"centreline edge {i} (point {i} -> {(i + 1) % n}) has length {edge_length[i]:.3g} m; "
                f"edges must be longer than {MIN_EDGE_LENGTH} m{hint}"
            )

        # shoelace signed area: > 0 for counter-clockwise
        area = 0.5 * float(np.sum(pts[:, 0] * edges[:, 1] - pts[:, 1] * edges[:, 0]))
        if area <= 0.0:
            raise ValueError(
                f"centreline must run counter-clockwise (signed area {area:.1f} m^2 <= 0); "
                "reverse the point order, e.g. centreline[::-1] (and rotate it so point 0 is the start)"
            )

        curvature = _signed_curvature(pts)
        radius = 1.0 / np.maximum(np.abs(curvature), 1e-300)
        min_radius = RADIUS_MARGIN * width / 2.0
        i = int(np.argmin(radius))
        if radius[i] <= min_radius:
            raise ValueError(
                f"corner too tight at centreline point {i} {pts[i].round(3).tolist()}: radius of curvature "
                f"{radius[i]:.3f} m, must exceed {RADIUS_MARGIN} * width/2 = {min_radius:.3f} m "
                f"(width={width} m)"
            )

        tangent = edges / edge_length[:, None]
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # left normal of each edge
        # miter normal at vertex i: bisector of the normals of edges i-1 and i,
        # divided by cos(half turn) so each offset edge stays parallel at width/2
        bis = np.roll(normal, 1, axis=0) + normal
        bis /= np.linalg.norm(bis, axis=1)[:, None]
        cos_half = np.sum(bis * normal, axis=1)
        miter = bis / cos_half[:, None]
        half = width / 2.0
        left = pts + half * miter
        right = pts - half * miter

        for wall_name, wall in (("left", left), ("right", right)):
            wedges = np.roll(wall, -1, axis=0) - wall
            flipped = np.sum(wedges * edges, axis=1) <= 0.0
            if flipped.any():
                j = int(np.flatnonzero(flipped)[0])
                raise ValueError(
                    f"{wall_name} wall edge {j} runs backwards (corner too tight for width={width} m "
                    f"near centreline point {j} {pts[j].round(3).tolist()})"
                )
        self._check_walls(left, right, width)

        cumulative = np.concatenate([[0.0], np.cumsum(edge_length)])
        edge_heading = np.arctan2(tangent[:, 1], tangent[:, 0])
        # heading at each vertex: halfway between the adjacent edges' headings
        prev_heading = np.roll(edge_heading, 1)
        vertex_heading = _wrap_angle(prev_heading + 0.5 * _wrap_angle(edge_heading - prev_heading))
        heading_step = _wrap_angle(np.roll(vertex_heading, -1) - vertex_heading)

        walls = np.concatenate([left, right])
        digest = hashlib.sha1(pts.tobytes() + np.float64(width).tobytes()).hexdigest()[:16]

        setattr_ = functools.partial(object.__setattr__, self)
        setattr_("centreline", _readonly(pts))
        setattr_("width", width)
        setattr_("length", float(cumulative[-1]))
        setattr_("cumulative", _readonly(cumulative))
        setattr_("edge_length", _readonly(edge_length))
        setattr_("tangent", _readonly(tangent))
        setattr_("edge_heading", _readonly(edge_heading))
        setattr_("curvature", _readonly(curvature))
        setattr_("left_wall", _readonly(left))
        setattr_("right_wall", _readonly(right))
        setattr_("start_point", _readonly(pts[0].copy()))
        setattr_("start_heading", float(edge_heading[0]))
        setattr_(
            "bounds",
            (
                float(walls[:, 0].min()),
                float(walls[:, 1].min()),
                float(walls[:, 0].max()),
                float(walls[:, 1].max()),
            ),
        )
        setattr_("key", f"{self.name}|w={width!r}|n={n}|{digest}")
        # flat per-edge tables for the vectorised queries
        setattr_("_a", _readonly(pts[:, 0] + 1j * pts[:, 1]))  # edge start points, complex
        setattr_("_d", _readonly(edges[:, 0] + 1j * edges[:, 1]))  # edge vectors, complex
        setattr_("_dn", _readonly((edges[:, 0] - 1j * edges[:, 1]) / edge_length**2))  # conj(d)/|d|^2
        setattr_("_vertex_heading", _readonly(vertex_heading))
        setattr_("_heading_step", _readonly(heading_step))

    def edge_tables(self) -> tuple[np.ndarray, ...]:
        """The flat per-edge tables the vectorised projections read (read-only arrays, one row
        per edge): ``a`` the edge start points and ``d`` the edge vectors (complex), ``dn`` =
        conj(d) / abs(d)**2, the heading at each vertex and its change to the next vertex."""
        return self._a, self._d, self._dn, self._vertex_heading, self._heading_step

    @staticmethod
    def _check_walls(left: np.ndarray, right: np.ndarray, width: float) -> None:
        """Raise ValueError if a wall crosses itself or the other wall."""
        l1, r1 = np.roll(left, -1, axis=0), np.roll(right, -1, axis=0)
        checks = (
            ("left", left, l1, "left", left, l1, True),
            ("right", right, r1, "right", right, r1, True),
            ("left", left, l1, "right", right, r1, False),
        )
        for na, a0, a1, nb, b0, b1, same in checks:
            hit = _first_crossing(a0, a1, b0, b1, exclude_adjacent=same)
            if hit is not None:
                i, j = hit
                raise ValueError(
                    f"walls intersect: {na} wall edge {i} crosses {nb} wall edge {j} near "
                    f"{a0[i].round(2).tolist()} (width={width} m); the track passes too close "
                    "to itself or loops over itself"
                )

    # -------------------------------------------------------------- identity
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Track):
            return NotImplemented
        return self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)

    def __repr__(self) -> str:
        return (
            f"Track(name={self.name!r}, points={len(self.centreline)}, "
            f"length={self.length:.1f} m, width={self.width:g} m)"
        )

    # --------------------------------------------------------------- queries
    @property
    def num_points(self) -> int:
        """Number of centreline points (= number of edges) N."""
        return len(self.centreline)

    def wall_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Wall edges as segment end points ``(a, b)``, each (2N, 2).

        Rows 0..N-1 are the left wall edges (``left_wall[i] -> left_wall[i+1]``),
        rows N..2N-1 the right wall edges; both walls are closed.
        """
        a = np.concatenate([self.left_wall, self.right_wall])
        b = np.concatenate([np.roll(self.left_wall, -1, axis=0), np.roll(self.right_wall, -1, axis=0)])
        return a, b

    def simplified_wall_segments(self, tolerance: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
        """Wall edges with collinear runs merged: ``(a, b)``, each (M, 2), M <= 2N.

        Consecutive wall edges are merged into one segment as long as every skipped wall
        vertex lies within ``tolerance`` metres of it, so straights become single segments
        while curves keep their sampling. These are the walls the simulation collides with
        and senses; fewer, longer segments make ray casting cheaper. Left wall first.
        """
        cache = self.__dict__.setdefault("_simplified_walls", {})
        if tolerance not in cache:
            parts = [_merge_collinear(wall, tolerance) for wall in (self.left_wall, self.right_wall)]
            a = np.concatenate([p for p, _ in parts])
            b = np.concatenate([q for _, q in parts])
            a.setflags(write=False)
            b.setflags(write=False)
            cache[tolerance] = (a, b)
        return cache[tolerance]

    def _heading_on_edge(self, index: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Track heading at fraction t in [0, 1] along edge ``index``.

        Linearly interpolated between the vertex headings (each vertex takes the
        mean of its two edges' headings), so it is continuous along the track
        and equals the edge heading on straights.
        """
        return _wrap_angle(self._vertex_heading[index] + t * self._heading_step[index])

    def project(self, points, hint=None, window: int = 20) -> TrackProjection:
        """Project world points onto the centreline.

        Parameters
        ----------
        points:
            (K, 2) positions in metres (a single (2,) point is treated as K=1).
        hint:
            Optional (K,) int edge indices (e.g. the previous step's ``index``;
            a scalar is broadcast).  If given, only edges within ``±window``
            (mod N) of the hint are searched, which makes the call cost
            O(K * window) instead of O(K * N).  The hint only restricts the
            search to the local stretch of track: where the nearest edge found
            is on the rim of the window (the point moved further than
            ``window`` edges) that point falls back to a full search, so a
            stale hint costs time, never correctness.  A point close to two
            parts of the track (e.g. both straights beside a hairpin) keeps
            to the part around its hint.
        window:
            Half-width of the search window in edges (int >= 0).

        Returns
        -------
        TrackProjection
            ``index`` (edge of the nearest centreline point, distance measured
            to the segments with clamped projection), ``s`` in [0, length),
            ``lateral`` (signed distance to the nearest centreline point,
            + = left), ``heading`` (track direction, interpolated along the
            edge between the vertex headings, each the mean of its two edges'
            headings; equals the edge heading on straights) and
            ``track_pos = lateral / (width/2)``.  A point exactly on vertex i
            is reported on edge i at t = 0.
        """
        q = np.asarray(points, dtype=np.float64)
        if q.ndim == 1:
            q = q.reshape(1, -1)
        if q.ndim != 2 or q.shape[1] != 2:
            raise ValueError(f"points must have shape (K, 2), got shape {np.shape(points)}")
        n = len(self._a)
        k = q.shape[0]
        if hint is None:
            idx = np.broadcast_to(np.arange(n), (k, n))
        else:
            if isinstance(window, (bool, np.bool_)) or not isinstance(window, (int, np.integer)) or window < 0:
                raise ValueError(f"window must be an int >= 0, got {window!r}")
            h = np.asarray(hint)
            if h.dtype.kind not in "iu":
                raise ValueError(f"hint must be integer edge indices, got dtype {h.dtype}")
            if h.ndim == 0:
                h = np.full(k, int(h))
            elif h.shape != (k,):
                raise ValueError(f"hint must have shape ({k},) to match points, got shape {h.shape}")
            if 2 * window + 1 >= n:
                idx = np.broadcast_to(np.arange(n), (k, n))
            else:
                idx = h[:, None] + np.arange(-window, window + 1)  # (K, 2W+1)
                idx %= n
        if not np.isfinite(q).all():
            raise ValueError("points must be finite positions in metres")

        # complex arithmetic keeps the number of numpy calls (the real cost at K <= 16) low
        z = np.ascontiguousarray(q).view(np.complex128)  # (K, 1) points as x + iy
        r = z - self._a[idx]  # (K, E) edge start -> query point
        dn = self._dn[idx]  # conj(edge vector) / |edge|^2
        t = (r * dn).real  # projection parameter along each edge
        t = np.minimum(np.maximum(t, 0.0), 1.0)  # clamp onto the segment
        e = r - t * self._d[idx]  # nearest point on the segment -> query point
        rows = np.arange(k)
        col = np.abs(e).argmin(axis=1)
        rim = None
        if hint is not None and idx.shape[1] < n:
            # nearest edge on the window's rim: the true nearest may lie outside
            rim = (col == 0) | (col == idx.shape[1] - 1)
        best = idx[rows, col]
        tb = t[rows, col]
        eb = e[rows, col]
        side = (eb * dn[rows, col]).imag  # sign of cross(edge, offset): > 0 left of travel
        at_end = tb >= 1.0
        if at_end.any():  # a point nearest to vertex i+1 is reported on edge i+1 at t = 0
            best = np.where(at_end, best + 1, best) % n
            tb = np.where(at_end, 0.0, tb)
        lateral = np.copysign(np.abs(eb), side)
        s = self.cumulative[best] + tb * self.edge_length[best]
        s[s >= self.length] -= self.length
        heading = self._heading_on_edge(best, tb)
        result = TrackProjection(
            index=best,
            s=s,
            lateral=lateral,
            heading=heading,
            track_pos=lateral / (0.5 * self.width),
        )
        if rim is not None and rim.any():
            for field, exact in zip(result, self.project(q[rim])):  # full search for those
                field[rim] = exact
        return result

    def project_near(self, points: np.ndarray, hint: np.ndarray, window: int) -> TrackProjection:
        """``project(points, hint, window)`` without its argument checks: the simulation's
        per-step call, on its own finite float64 (K, 2) positions and (K,) int edge indices.

        The same arithmetic (so the same result, bit for bit) with a few numpy calls fewer:
        the window's offsets are cached and the winners are picked with one flat index.
        """
        n = len(self._a)
        width = 2 * window + 1
        if window < 1 or width >= n:
            return self.project(points, hint, window)
        near = self.__dict__.get("_near")
        if near is None:
            along = np.stack([self.cumulative[:-1], self.edge_length, self._vertex_heading, self._heading_step])
            near = {"along": along}
            object.__setattr__(self, "_near", near)
        k = len(points)
        offsets = near.get((k, window))
        if offsets is None:
            offsets = near[(k, window)] = (np.arange(-window, window + 1), np.arange(k) * width)
        columns, row_starts = offsets
        idx = hint[:, None] + columns  # (K, 2W+1)
        idx %= n
        z = np.ascontiguousarray(points).view(np.complex128)  # (K, 1) points as x + iy
        r = z - self._a[idx]  # edge start -> query point
        dn = self._dn[idx]  # conj(edge vector) / |edge|^2
        t = (r * dn).real  # projection parameter along each edge
        t = np.minimum(np.maximum(t, 0.0), 1.0)  # clamp onto the segment
        e = r - t * self._d[idx]  # nearest point on the segment -> query point
        col = np.abs(e).argmin(axis=1)
        flat = row_starts + col
        best = idx.take(flat)
        tb = t.take(flat)
        eb = e.take(flat)
        side = (eb * dn.take(flat)).imag  # sign of cross(edge, offset): > 0 left of travel
        at_end = tb >= 1.0
        if at_end.any():  # a point nearest to vertex i+1 is reported on edge i+1 at t = 0
            best = np.where(at_end, best + 1, best) % n
            tb = np.where(at_end, 0.0, tb)
        lateral = np.copysign(np.abs(eb), side)
        start, length, vertex_heading, heading_step = near["along"][:, best]
        s = start + tb * length
        s[s >= self.length] -= self.length
        heading = _wrap_angle(vertex_heading + tb * heading_step)  # _heading_on_edge(best, tb)
        result = TrackProjection(index=best, s=s, lateral=lateral, heading=heading, track_pos=lateral / (0.5 * self.width))
        rim = col % (width - 1) == 0  # nearest edge on the window's rim: the true nearest may lie outside
        if rim.any():
            for field, exact in zip(result, self.project(np.asarray(points)[rim])):  # full search for those
                field[rim] = exact
        return result

    def point_at(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Centreline positions and headings at arc lengths ``s`` (metres, taken mod length).

        ``s`` may be a scalar or any 1-D array of K values.  Returns ((K, 2)
        positions, (K,) headings in [-pi, pi)); the heading is the same
        interpolated track heading that :meth:`project` reports.
        """
        s = np.atleast_1d(np.asarray(s, dtype=np.float64))
        if s.ndim != 1:
            raise ValueError(f"s must be a scalar or a 1-D array of arc lengths, got shape {s.shape}")
        if not np.isfinite(s).all():
            raise ValueError("s must be finite arc lengths in metres")
        s = np.mod(s, self.length)
        n = len(self._a)
        idx = np.clip(np.searchsorted(self.cumulative, s, side="right") - 1, 0, n - 1)
        t = np.clip((s - self.cumulative[idx]) / self.edge_length[idx], 0.0, 1.0)
        z = self._a[idx] + t * self._d[idx]
        pos = np.stack([z.real, z.imag], axis=1)
        return pos, self._heading_on_edge(idx, t)


# --------------------------------------------------------------------------
# Builders
# --------------------------------------------------------------------------
class _Turtle:
    """Tiny path builder: straight and constant-radius arc pieces, sampled densely."""

    def __init__(self, spacing: float, x: float = 0.0, y: float = 0.0, heading: float = 0.0):
        self.spacing = spacing  # m, target distance between samples
        self.x, self.y, self.heading = x, y, heading
        self.points = [(x, y)]

    def straight(self, length: float) -> None:
        if length <= 0.0:
            raise ValueError(f"straight length must be > 0 m, got {length}")
        n = max(1, math.ceil(length / self.spacing))
        d = np.linspace(0.0, length, n + 1)[1:]
        c, s = math.cos(self.heading), math.sin(self.heading)
        self.points.extend(zip(self.x + d * c, self.y + d * s))
        self.x += length * c
        self.y += length * s

    def arc(self, radius: float, angle: float) -> None:
        """Arc of centreline ``radius`` (m) turning by ``angle`` (rad, + = left)."""
        if radius <= 0.0 or angle == 0.0:
            raise ValueError(f"arc needs radius > 0 and angle != 0, got {radius}, {angle}")
        n = max(1, math.ceil(radius * abs(angle) / self.spacing))
        side = 1.0 if angle > 0 else -1.0
        # centre of the turn is on the turning side
        cx = self.x - side * radius * math.sin(self.heading)
        cy = self.y + side * radius * math.cos(self.heading)
        phi0 = math.atan2(self.y - cy, self.x - cx)
        phi = phi0 + np.linspace(0.0, angle, n + 1)[1:]
        self.points.extend(zip(cx + radius * np.cos(phi), cy + radius * np.sin(phi)))
        self.x = cx + radius * math.cos(phi0 + angle)
        self.y = cy + radius * math.sin(phi0 + angle)
        self.heading += angle

    def closed_points(self) -> np.ndarray:
        """The sampled loop without its repeated end point; checks exact closure."""
        pts = np.asarray(self.points, dtype=np.float64)
        gap = float(np.hypot(*(pts[-1] - pts[0])))
        if gap > CLOSURE_TOLERANCE:
            raise RuntimeError(f"track design does not close: end is {gap:.3g} m from the start")
        return pts[:-1]


@functools.lru_cache(maxsize=None)
def circuit() -> Track:
    """A small walled club circuit, lap ~441 m, width 10 m.

    Layout (counter-clockwise, start line heading +x at the origin):

    * start line 25 m into the 115 m main straight (the grid sits on the
      25 m of straight and the gentle R30 left-hander behind it);
    * at s = 90 m: a 180 deg left **hairpin** of centreline radius 11 m
      (max cornering speed ~ sqrt(1.5 * 9.81 * 11) ~ 12.7 m/s);
    * 30 m straight, R20 right-hander (90 deg), 20 m, R30 left (90 deg),
      40 m back straight, R25 left (90 deg), 37 m, R30 left (90 deg) onto the
      main straight.

    The last straight and the final 25 m are solved so the loop closes exactly.
    """
    t = _Turtle(CIRCUIT_SPACING)
    t.straight(CIRCUIT_HAIRPIN_S)
    t.arc(CIRCUIT_HAIRPIN_RADIUS, math.pi)  # the hairpin
    t.straight(30.0)
    t.arc(20.0, -math.pi / 2)
    t.straight(20.0)
    t.arc(30.0, math.pi / 2)
    t.straight(40.0)
    t.arc(25.0, math.pi / 2)
    # close: straight `a` (heading -y), R30 left 90 deg (displacement +30, -30),
    # straight `b` (heading +x) back to the origin.
    closing_radius = 30.0
    a = t.y - closing_radius
    b = -(t.x + closing_radius)
    if a <= 0.0 or b <= 0.0:
        raise RuntimeError(f"circuit design cannot close (a={a:.3f} m, b={b:.3f} m)")
    t.straight(a)
    t.arc(closing_radius, math.pi / 2)
    t.straight(b)
    return Track("circuit", t.closed_points(), CIRCUIT_WIDTH)


@functools.lru_cache(maxsize=None)
def oval() -> Track:
    """A 1.9 km flat speedway (seed 000's A-Speedway), width 15 m.

    Two 450 m straights joined by two 180 deg turns of radius
    (1900 - 900) / (2 pi) ~ 159.15 m; the start line is in the middle of the
    bottom straight, heading +x.
    """
    t = _Turtle(OVAL_SPACING)
    t.straight(OVAL_STRAIGHT / 2)
    t.arc(OVAL_RADIUS, math.pi)
    t.straight(OVAL_STRAIGHT)
    t.arc(OVAL_RADIUS, math.pi)
    t.straight(OVAL_STRAIGHT / 2)
    return Track("oval", t.closed_points(), OVAL_WIDTH)


def _periodic_bspline(ctrl: np.ndarray, samples_per_segment: int) -> np.ndarray:
    """Sample a closed uniform cubic B-spline (C2-smooth) with the given control points."""
    k = len(ctrl)
    u = np.arange(samples_per_segment) / samples_per_segment
    b0 = (1 - u) ** 3 / 6
    b1 = (3 * u**3 - 6 * u**2 + 4) / 6
    b2 = (-3 * u**3 + 3 * u**2 + 3 * u + 1) / 6
    b3 = u**3 / 6
    seg = np.arange(k)[:, None]
    p = lambda off: ctrl[(seg + off) % k]  # noqa: E731  (K, 1, 2)
    out = (
        b0[None, :, None] * p(-1)
        + b1[None, :, None] * p(0)
        + b2[None, :, None] * p(1)
        + b3[None, :, None] * p(2)
    )
    return out.reshape(-1, 2)


def _resample_closed(dense: np.ndarray, n: int) -> np.ndarray:
    """Resample a dense closed polyline at n points evenly spaced in arc length."""
    loop = np.vstack([dense, dense[:1]])
    seg = np.hypot(*np.diff(loop, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.arange(n) * (cum[-1] / n)
    return np.stack([np.interp(target, cum, loop[:, 0]), np.interp(target, cum, loop[:, 1])], axis=1)


def _check_range(name: str, value, lo_min: float, integer: bool = False) -> tuple:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}") from None
    if integer and not all(isinstance(v, (int, np.integer)) for v in (lo, hi)):
        raise ValueError(f"{name} must be a pair of ints, got {value!r}")
    if not (math.isfinite(lo) and math.isfinite(hi) and lo_min <= lo <= hi):
        raise ValueError(f"{name} must satisfy {lo_min} <= low <= high (finite), got {value!r}")
    return lo, hi


def random_track(
    rng: np.random.Generator,
    *,
    control_points: tuple[int, int] = RANDOM_CONTROL_POINTS,
    lap: tuple[float, float] = RANDOM_LAP,
    width: tuple[float, float] = RANDOM_WIDTH,
    spacing: float = RANDOM_SPACING,
    min_radius: float = RANDOM_MIN_RADIUS,
    max_tries: int = RANDOM_MAX_TRIES,
    name: str = "random",
) -> Track:
    """A procedural closed track drawn from ``rng`` (deterministic for a given generator state).

    Each attempt draws K control points (K in ``control_points``) at jittered
    polar angles and random radii around the origin, smooths them with a
    closed cubic B-spline, scales the loop to a lap length drawn from ``lap``
    (m) and resamples it every ~``spacing`` m; the width is drawn from
    ``width`` (m).  Attempts whose minimum radius of curvature is below
    ``min_radius`` (m) or that fail :class:`Track` validation (e.g. the walls
    touch) are rejected.  Point 0 is put where the ``RANDOM_GRID_BEHIND`` m
    behind and ``RANDOM_GRID_AHEAD`` m ahead are straightest, for the grid.

    Raises RuntimeError after ``max_tries`` rejected attempts.
    """
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        rng = np.random.default_rng(int(rng))
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (or an int seed), got {type(rng).__name__}")
    k_lo, k_hi = _check_range("control_points", control_points, 4, integer=True)
    lap_lo, lap_hi = _check_range("lap", lap, 1e-9)
    w_lo, w_hi = _check_range("width", width, 1e-9)
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be a finite number of metres > 0, got {spacing!r}")
    if not (isinstance(min_radius, (int, float)) and math.isfinite(min_radius) and min_radius >= 0):
        raise ValueError(f"min_radius must be a finite number of metres >= 0, got {min_radius!r}")
    if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or max_tries < 1:
        raise ValueError(f"max_tries must be an int >= 1, got {max_tries!r}")

    last_reason = "none"
    for _ in range(int(max_tries)):
        k = int(rng.integers(k_lo, k_hi + 1))
        step = 2.0 * np.pi / k
        theta = rng.uniform(0.0, 2.0 * np.pi) + step * (np.arange(k) + rng.uniform(-0.3, 0.3, k))
        radii = rng.uniform(RANDOM_RADIUS_MIN_FRACTION, 1.0, k)
        lap_len = float(rng.uniform(lap_lo, lap_hi))
        w = float(rng.uniform(w_lo, w_hi))
        ctrl = np.stack([radii * np.cos(theta), radii * np.sin(theta)], axis=1)

        dense = _periodic_bspline(ctrl, _RANDOM_DENSE_PER_SEGMENT)
        n = max(MIN_POINTS, int(round(lap_len / spacing)))
        pts = _resample_closed(dense, n)
        pts *= lap_len / float(np.sum(np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)))

        kappa = np.abs(_signed_curvature(pts))
        if 1.0 / kappa.max() < min_radius:
            last_reason = f"min radius {1.0 / kappa.max():.1f} m < min_radius={min_radius} m"
            continue
        # start line where the grid area is straightest (smallest max curvature)
        ds = lap_len / n
        behind = int(math.ceil(RANDOM_GRID_BEHIND / ds))
        ahead = int(math.ceil(RANDOM_GRID_AHEAD / ds))
        offsets = np.arange(-behind, ahead + 1)
        window_max = kappa[(np.arange(n)[:, None] + offsets) % n].max(axis=1)
        pts = np.roll(pts, -int(np.argmin(window_max)), axis=0)
        try:
            return Track(name, pts, w)
        except ValueError as exc:
            last_reason = str(exc)
    raise RuntimeError(
        f"random_track: no valid track after max_tries={max_tries} attempts (last rejection: {last_reason})"
    )


TRACK_NAMES = ("circuit", "oval", "random", "kth_circuit", "a_speedway")


def make_track(name, rng: np.random.Generator | None = None) -> Track:
    """Build a track by name.

    ``name`` is one of :data:`TRACK_NAMES` or a :class:`Track` (returned as is,
    so users can plug in their own geometry).  ``"circuit"`` and ``"oval"``
    ignore ``rng`` and return cached instances; ``"random"`` requires ``rng``
    (a numpy Generator or int seed) and calls :func:`random_track`.
    """
    if isinstance(name, Track):
        return name
    if name == "circuit":
        return circuit()
    if name == "oval":
        return oval()
    if name == "kth_circuit":  # seed 003's circuit, reconstructed (its own module)
        from robo_arena.envs.race.kth_circuit import kth_circuit

        return kth_circuit()
    if name == "a_speedway":  # seed 000's A-Speedway, reconstructed (its own module)
        from robo_arena.envs.race.a_speedway import a_speedway

        return a_speedway()
    if name == "random":
        if rng is None:
            raise ValueError("rng must be a numpy.random.Generator (or int seed) for track 'random', got None")
        return random_track(rng)
    raise ValueError(f"unknown track name {name!r}; allowed: {', '.join(TRACK_NAMES)} or a Track instance")
