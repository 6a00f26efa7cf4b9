"""pymunk world helpers shared by every environment.

Conventions (pymunk 7):

* A space has no gravity (top-down worlds) and no global damping; environments apply
  their own drive and friction models.
* Shapes are grouped into collision *categories* (bit flags, used both as pymunk
  ``ShapeFilter`` categories and as ``collision_type``). Whether two categories collide at
  all is decided by the filter masks; what happened is recorded by :class:`ContactLog`.
* No game state is stored on pymunk shapes or bodies. Each simulation keeps its own
  arrays indexed by agent and maps a body back to that index with a dictionary.
* Contacts are collected by ``space.on_collision`` callbacks into a plain list that the
  simulation reads (and clears) after each physics step, so the order in which pymunk
  calls the callbacks never leaks into game logic beyond the list order, which is
  deterministic for a given space history.
* :class:`BodyStates` reads and writes the state of all dynamic bodies with one
  ``pymunk.batch`` call each, instead of one Python attribute access per body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch

# Collision categories (bit flags). Environments may define more from bit 8 upwards.
WALL = 1 << 0  # static walls and obstacles
ROBOT = 1 << 1  # cars and robots
ALL_CATEGORIES = 0xFFFFFFFF


def make_space(iterations: int = 10, collision_slop: float | None = None) -> pymunk.Space:
    """A gravity-free space with no damping and a deterministic (single-threaded) solver.

    ``collision_slop`` is the overlap (m) pymunk tolerates before pushing shapes apart; its
    default (0.1) suits cars, while centimetre-sized robots need about 0.5 mm.
    """
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.damping = 1.0
    space.iterations = iterations
    if collision_slop is not None:
        space.collision_slop = collision_slop
    return space


def add_static_segments(
    space: pymunk.Space,
    seg_a: np.ndarray,
    seg_b: np.ndarray,
    radius: float,
    category: int = WALL,
    collides_with: int = ALL_CATEGORIES,
    friction: float = 0.5,
    elasticity: float = 0.0,
) -> list[pymunk.Segment]:
    """Add ``len(seg_a)`` static segments (metres) with the given thickness radius."""
    body = space.static_body
    shapes = []
    for a, b in zip(np.asarray(seg_a, float), np.asarray(seg_b, float)):
        shape = pymunk.Segment(body, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])), radius)
        shape.friction = friction
        shape.elasticity = elasticity
        shape.collision_type = category
        shape.filter = pymunk.ShapeFilter(categories=category, mask=collides_with)
        shapes.append(shape)
    space.add(*shapes)
    return shapes


@dataclass(frozen=True)
class Contact:
    """One touching pair seen during a physics step.

    ``body_a`` / ``body_b`` are the pymunk bodies (map them to agents with your own dict),
    ``category_a`` / ``category_b`` their shapes' categories, and ``impulse`` the magnitude
    of the collision impulse (N s) that the solver applied in that step (0 for a sensor-only
    or ignored contact).
    """

    body_a: pymunk.Body
    body_b: pymunk.Body
    category_a: int
    category_b: int
    impulse: float


class ContactLog:
    """Collects contacts between two categories into ``self.contacts``.

    Registers one ``post_solve`` callback per category pair, once, when constructed (no
    per-reset handler leak: build the log together with its space). ``post_solve`` runs on
    every step in which the shapes touch, so a resting contact is seen on each step, which
    is what damage and destroy rules need.
    """

    def __init__(self, space: pymunk.Space, pairs: list[tuple[int, int]]):
        self.contacts: list[Contact] = []
        for category_a, category_b in pairs:
            space.on_collision(category_a, category_b, post_solve=self._record)

    def _record(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        shape_a, shape_b = arbiter.shapes
        impulse = arbiter.total_impulse
        self.contacts.append(
            Contact(
                shape_a.body,
                shape_b.body,
                shape_a.collision_type,
                shape_b.collision_type,
                float(np.hypot(impulse.x, impulse.y)),
            )
        )

    def drain(self) -> list[Contact]:
        """Return the contacts seen since the last call and start a new list."""
        contacts, self.contacts = self.contacts, []
        return contacts


_STATE_FIELDS = (
    pymunk.batch.BodyFields.ANGLE
    | pymunk.batch.BodyFields.POSITION
    | pymunk.batch.BodyFields.VELOCITY
    | pymunk.batch.BodyFields.ANGULAR_VELOCITY
)
_VELOCITY_FIELDS = pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY


class BodyStates:
    """Batched access to the dynamic bodies of one space, or of several spaces in turn.

    pymunk's batch API visits the dynamic bodies in the order they were added, then the
    static ones. ``read()`` returns an (n_dynamic, 6) float64 array of
    ``angle, x, y, vx, vy, omega``; ``write_velocities(v)`` takes an (n_dynamic, 3) array of
    ``vx, vy, omega``. Removing a body from the space reorders pymunk's array, so
    simulations that use this class keep their bodies in the space for the whole episode
    (a retired robot is parked: its shapes stop colliding and its velocity is held at 0).

    With a list of spaces (and a list of their dynamic body counts), the rows are the first
    space's dynamic bodies, then the second's, and so on; a read is still one buffer.

    Pickling and copying keep the spaces and counts; the batch buffers are made anew.
    """

    def __init__(self, space: pymunk.Space | list[pymunk.Space], n_dynamic: int | list[int]):
        self.spaces = [space] if isinstance(space, pymunk.Space) else list(space)
        self._counts = [n_dynamic] if isinstance(space, pymunk.Space) else [int(n) for n in n_dynamic]
        if len(self._counts) != len(self.spaces):
            raise ValueError(f"BodyStates: {len(self.spaces)} spaces but {len(self._counts)} dynamic body counts")
        self.n_dynamic = sum(self._counts)
        self._build_buffers()

    def _build_buffers(self) -> None:
        """Make the batch buffers (cffi objects, which neither pickle nor copy) for the spaces."""
        self._read_buffer = pymunk.batch.Buffer()
        self._writes: list[tuple[pymunk.Space, pymunk.batch.Buffer, np.ndarray, int, int]] = []
        dynamic_rows, row = [], 0
        for space, count in zip(self.spaces, self._counts):
            # The bodies the batch API visits in this space (its static body only if it holds
            # shapes): the rows it adds to a read, and the records a write must hold.
            self._read_buffer.clear()
            pymunk.batch.get_space_bodies(space, _STATE_FIELDS, self._read_buffer)
            n_visited = np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).size // 6
            rows = np.zeros((n_visited, 3))
            buffer = pymunk.batch.Buffer()
            buffer.set_float_buf(rows.reshape(-1))
            start = len(dynamic_rows)
            self._writes.append((space, buffer, rows, start, start + count))
            dynamic_rows.extend(range(row, row + count))
            row += n_visited
        self._dynamic_rows = np.asarray(dynamic_rows, dtype=np.intp)  # rows of a read's buffer

    def __getstate__(self) -> dict:
        # The buffers are rebuilt on first use after unpickling: the spaces may still be being
        # unpickled (their bodies not yet added) when this object's state is set.
        return {"spaces": self.spaces, "_counts": self._counts, "n_dynamic": self.n_dynamic}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._read_buffer = None

    def _ensure_buffers(self) -> None:
        if self._read_buffer is None:
            self._build_buffers()

    def read(self) -> np.ndarray:
        self._ensure_buffers()
        self._read_buffer.clear()
        for space in self.spaces:
            pymunk.batch.get_space_bodies(space, _STATE_FIELDS, self._read_buffer)
        rows = np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).reshape(-1, 6)
        if len(self.spaces) == 1:
            return rows[: self.n_dynamic].copy()
        return rows.take(self._dynamic_rows, axis=0)

    def write_velocities(self, velocities: np.ndarray) -> None:
        self._ensure_buffers()
        for space, buffer, rows, start, stop in self._writes:
            rows[: stop - start] = velocities[start:stop]
            pymunk.batch.set_space_bodies(space, _VELOCITY_FIELDS, buffer)
