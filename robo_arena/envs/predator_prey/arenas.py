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
  be walked round) and clear of the start slots. Placement is rejection sampling with a cap
  per box; a layout whose boxes do not all find a place is drawn again (at most RANDOM_RETRIES
  times, from the same generator), and after that the boxes take ``n_boxes`` cells, chosen by
  the generator, of a lattice of smallest boxes that keeps every gap (:func:`lattice_cells`).
  The constructor refuses an ``n_boxes`` that this lattice cannot hold clear of every start
  slot either side may take (:func:`check_random_arena_fits`), so a reset never fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.errors import UserError
from robo_arena.sim.robots import rectangle_clearance, square_corners

OBSTACLE_SIDE = 0.2  # fraction of the arena side
OBSTACLE_CENTRES = ((0.5, 0.27), (0.5, 0.73))  # fractions of the arena side (Fig. 1B)
START_X = (0.15, 0.85)  # fractions: side A (predators by default), side B (prey)
RANDOM_SIDE = (0.08, 0.2)  # fractions, side of the random boxes
BOX_GAP = 1.2  # robot diameters kept free between boxes and between a box and the walls
START_SPACING = 0.2  # fraction of the side between team mates' start slots
START_CLEARANCE = 0.02  # m, beyond the robot radius, between a start slot and any box
MAX_PLACEMENT_TRIES = 200  # per box, then the layout is drawn again
RANDOM_RETRIES = 2  # fresh layouts after the first, then the lattice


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


class _NoRoom(Exception):
    """A box of a random layout found no place within MAX_PLACEMENT_TRIES."""


def _random_boxes(size, n_boxes, robot_radius, starts, rng) -> np.ndarray:
    for _ in range(1 + RANDOM_RETRIES):
        try:
            return _draw_boxes(size, n_boxes, robot_radius, starts, rng)
        except _NoRoom:
            pass
    return _lattice_boxes(size, n_boxes, robot_radius, starts, rng)


def _draw_boxes(size, n_boxes, robot_radius, starts, rng) -> np.ndarray:
    """Rejection sampling: per box, up to MAX_PLACEMENT_TRIES draws of a side and a centre until
    one fits (a side that leaves no room between the walls skips the box).

    Each box's tries are drawn as one block of the generator's doubles and checked at once; the
    generator is then put back and moved on by exactly the doubles the tries one by one would
    have used (``uniform(*RANDOM_SIDE)``, then ``uniform(low, high, size=2)``), so the boxes and
    the generator's state are those of drawing try by try.
    """
    gap = BOX_GAP * 2.0 * robot_radius
    clearance = robot_radius + START_CLEARANCE
    lo_side, hi_side = RANDOM_SIDE
    boxes = np.zeros((0, 4))
    for _ in range(n_boxes):
        state = rng.bit_generator.state
        u = rng.random(3 * MAX_PLACEMENT_TRIES).reshape(MAX_PLACEMENT_TRIES, 3)
        half = 0.5 * size * (lo_side + (hi_side - lo_side) * u[:, 0])
        low, high = gap + half, size - gap - half
        cx = low + (high - low) * u[:, 1]
        cy = low + (high - low) * u[:, 2]
        tries = np.column_stack([cx - half, cy - half, cx + half, cy + half])
        fits = _fit_mask(tries, boxes, gap, starts, clearance)
        no_room = np.flatnonzero(high <= low)
        fit = np.flatnonzero(fits)
        end = no_room[0] if len(no_room) else MAX_PLACEMENT_TRIES
        rng.bit_generator.state = state
        if len(fit) and fit[0] < end:
            rng.random(3 * (fit[0] + 1))
            boxes = np.vstack([boxes, tries[fit[0]]])
        elif len(no_room):
            rng.random(3 * no_room[0] + 1)
        else:
            rng.random(3 * MAX_PLACEMENT_TRIES)
            raise _NoRoom
    return boxes


