"""Batched reads and writes of the dynamic bodies' states (race cars, robots), with pymunk's
batch iterators called directly.

:class:`FastBodyStates` gives what :class:`robo_arena.sim.world.BodyStates` gives for the same
spaces and body counts: ``read()``, an (n, 6) float64 array of ``angle, x, y, vx, vy, omega``
(the dynamic bodies, space after space), and ``write_velocities(v)`` of an (n, 3) array of
``vx, vy, omega``. It calls the C iterators that ``pymunk.batch.get_space_bodies`` and
``set_space_bodies`` call, through pymunk's own cffi module, with the call's C structs made
once and the records written straight into (and read straight from) numpy arrays held here:
the environments read every body's state once per physics sub-step, and pymunk's wrappers
build those structs anew on each call. Where pymunk's cffi module does not
offer these names, the class is :class:`~robo_arena.sim.world.BodyStates` itself.

The reads go to a C array that pymunk allocates (and may grow, should a space gain bodies),
from which one ``memmove`` copies the records into the numpy array returned; a read that
finds another number of records than the spaces had when the buffers were made raises
RuntimeError. The writes are read by the C side from numpy arrays held here (the set iterator
only reads them). Like ``BodyStates``, it expects the spaces to keep their bodies (the race
parks a retired car and a captured prey is parked too; shapes may come and go).

Pickling and copying keep the spaces and counts; the buffers are made anew on first use.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch

from robo_arena.sim.world import BodyStates

_FIELDS = pymunk.batch.BodyFields
STATE_FIELDS = _FIELDS.ANGLE | _FIELDS.POSITION | _FIELDS.VELOCITY | _FIELDS.ANGULAR_VELOCITY  # BodyStates's
VELOCITY_FIELDS = _FIELDS.VELOCITY | _FIELDS.ANGULAR_VELOCITY

try:  # pymunk's cffi module, as pymunk.batch uses it
    from pymunk._chipmunk import ffi as _ffi
    from pymunk._chipmunk import lib as _lib

    _GET = _ffi.addressof(_lib, "pmSpaceBodyGetIteratorFuncBatched")
    _SET = _ffi.addressof(_lib, "pmSpaceBodySetIteratorFuncBatched")
    _EACH_BODY = _lib.cpSpaceEachBody
    _ffi.new("pmBatchedData *"), _ffi.new("pmFloatArray *"), _ffi.new("pmIntArray *")
except Exception:  # pragma: no cover - depends on the pymunk build
    _ffi = None



def fast_body_states(spaces: list[pymunk.Space], counts: list[int]) -> FastBodyStates | BodyStates:
    """A :class:`FastBodyStates` of ``spaces`` (``counts[i]`` dynamic bodies in ``spaces[i]``), or a
    :class:`~robo_arena.sim.world.BodyStates` where pymunk's cffi module lacks the iterators."""
    return FastBodyStates(spaces, counts) if _ffi is not None else BodyStates(spaces, counts)


class FastBodyStates:
    """:class:`~robo_arena.sim.world.BodyStates`'s reads and writes (see the module docstring)."""

    def __init__(self, spaces: list[pymunk.Space], counts: list[int]):
        self.spaces = list(spaces)
        self._counts = [int(count) for count in counts]
        if len(self._counts) != len(self.spaces):
            raise ValueError(f"FastBodyStates: {len(self.spaces)} spaces but {len(self._counts)} dynamic body counts")
        self.n_dynamic = sum(self._counts)
        self._bound = False

    def __getstate__(self) -> dict:
        return {"spaces": self.spaces, "_counts": self._counts, "n_dynamic": self.n_dynamic}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bound = False  # the spaces may still be being unpickled: bind on first use

    def _bind(self) -> None:
        """Make the buffers and C structs for the spaces as they are now."""
        visited = []  # bodies each space's batch visits: its dynamic ones, then the static one with shapes
        probe = pymunk.batch.Buffer()
        for space in self.spaces:
            probe.clear()
            pymunk.batch.get_space_bodies(space, STATE_FIELDS, probe)
            visited.append(np.frombuffer(probe.float_buf(), dtype=np.float64).size // 6)
        total = sum(visited)
        # a C array of pymunk's (freed with this object), with room to spare so that it never grows
        floats = _ffi.gc(_lib.pmFloatArrayNew(6 * total + 16), _lib.pmFloatArrayFree)
        ints = _ffi.new("pmIntArray *")
        data = _ffi.new("pmBatchedData *")
        data.fields = STATE_FIELDS.value
        data.floatArray = floats
        data.intArray = ints
        self._read_floats, self._read_data = floats, (data, ints)
        self._read_rows = np.empty((total, 6))
        self._expected_floats = 6 * total
        self._space_pointers = [space._space for space in self.spaces]  # noqa: SLF001 (pymunk's cffi handle)
        dynamic_rows, writes, row, start = [], [], 0, 0
        for space, count, seen in zip(self.spaces, self._counts, visited):
            dynamic_rows.extend(range(row, row + count))
            rows = np.zeros((seen, 3))
            floats, data = self._records(rows, VELOCITY_FIELDS)
            writes.append((space._space, rows, floats, data, start, start + count))  # noqa: SLF001
            row += seen
            start += count
        self._writes = writes
        self._dynamic_rows = np.asarray(dynamic_rows, dtype=np.intp)
        self._one_space = len(self.spaces) == 1
        self._bound = True

    @staticmethod
    def _records(rows: np.ndarray, fields):
        """The C float array over ``rows``, full, for the set iterator to read, and a tuple of
        the batch struct that names it and ``fields``, with every object the structs point at
        (kept alive with them)."""
        memory = _ffi.from_buffer(rows)
        floats = _ffi.new("pmFloatArray *")
        floats.arr = _ffi.cast("cpFloat *", memory)
        floats.max = rows.size
        floats.num = rows.size
        ints = _ffi.new("pmIntArray *")
        data = _ffi.new("pmBatchedData *")
        data.fields = fields.value
        data.floatArray = floats
        data.intArray = ints
        return floats, (data, ints, memory, rows)

    def read(self) -> np.ndarray:
        """(n, 6) ``angle, x, y, vx, vy, omega`` of the dynamic bodies, space after space (a new array)."""
        if not self._bound:
            self._bind()
        floats, data = self._read_floats, self._read_data[0]
        floats.num = 0
        for pointer in self._space_pointers:
            _EACH_BODY(pointer, _GET, data)
        if floats.num != self._expected_floats:
            raise RuntimeError(f"FastBodyStates: the spaces now hold {floats.num // 6} bodies the batch visits, "
                               f"not {self._expected_floats // 6}; bodies must stay in their spaces")
        if self._one_space:  # its dynamic bodies come first
            rows = np.empty((self.n_dynamic, 6))
            _ffi.memmove(rows, floats.arr, rows.nbytes)
            return rows
        _ffi.memmove(self._read_rows, floats.arr, self._read_rows.nbytes)
        return self._read_rows.take(self._dynamic_rows, axis=0)

    def write_velocities(self, velocities: np.ndarray) -> None:
        """Set ``vx, vy, omega`` (n, 3) of the dynamic bodies, space after space."""
        if not self._bound:
            self._bind()
        for pointer, rows, floats, data, start, stop in self._writes:
            rows[: stop - start] = velocities[start:stop]
            floats.num = 0  # the set iterator reads the records from the start
            _EACH_BODY(pointer, _SET, data[0])
            floats.num = rows.size
