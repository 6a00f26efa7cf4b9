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
floor too broken up for many more); past the caps, reset() raises a RuntimeError that says
which argument to change.

The predator-prey arena (:mod:`robo_arena.envs.predator_prey.arenas`) is a square whose boxes
must keep clear of start slots known beforehand; here the arena is a rectangle and the starts
come after the obstacles, so the layout is its own small module.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from robo_arena.sim.robots import rectangle_clearance

OBSTACLE_SIDE = (0.03, 0.10)  # m, range of each side of an obstacle
OBSTACLE_GAP = 1.2  # robot diameters of free floor between obstacles and from the walls
LIGHT_CLEARANCE = 0.01  # m beyond the robot radius, light to walls and obstacles
START_CLEARANCE = 0.005  # m beyond the robot radius, start to walls, obstacles and other robots
START_LIGHT_DISTANCE = 0.3  # m, least start distance to the light
MAX_TRIES = 500  # per obstacle, light or robot
MAX_LAYOUTS = 20  # fresh starts of the obstacle placement when one gets crowded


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

    @cached_property
    def _solids(self) -> tuple[np.ndarray, np.ndarray]:
        w, h, t = self.width, self.height, 1.0  # t: thickness of the wall slabs
        walls = np.array([[-t, -t, 0.0, h + t], [w, -t, w + t, h + t], [-t, -t, w + t, 0.0], [-t, h, w + t, h + t]])
        solids = np.vstack([walls, self.boxes])
        return solids[:, :2], solids[:, 2:]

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
    raise RuntimeError(
        f"phototaxis_v0: could not place n_obstacles={n} in a {width} x {height} m arena ({MAX_LAYOUTS} "
        f"layouts of {MAX_TRIES} tries per obstacle); use fewer obstacles or a larger arena_width / arena_height"
    )


def _try_obstacles(width, height, n, gap, rng) -> np.ndarray:
    """Up to ``n`` obstacles: fewer when one found no place."""
    boxes = np.zeros((0, 4))
    for _ in range(n):
        for _ in range(MAX_TRIES):
            w, h = rng.uniform(*OBSTACLE_SIDE, size=2)
            x0, y0 = rng.uniform((gap, gap), (max(gap, width - gap - w), max(gap, height - gap - h)))
            box = np.array([x0, y0, x0 + w, y0 + h])
            apart = ((box[0] >= boxes[:, 2] + gap) | (boxes[:, 0] >= box[2] + gap)
                     | (box[1] >= boxes[:, 3] + gap) | (boxes[:, 1] >= box[3] + gap))
            if box[2] <= width - gap and box[3] <= height - gap and apart.all():
                boxes = np.vstack([boxes, box])
                break
        else:
            return boxes
    return boxes


def _free_point(layout: Layout, clearance: float, rng, what: str, keep_off=()) -> np.ndarray:
    low = (clearance, clearance)
    high = (layout.width - clearance, layout.height - clearance)
    for _ in range(MAX_TRIES):
        point = rng.uniform(low, high)
        if layout.clearance(point)[0] < clearance:
            continue
        if all(np.hypot(*(point - other)) >= distance for other, distance in keep_off):
            return point
    raise RuntimeError(
        f"phototaxis_v0: found no free place for {what} after {MAX_TRIES} tries; use fewer obstacles "
        f"(n_obstacles) or robots (n_robots), or a larger arena_width / arena_height"
    )
