"""The floor of rover_v0: a black line with two routes, boxes, a beacon and a reward zone (seed 002).

Coordinates are metres, the origin at the lower-left inner corner of the walled floor
(``SIZE`` = 1.4 m x 1.8 m), y up. The line is data: two polylines that share the start
segment, made from waypoints whose corners are rounded with arcs of ``FILLET`` radius:

* **start segment**: x = 0.65 from y = 0.04 up to the **junction** J = (0.65, 0.60); the
  rovers queue on it (13 cm apart), facing north (+y);
* **route A** (left, seed 002 Fig. 1): J, 45 degrees to the north-west to x = 0.45, north
  along x = 0.45 to y = 1.45, then north-east into the **reward zone** G = (0.65, 1.65);
* **route B** (right, Fig. 2): J, 45 degrees to the north-east to x = 1.0, north along
  x = 1.0 to y = 1.40, then north-west into G. From the junction, route A is 1.20 m of line
  and route B 1.36 m (11 % longer).

The zone is a disc of ``GOAL_RADIUS`` around G where both routes end. The beacon is a lamp set
into the floor at ``BEACON`` = (0.45, 0.30), left of the start segment (not an obstacle: the
robots never come near it). ``boxes="default"`` puts one box on the straight part of each
route (our reading of seed 002's figures: the text gives no coordinates). The line is 3 cm
wide, so that all three e-puck ground sensors (1 cm apart) are on black over its middle.

:class:`Floor` answers the geometric questions the simulation asks every step, for all rovers
at once: the reflectance under the ground sensors, which branch a point lies on, and how far
along a route a point is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robo_arena.sim.robots import rectangle_clearance, square_corners

SIZE = (1.4, 1.8)  # m, inner width and height of the walled floor
LINE_WIDTH = 0.03  # m
EDGE_BLUR = 0.004  # m, width of a ground sensor's spot: the reading ramps over it at the line's edge
FILLET = 0.1  # m, radius of the arcs that round the line's corners
ARC_STEP = math.radians(10.0)  # angle per polyline segment along an arc (0.4 mm from the true arc)
START = (0.65, 0.04)
JUNCTION = (0.65, 0.60)
GOAL = (0.65, 1.65)
GOAL_RADIUS = 0.08  # m, a rover whose centre is this close to GOAL has reached the zone
ROUTE_WAYPOINTS = {
    "A": ((0.45, 0.80), (0.45, 1.45)),
    "B": ((1.00, 0.95), (1.00, 1.40)),
}
DEFAULT_BOXES = ((0.45, 1.10), (1.00, 1.15))  # box centres: one on each route's straight part
BEACON = (0.45, 0.30)
START_SPACING = 0.13  # m between the centres of queued rovers
FRONT_START_Y = 0.47  # m, y of the first rover (rover_0) on the start segment
BRANCH_PART = (0.25, 0.55)  # m after the split: the part of each route whose line tells which way a rover turned
ROUTE_CORRIDOR = 0.06  # m: a rover this close to a branch's own part of the line is on that branch
WALL_CLEARANCE = 0.02  # m kept free between a box and the walls


def rounded_polyline(points, radius: float, arc_step: float = ARC_STEP) -> np.ndarray:
    """(K, 2) polyline through ``points`` with every interior corner replaced by a circular arc."""
    p = np.asarray(points, dtype=np.float64)
    out = [p[0]]
    for prev, corner, nxt in zip(p[:-2], p[1:-1], p[2:]):
        u = (corner - prev) / np.linalg.norm(corner - prev)
        w = (nxt - corner) / np.linalg.norm(nxt - corner)
        turn = math.atan2(u[0] * w[1] - u[1] * w[0], float(u @ w))  # > 0: a left turn
        if abs(turn) < 1e-9:
            out.append(corner)
            continue
        t1 = corner - radius * math.tan(0.5 * abs(turn)) * u
        side = np.array([-u[1], u[0]]) * math.copysign(1.0, turn)  # towards the arc's centre
        centre = t1 + radius * side
        start = math.atan2(t1[1] - centre[1], t1[0] - centre[0])
        k = max(1, math.ceil(abs(turn) / arc_step))
        angles = start + np.linspace(0.0, turn, k + 1)
        out.extend(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)]))
    out.append(p[-1])
    return np.array(out)


@dataclass(frozen=True)
class Polyline:
    """A polyline's points (K, 2) and the arclength at each point (K,)."""

    points: np.ndarray

    @property
    def arclength(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.points, axis=0).T))])

    @property
    def length(self) -> float:
        return float(self.arclength[-1])


