"""Arenas of predator_prey_v0: a walled square with square obstacles (seed 004 Fig. 1).

An :class:`Arena` is data: its side, its boxes (axis-aligned squares) and the start slots of
the two sides. Coordinates are metres, the origin at the lower-left inner corner of the walls.

* ``empty`` (Fig. 1A): the walls only.
* ``obstacles`` (Fig. 1B): two squares of side 0.2 L on the vertical centre line, at 27 % and
  73 % of the height, leaving a "chamber" between them (0.26 L wide) and corridors to the
  walls (0.17 L), each wider than a robot (0.055 m at L = 0.6 m). The positions are read off
  the figure, not given in the text.
* ``random``: ``n_boxes`` squares of side 0.08-0.2 L drawn from the reset's generator, kept
  apart by at least 1.2 robot diameters from each other and from the walls (so every box can
  be walked round) and clear of the start slots. Placement is rejection sampling with a cap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.sim.robots import rectangle_clearance, square_corners

OBSTACLE_SIDE = 0.2  # fraction of the arena side
OBSTACLE_CENTRES = ((0.5, 0.27), (0.5, 0.73))  # fractions of the arena side (Fig. 1B)
START_X = (0.15, 0.85)  # fractions: side A (predators by default), side B (prey)
RANDOM_SIDE = (0.08, 0.2)  # fractions, side of the random boxes
BOX_GAP = 1.2  # robot diameters kept free between boxes and between a box and the walls
START_SPACING = 0.2  # fraction of the side between team mates' start slots
START_CLEARANCE = 0.02  # m, beyond the robot radius, between a start slot and any box
MAX_PLACEMENT_TRIES = 200  # per box, then reset() raises


@dataclass(frozen=True)
class Arena:
    """A walled square of side ``size`` with ``boxes`` (k, 4) rows ``xmin, ymin, xmax, ymax``."""

    name: str
    size: float
    boxes: np.ndarray

    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """End points (M, 2), (M, 2) of every wall face and box edge, for the ray caster."""
        corners = [square_corners(0.0, 0.0, self.size, self.size)]
        corners += [square_corners(*box) for box in self.boxes]
        quads = np.stack(corners)  # (1 + k, 4, 2)
        seg_a = quads.reshape(-1, 2)
        seg_b = np.roll(quads, -1, axis=1).reshape(-1, 2)
        return seg_a, seg_b

    def box_corners(self) -> np.ndarray:
        """(k, 4, 2) corners of the boxes (counter-clockwise)."""
        if len(self.boxes) == 0:
            return np.zeros((0, 4, 2))
        return np.stack([square_corners(*box) for box in self.boxes])

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """(K,) metres from each point to the nearest wall or box surface (< 0 inside a box)."""
        return rectangle_clearance(points, self.size, self.size, self.boxes)


def start_slots(size: float, n: int, side: int) -> np.ndarray:
    """(n, 2) start positions of a team of ``n`` on side 0 (left column) or 1 (right column)."""
    ys = 0.5 + START_SPACING * (np.arange(n) - 0.5 * (n - 1))
    return np.column_stack([np.full(n, START_X[side] * size), ys * size])


def make_arena(
    name: str, size: float, n_boxes: int, robot_radius: float, starts: np.ndarray, rng: np.random.Generator
) -> Arena:
    """Build the named arena; ``starts`` (K, 2) are kept clear of random boxes."""
    if name == "empty":
        return Arena(name, size, np.zeros((0, 4)))
    if name == "obstacles":
        half = 0.5 * OBSTACLE_SIDE * size
        boxes = [(cx * size - half, cy * size - half, cx * size + half, cy * size + half) for cx, cy in OBSTACLE_CENTRES]
        return Arena(name, size, np.array(boxes, dtype=np.float64))
    return Arena(name, size, _random_boxes(size, n_boxes, robot_radius, starts, rng))


def _random_boxes(size, n_boxes, robot_radius, starts, rng) -> np.ndarray:
    gap = BOX_GAP * 2.0 * robot_radius
    boxes: list[tuple[float, float, float, float]] = []
    for k in range(n_boxes):
        for _ in range(MAX_PLACEMENT_TRIES):
            half = 0.5 * size * rng.uniform(*RANDOM_SIDE)
            low, high = gap + half, size - gap - half
            if high <= low:
                break
            cx, cy = rng.uniform(low, high, size=2)
            box = (cx - half, cy - half, cx + half, cy + half)
            if _fits(box, boxes, gap, starts, robot_radius + START_CLEARANCE):
                boxes.append(box)
                break
        else:
            raise RuntimeError(
                f"arena='random': could not place box {k + 1} of n_boxes={n_boxes} in a "
                f"{size} m arena after {MAX_PLACEMENT_TRIES} tries; use fewer boxes or a larger arena_size"
            )
    return np.array(boxes, dtype=np.float64).reshape(-1, 4)


def _fits(box, boxes, gap, starts, clearance) -> bool:
    xmin, ymin, xmax, ymax = box
    for other in boxes:
        if xmin < other[2] + gap and other[0] < xmax + gap and ymin < other[3] + gap and other[1] < ymax + gap:
            return False
    dx = np.maximum(np.maximum(xmin - starts[:, 0], starts[:, 0] - xmax), 0.0)
    dy = np.maximum(np.maximum(ymin - starts[:, 1], starts[:, 1] - ymax), 0.0)
    return bool((np.hypot(dx, dy) >= clearance).all())