def _fit_mask(tries: np.ndarray, boxes: np.ndarray, gap: float, starts: np.ndarray, clearance: float) -> np.ndarray:
    """(T,) bool: each of ``tries`` (T, 4) keeps ``gap`` from every one of ``boxes`` (k, 4) and
    ``clearance`` from every one of ``starts`` (K, 2) (the test of :func:`_fits`, for many at once)."""
    t = tries[:, None, :]
    b = boxes[None, :, :]
    overlap = ((t[..., 0] < b[..., 2] + gap) & (b[..., 0] < t[..., 2] + gap)
               & (t[..., 1] < b[..., 3] + gap) & (b[..., 1] < t[..., 3] + gap))
    sx, sy = starts[None, :, 0], starts[None, :, 1]
    dx = np.maximum(np.maximum(tries[:, None, 0] - sx, sx - tries[:, None, 2]), 0.0)
    dy = np.maximum(np.maximum(tries[:, None, 1] - sy, sy - tries[:, None, 3]), 0.0)
    return ~overlap.any(axis=1) & (np.hypot(dx, dy) >= clearance).all(axis=1)


def lattice_cells(size: float, robot_radius: float, starts: np.ndarray, clearance: float) -> np.ndarray:
    """(m, 4) boxes of the smallest side on a square lattice whose gaps (to each other and the
    walls) are the random boxes' least gap, leaving out every box within ``clearance`` of one
    of ``starts`` (K, 2)."""
    gap = BOX_GAP * 2.0 * robot_radius
    side = RANDOM_SIDE[0] * size
    pitch = side + gap * (1.0 + 1e-9)  # a hair over the gap, so that neighbours pass _fits
    count = int((size - 2.0 * gap - side) // pitch) + 1 if size - 2.0 * gap >= side else 0
    lows = gap + pitch * np.arange(count)
    cells = [(x, y, x + side, y + side) for y in lows for x in lows]
    keep = [cell for cell in cells if _fits(cell, [], gap, starts, clearance)]
    return np.array(keep, dtype=np.float64).reshape(-1, 4)


def _lattice_boxes(size, n_boxes, robot_radius, starts, rng) -> np.ndarray:
    cells = lattice_cells(size, robot_radius, starts, robot_radius + START_CLEARANCE)
    if len(cells) < n_boxes:  # only where options['start'] put robots where the slots are not
        raise UserError(
            f"arena='random': the starts {starts.round(3).tolist()} leave room for {len(cells)} boxes "
            f"of n_boxes={n_boxes} in a {size} m arena; move options['start'] or use fewer boxes"
        )
    chosen = np.sort(rng.choice(len(cells), size=n_boxes, replace=False))
    return cells[chosen]


def check_random_arena_fits(size: float, n_boxes: int, n_predators: int, n_prey: int, robot_radius: float,
                            start_jitter: float) -> None:
    """UserError unless the lattice of :func:`lattice_cells` holds ``n_boxes`` clear of every
    start slot of either team on either side, moved by up to ``start_jitter`` in x and y."""
    slots = [start_slots(size, n, side) for n in {n_predators, n_prey} for side in (0, 1)]
    clearance = robot_radius + START_CLEARANCE + start_jitter * np.sqrt(2.0)
    room = len(lattice_cells(size, robot_radius, np.concatenate(slots), clearance))
    if n_boxes > room:
        raise UserError(
            f"arena='random' with n_boxes={n_boxes} does not fit a {size} m arena with "
            f"n_predators={n_predators}, n_prey={n_prey} and start_jitter={start_jitter}: room for "
            f"{room} boxes kept {BOX_GAP} robot diameters apart and clear of the start slots; "
            f"allowed: n_boxes <= {room}, or a larger arena_size"
        )


def _fits(box, boxes, gap, starts, clearance) -> bool:
    xmin, ymin, xmax, ymax = box
    for other in boxes:
        if xmin < other[2] + gap and other[0] < xmax + gap and ymin < other[3] + gap and other[1] < ymax + gap:
            return False
    dx = np.maximum(np.maximum(xmin - starts[:, 0], starts[:, 0] - xmax), 0.0)
    dy = np.maximum(np.maximum(ymin - starts[:, 1], starts[:, 1] - ymax), 0.0)
    return bool((np.hypot(dx, dy) >= clearance).all())
