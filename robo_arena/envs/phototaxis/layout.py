"""Layouts of phototaxis_v0: a walled rectangle, random obstacles, a light and the starts.

Seed 001 2.3-2.4: "ten objects were randomly placed inside the environment", "a source of
light in a random position for each run", and the robots "initialized in random positions".
Coordinates are metres, the origin at the lower-left inner corner of the walls.

Drawn from the reset's generator, in this order (so a seed fixes the whole layout):

1. ``n_obstacles`` axis-aligned rectangles, each side uniform in OBSTACLE_SIDE, kept at least
   OBSTACLE_GAP robot diameters from each other and from the walls, so that a robot can pass
   between any two of them and round every one (no dead ends made of touching boxes);
2. the light, at least LIGHT_CLEARANCE beyond a robot radius from every wall and obstacle
   (so a robot's centre can reach it);
3. the robots' start poses: ``x, y`` at least START_CLEARANCE beyond a robot radius from walls
   and obstacles, a robot diameter plus START_CLEARANCE apart, at least START_LIGHT_DISTANCE
   from the light; heading uniform in [-pi, pi).

Every placement is rejection sampling with a cap (MAX_TRIES); an obstacle that finds no place
starts the obstacle placement afresh (at most MAX_LAYOUTS times: early obstacles can leave the
floor too broken up for many more). :func:`draw_run` draws the whole run (obstacles, light,
starts) again when any of them finds no place, at most RUN_RETRIES times from the same
generator (obstacles that found no place in MAX_LAYOUTS layouts are not drawn again), and
after that takes the lattice run of :func:`lattice_run`: the light in a corner
chosen by the generator, the robots in the opposite corner and ``n_obstacles`` cells, chosen by
the generator, of a lattice of smallest obstacles that keeps every gap and leaves the light and
the robots free. The constructor refuses a configuration whose lattice run does not fit
(:func:`check_layout_fits`), so a reset never fails.

The predator-prey arena (:mod:`robo_arena.envs.predator_prey.arenas`) is a square whose boxes
must keep clear of start slots known beforehand; here the arena is a rectangle and the starts
come after the obstacles, so the layout is its own small module.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from robo_arena.envs.phototaxis.kernels import free_point_kernel, try_obstacles_kernel
from robo_arena.errors import UserError
from robo_arena.sim import compiled
from robo_arena.sim.robots import rectangle_clearance

OBSTACLE_SIDE = (0.03, 0.10)  # m, range of each side of an obstacle
OBSTACLE_GAP = 1.2  # robot diameters of free floor between obstacles and from the walls
LIGHT_CLEARANCE = 0.01  # m beyond the robot radius, light to walls and obstacles
START_CLEARANCE = 0.005  # m beyond the robot radius, start to walls, obstacles and other robots
START_LIGHT_DISTANCE = 0.3  # m, least start distance to the light
MAX_TRIES = 500  # per obstacle, light or robot
MAX_LAYOUTS = 20  # fresh starts of the obstacle placement when one gets crowded
RUN_RETRIES = 2  # fresh runs (obstacles, light, starts) after the first, then the lattice run


class NoRoom(RuntimeError):
    """An obstacle, the light or a robot found no place within the caps."""


@dataclass(frozen=True)
class Layout:
    """A ``width`` x ``height`` walled rectangle, ``boxes`` (k, 4) rows ``xmin, ymin, xmax, ymax``
    and the ``light`` (2,) position."""

    width: float
    height: float
    boxes: np.ndarray
    light: np.ndarray

    def box_corners(self) -> np.ndarray:
        """(k, 4, 2) corners of the obstacles, counter-clockwise."""
        b = self.boxes
        xs = b[:, [0, 2, 2, 0]]
        ys = b[:, [1, 1, 3, 3]]
        return np.stack([xs, ys], axis=-1)

    def slabs(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower-left (1 + k, 2) and upper-right (1 + k, 2) corners: the arena, then the obstacles."""
        return self._slabs

    @cached_property
    def _slabs(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.vstack([[0.0, 0.0], self.boxes[:, :2]])
        hi = np.vstack([[self.width, self.height], self.boxes[:, 2:]])
        return lo, hi

    def overlaps(self, points: np.ndarray, radius: float) -> np.ndarray:
        """(K,) bool: a disc of ``radius`` at each point (inside the walls) would overlap a wall or
        obstacle. The same test as ``clearance(points) < radius`` in fewer numpy calls (it runs
        every step): the nearest point of every solid, the walls being four slabs outside."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)[:, None, :]
        lo, hi = self._solids
        gap = p - np.minimum(np.maximum(p, lo), hi)  # (K, 4 + k, 2)
        return ((gap * gap).sum(axis=2) < radius * radius).any(axis=1)

    def solids(self) -> np.ndarray:
        """(4 + k, 4) rows ``xmin, ymin, xmax, ymax``: the four walls as slabs outside the arena, then
        the obstacles (what :meth:`overlaps` tests)."""
        return self._solid_rows

    @cached_property
    def _solid_rows(self) -> np.ndarray:
        w, h, t = self.width, self.height, 1.0  # t: thickness of the wall slabs
        walls = np.array([[-t, -t, 0.0, h + t], [w, -t, w + t, h + t], [-t, -t, w + t, 0.0], [-t, h, w + t, h + t]])
        return np.ascontiguousarray(np.vstack([walls, self.boxes]), dtype=np.float64)

    @cached_property
    def _solids(self) -> tuple[np.ndarray, np.ndarray]:
        return self._solid_rows[:, :2], self._solid_rows[:, 2:]

    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """End points (M, 2), (M, 2) of the 4 wall faces and every obstacle edge, for the ray caster."""
        walls = np.array([[[0.0, 0.0], [self.width, 0.0], [self.width, self.height], [0.0, self.height]]])
        quads = np.concatenate([walls, self.box_corners()])  # (1 + k, 4, 2)
        return quads.reshape(-1, 2), np.roll(quads, -1, axis=1).reshape(-1, 2)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """(K,) metres from each point to the nearest wall or obstacle surface (< 0 inside one)."""
        return rectangle_clearance(points, self.width, self.height, self.boxes)


def make_layout(width: float, height: float, n_obstacles: int, robot_radius: float,
                rng: np.random.Generator) -> Layout:
    """Obstacles and light of a new run (steps 1 and 2 of the module docstring)."""
    boxes = _place_obstacles(width, height, n_obstacles, 2.0 * OBSTACLE_GAP * robot_radius, rng)
    empty = Layout(width, height, boxes, np.zeros(2))
    light = _free_point(empty, robot_radius + LIGHT_CLEARANCE, rng, "the light")
    return Layout(width, height, boxes, light)


def random_starts(layout: Layout, n: int, robot_radius: float, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) start poses ``x, y, heading`` (step 3 of the module docstring)."""
    poses = np.zeros((n, 3))
    keep_off = [(layout.light, START_LIGHT_DISTANCE)]
    for i in range(n):
        poses[i, :2] = _free_point(layout, robot_radius + START_CLEARANCE, rng, f"robot {i}", keep_off)
        keep_off.append((poses[i, :2], 2.0 * robot_radius + START_CLEARANCE))
    poses[:, 2] = rng.uniform(-np.pi, np.pi, size=n)
    return poses


def _place_obstacles(width, height, n, gap, rng) -> np.ndarray:
    for _ in range(MAX_LAYOUTS):
        boxes = _try_obstacles(width, height, n, gap, rng)
        if len(boxes) == n:
            return boxes
    raise NoRoom(
        f"phototaxis_v0: could not place n_obstacles={n} in a {width} x {height} m arena ({MAX_LAYOUTS} "
        f"layouts of {MAX_TRIES} tries per obstacle); use fewer obstacles or a larger arena_width / arena_height"
    )


def _try_obstacles(width, height, n, gap, rng) -> np.ndarray:
    """Up to ``n`` obstacles: fewer when one found no place.

    Each obstacle's MAX_TRIES tries (``uniform(*OBSTACLE_SIDE, size=2)`` for its sides, then
    ``uniform`` of its lower-left corner) are drawn as one block of the generator's doubles and
    checked at once; the generator is then put back and moved on by exactly the doubles the
    tries one by one would have used, so obstacles and generator state are those of drawing try
    by try, which is what the compiled kernel does.
    """
    lo, hi = OBSTACLE_SIDE
    if compiled.enabled():  # the same, drawing try by try (see robo_arena.envs.phototaxis.kernels)
        return try_obstacles_kernel(rng, n, float(width), float(height), float(gap), lo, hi, MAX_TRIES)
    boxes = np.zeros((0, 4))
    for _ in range(n):
        state = rng.bit_generator.state
        u = rng.random(4 * MAX_TRIES).reshape(MAX_TRIES, 4)
        w = lo + (hi - lo) * u[:, 0]
        h = lo + (hi - lo) * u[:, 1]
        x0 = gap + (np.maximum(gap, width - gap - w) - gap) * u[:, 2]
        y0 = gap + (np.maximum(gap, height - gap - h) - gap) * u[:, 3]
        tries = np.column_stack([x0, y0, x0 + w, y0 + h])
        t, b = tries[:, None, :], boxes[None, :, :]
        apart = ((t[..., 0] >= b[..., 2] + gap) | (b[..., 0] >= t[..., 2] + gap)
                 | (t[..., 1] >= b[..., 3] + gap) | (b[..., 1] >= t[..., 3] + gap))
        fits = np.flatnonzero((tries[:, 2] <= width - gap) & (tries[:, 3] <= height - gap) & apart.all(axis=1))
        rng.bit_generator.state = state
        if not len(fits):
            rng.random(4 * MAX_TRIES)
            return boxes
        rng.random(4 * (fits[0] + 1))
        boxes = np.vstack([boxes, tries[fits[0]]])
    return boxes


def _free_point(layout: Layout, clearance: float, rng, what: str, keep_off=()) -> np.ndarray:
    if compiled.enabled():  # the same tries (see robo_arena.envs.phototaxis.kernels)
        points = np.array([other for other, _ in keep_off], dtype=np.float64).reshape(-1, 2)
        distances = np.array([distance for _, distance in keep_off], dtype=np.float64)
        found, x, y = free_point_kernel(rng, float(layout.width), float(layout.height), layout.boxes,
                                        float(clearance), points, distances, MAX_TRIES)
        if found:
            return np.array([x, y])
        raise _no_room(what)
    low = (clearance, clearance)
    high = (layout.width - clearance, layout.height - clearance)
    for _ in range(MAX_TRIES):
        point = rng.uniform(low, high)
        if layout.clearance(point)[0] < clearance:
            continue
        if all(np.hypot(*(point - other)) >= distance for other, distance in keep_off):
            return point
    raise _no_room(what)


def _no_room(what: str) -> NoRoom:
    return NoRoom(
        f"phototaxis_v0: found no free place for {what} after {MAX_TRIES} tries; use fewer obstacles "
        f"(n_obstacles) or robots (n_robots), or a larger arena_width / arena_height"
    )


def draw_run(width: float, height: float, n_obstacles: int, n_robots: int, robot_radius: float,
             rng: np.random.Generator, light: np.ndarray | None = None, draw_starts: bool = True,
             check_light=None) -> tuple[Layout, np.ndarray | None]:
    """The layout and (n_robots, 3) start poses of a new run (None when ``draw_starts`` is False).

    ``light`` (2,), when given, replaces the drawn light, and ``check_light(layout)`` (which
    raises for a light that is not free) is called before the starts are drawn. The first try
    is :func:`make_layout` then :func:`random_starts`; see the module docstring for the retries
    and the lattice run.
    """
    for _ in range(1 + RUN_RETRIES):
        try:
            layout = make_layout(width, height, n_obstacles, robot_radius, rng)
        except NoRoom:  # MAX_LAYOUTS fresh obstacle placements failed already
            break
        try:
            if light is not None:
                layout = Layout(width, height, layout.boxes, np.asarray(light, np.float64))
                if check_light is not None:
                    check_light(layout)
            return layout, (random_starts(layout, n_robots, robot_radius, rng) if draw_starts else None)
        except NoRoom:
            pass
    return _lattice_fallback(width, height, n_obstacles, n_robots, robot_radius, rng, light, draw_starts,
                             check_light)


def lattice_run(width: float, height: float, n_robots: int, robot_radius: float,
                flip: tuple[bool, bool] = (False, False)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The light (2,), the robots' places (k <= n_robots, 2) and every free obstacle cell (m, 4)
    of the lattice run; the light in the lower-left corner, mirrored in x and/or y by ``flip``."""
    light = np.full(2, robot_radius + LIGHT_CLEARANCE)
    places = _far_places(width, height, n_robots, robot_radius, light)
    gap = 2.0 * OBSTACLE_GAP * robot_radius
    side = OBSTACLE_SIDE[0]
    pitch = side + gap * (1.0 + 1e-9)  # a hair over the gap, so that neighbours keep it
    xs = gap + pitch * np.arange(max(0, int((width - 2.0 * gap - side) // pitch) + 1))
    ys = gap + pitch * np.arange(max(0, int((height - 2.0 * gap - side) // pitch) + 1))
    cells = np.array([(x, y, x + side, y + side) for y in ys for x in xs]).reshape(-1, 4)
    free = _clear_of(cells, light, robot_radius + LIGHT_CLEARANCE)
    for place in places:
        free &= _clear_of(cells, place, robot_radius + START_CLEARANCE)
    cells = cells[free]
    if flip[0]:
        light, places = _mirror(light, 0, width), _mirror(places, 0, width)
        cells = np.column_stack([width - cells[:, 2], cells[:, 1], width - cells[:, 0], cells[:, 3]])
    if flip[1]:
        light, places = _mirror(light, 1, height), _mirror(places, 1, height)
        cells = np.column_stack([cells[:, 0], height - cells[:, 3], cells[:, 2], height - cells[:, 1]])
    return light, places, cells


def check_layout_fits(width: float, height: float, n_obstacles: int, n_robots: int, robot_radius: float) -> None:
    """UserError unless the lattice run (see the module docstring) holds ``n_obstacles`` and
    ``n_robots``."""
    _, places, cells = lattice_run(width, height, n_robots, robot_radius)
    if len(places) < n_robots or len(cells) < n_obstacles:
        raise UserError(
            f"phototaxis_v0: n_obstacles={n_obstacles} and n_robots={n_robots} do not fit a {width} x {height} m "
            f"arena: room for {len(cells)} obstacles kept {OBSTACLE_GAP} robot diameters apart and {len(places)} "
            f"robots at least {START_LIGHT_DISTANCE} m from the light; allowed: n_obstacles <= {len(cells)} and "
            f"n_robots <= {len(places)} here, or a larger arena_width / arena_height"
        )


def _lattice_fallback(width, height, n_obstacles, n_robots, robot_radius, rng, light, draw_starts, check_light):
    flip = (bool(rng.integers(2)), bool(rng.integers(2)))
    corner, places, cells = lattice_run(width, height, n_robots, robot_radius, flip)
    if light is not None:  # options['light']: obstacles clear of it, starts drawn round it
        cells = cells[_clear_of(cells, np.asarray(light, np.float64), robot_radius + LIGHT_CLEARANCE)]
    if len(cells) < n_obstacles:
        raise UserError(f"phototaxis_v0: options['light']={np.asarray(light).tolist()} leaves room for "
                        f"{len(cells)} of n_obstacles={n_obstacles}; move the light")
    boxes = cells[np.sort(rng.choice(len(cells), size=n_obstacles, replace=False))]
    layout = Layout(width, height, boxes, corner if light is None else np.asarray(light, np.float64))
    if light is not None and check_light is not None:
        check_light(layout)
    if not draw_starts:
        return layout, None
    if light is None:
        poses = np.column_stack([places[:n_robots], rng.uniform(-np.pi, np.pi, size=n_robots)])
        return layout, poses
    try:
        return layout, random_starts(layout, n_robots, robot_radius, rng)
    except NoRoom as error:
        raise UserError(f"options['light']={np.asarray(light).tolist()}: {error}") from None


def _far_places(width, height, n, radius, light) -> np.ndarray:
    """Up to ``n`` robot places on a square lattice from the corner opposite the light, each at
    least START_LIGHT_DISTANCE from ``light`` and the start spacing from the others."""
    margin = radius + START_CLEARANCE
    step = 2.0 * radius + START_CLEARANCE + 1e-9
    xs = width - margin - step * np.arange(max(0, int((width - 2.0 * margin) // step) + 1))
    ys = height - margin - step * np.arange(max(0, int((height - 2.0 * margin) // step) + 1))
    points = np.array([(x, y) for y in ys for x in xs]).reshape(-1, 2)
    points = points[np.hypot(*(points - light).T) >= START_LIGHT_DISTANCE]
    order = np.argsort(-np.hypot(*(points - light).T), kind="stable")
    return points[order[:n]]


def _clear_of(boxes: np.ndarray, point: np.ndarray, distance: float) -> np.ndarray:
    """(m,) bool: ``point`` is at least ``distance`` from each of ``boxes`` (m, 4)."""
    dx = np.maximum(np.maximum(boxes[:, 0] - point[0], point[0] - boxes[:, 2]), 0.0)
    dy = np.maximum(np.maximum(boxes[:, 1] - point[1], point[1] - boxes[:, 3]), 0.0)
    return np.hypot(dx, dy) >= distance


def _mirror(points: np.ndarray, axis: int, extent: float) -> np.ndarray:
    mirrored = np.array(points, dtype=np.float64)
    mirrored[..., axis] = extent - mirrored[..., axis]
    return mirrored