@dataclass
class LineQuery:
    """Where some points lie relative to the line, from one distance computation.

    ``reflectance`` (G,) under the ground-sensor points; for the robot centres: ``branch`` (C,)
    (0 none, 1 route A's own part, 2 route B's) and ``progress`` (C,) metres along ``route``.
    """

    reflectance: np.ndarray
    branch: np.ndarray
    progress: np.ndarray


class Floor:
    """Line, routes, zone, beacon and boxes of one configuration (static: built once per env)."""

    def __init__(self, box_centres, box_size: float):
        self.size = SIZE
        self.routes = {
            name: Polyline(rounded_polyline((START, JUNCTION, *waypoints, GOAL), FILLET))
            for name, waypoints in ROUTE_WAYPOINTS.items()
        }
        a, b = self.routes["A"].points, self.routes["B"].points
        shared = int(np.argmax(np.any(a[: len(b)] != b[: len(a)], axis=1)))  # first point that differs
        self.split_s = float(self.routes["A"].arclength[shared - 1])
        # Break each route's line where its own part begins and ends, so that whole segments are in or out.
        for name, route in self.routes.items():
            cuts = (self.split_s + BRANCH_PART[0], self.split_s + BRANCH_PART[1])
            self.routes[name] = Polyline(_insert_points(route, cuts))
        a, b = self.routes["A"].points, self.routes["B"].points
        # The line is the union of both routes' segments, the shared part once, laid out as
        # [B's own | shared | A's own] so that each route, and each branch, is one slice.
        n_b, n_shared = len(b) - shared, shared - 1
        self.seg_a = np.concatenate([b[shared - 1 : -1], a[: shared - 1], a[shared - 1 : -1]])
        self.seg_b = np.concatenate([b[shared:], a[1:shared], a[shared:]])
        self.slices = {"A": slice(n_b, len(self.seg_a)), "B": slice(0, n_b + n_shared)}
        s_a, s_b = self.routes["A"].arclength, self.routes["B"].arclength
        self.seg_start_s = {"A": s_a[:-1], "B": np.concatenate([s_b[shared - 1 : -1], s_b[: shared - 1]])}
        e = self.seg_b - self.seg_a
        self.ax, self.ay, self.ex, self.ey = (np.ascontiguousarray(v) for v in (*self.seg_a.T, *e.T))
        self.inv_l2 = 1.0 / (e**2).sum(axis=1)
        self.seg_length = np.sqrt((e**2).sum(axis=1))
        self.branch_slices = {}
        for name, route in self.routes.items():
            columns = np.arange(len(self.seg_a))[self.slices[name]]
            start_s = self.seg_start_s[name]
            mid = start_s + 0.5 * self.seg_length[columns]
            own = np.flatnonzero((mid > self.split_s + BRANCH_PART[0]) & (mid < self.split_s + BRANCH_PART[1]))
            self.branch_slices[name] = slice(int(columns[own[0]]), int(columns[own[-1]]) + 1)
        self.goal = np.array(GOAL)
        self.beacon = np.array(BEACON)
        self.box_size = float(box_size)
        self.box_centres = np.asarray(box_centres, dtype=np.float64).reshape(-1, 2)
        self._check_boxes()
        half = 0.5 * self.box_size
        self.boxes = np.column_stack([self.box_centres - half, self.box_centres + half])  # (k, 4)

    def _check_boxes(self) -> None:
        half, (w, h) = 0.5 * self.box_size, self.size
        low, high = half + WALL_CLEARANCE, np.array([w, h]) - half - WALL_CLEARANCE
        for c in self.box_centres:
            if not ((c >= low).all() and (c <= high).all()):
                raise ValueError(
                    f"boxes: a box of side {self.box_size} m centred at {tuple(c)} does not fit on the floor; "
                    f"allowed: x in [{low:.3f}, {high[0]:.3f}], y in [{low:.3f}, {high[1]:.3f}]"
                )
            if np.hypot(*(c - self.goal)) < GOAL_RADIUS + half * math.sqrt(2.0):
                raise ValueError(f"boxes: a box centred at {tuple(c)} overlaps the reward zone around {GOAL}")

    # --------------------------------------------------------------- geometry
    def wall_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """End points (M, 2), (M, 2) of the wall faces and box edges, for the ray caster."""
        quads = [square_corners(0.0, 0.0, *self.size)] + [square_corners(*box) for box in self.boxes]
        corners = np.stack(quads)
        return corners.reshape(-1, 2), np.roll(corners, -1, axis=1).reshape(-1, 2)

    def box_corners(self) -> np.ndarray:
        """(k, 4, 2) corners of the boxes (counter-clockwise)."""
        return np.stack([square_corners(*box) for box in self.boxes]) if len(self.boxes) else np.zeros((0, 4, 2))

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """(K,) metres from each point to the nearest wall or box surface (< 0 inside a box)."""
        return rectangle_clearance(points, *self.size, self.boxes)

    # ---------------------------------------------------------------- queries
    def _distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Squared distance (K, M) from each point to each line segment, and the position (K, M)
        in [0, 1] of the nearest point along the segment."""
        wx = points[:, 0:1] - self.ax
        wy = points[:, 1:2] - self.ay
        along = (wx * self.ex + wy * self.ey) * self.inv_l2
        np.clip(along, 0.0, 1.0, out=along)
        wx -= along * self.ex
        wy -= along * self.ey
        return wx * wx + wy * wy, along

    def reflectance(self, points: np.ndarray) -> np.ndarray:
        """(K,) floor reflectance under each point: 0 on the black line, 1 on the white floor,
        a linear ramp over ``EDGE_BLUR`` across the line's edge."""
        return self._reflectance(self._distances(points)[0])

    @staticmethod
    def _reflectance(d2: np.ndarray) -> np.ndarray:
        return np.clip((np.sqrt(d2.min(axis=1)) - 0.5 * LINE_WIDTH) * (1.0 / EDGE_BLUR) + 0.5, 0.0, 1.0)

    def query(self, ground: np.ndarray, centres: np.ndarray, route: str) -> LineQuery:
        """Reflectance under ``ground`` (G, 2) points, and branch and progress along ``route``
        ("A" or "B") of the ``centres`` (C, 2), with one distance computation."""
        g = len(ground)
        d2, along = self._distances(np.concatenate([ground, centres]) if g else centres)
        c2 = d2[g:]
        corridor = ROUTE_CORRIDOR**2
        on_a = c2[:, self.branch_slices["A"]].min(axis=1) <= corridor
        on_b = c2[:, self.branch_slices["B"]].min(axis=1) <= corridor
        branch = np.where(on_b, 2, np.where(on_a, 1, 0))
        part = self.slices[route]
        k = np.argmin(c2[:, part], axis=1)
        column = k + part.start
        progress = self.seg_start_s[route][k] + along[g + np.arange(len(centres)), column] * self.seg_length[column]
        return LineQuery(self._reflectance(d2[:g]), branch, progress)

    def branch_at(self, points: np.ndarray) -> np.ndarray:
        """(K,) 1 where a point is on route A's own part of the line (within ``ROUTE_CORRIDOR`` of
        it), 2 on route B's, 0 elsewhere (the start segment, the split, the approach to the zone)."""
        return self.query(np.zeros((0, 2)), points, "A").branch

    def project(self, points: np.ndarray, route: str) -> np.ndarray:
        """(K,) metres along ``route`` of the nearest point of its line."""
        return self.query(np.zeros((0, 2)), points, route).progress

    def in_goal(self, points: np.ndarray) -> np.ndarray:
        return np.hypot(points[:, 0] - self.goal[0], points[:, 1] - self.goal[1]) <= GOAL_RADIUS

    def start_poses(self, n: int) -> np.ndarray:
        """(n, 3) rows ``x, y, heading`` of the queue on the start segment (rover_0 in front)."""
        y = FRONT_START_Y - START_SPACING * np.arange(n)
        return np.column_stack([np.full(n, START[0]), y, np.full(n, 0.5 * math.pi)])


def _insert_points(line: Polyline, s_values) -> np.ndarray:
    """The points of ``line`` with points added at the arclengths ``s_values``."""
    s = line.arclength
    new_s = np.unique(np.concatenate([s, s_values]))
    return np.column_stack([np.interp(new_s, s, line.points[:, k]) for k in range(2)])


def box_centres_for(boxes) -> tuple:
    """The box centres of a ``boxes`` argument ("default", "none" or explicit centres)."""
    if boxes == "default":
        return DEFAULT_BOXES
    if boxes == "none":
        return ()
    return tuple(boxes)
