"""The Method protocol: what the harness asks of every learning method.

A method trains on a task with the monitor's environments and a seed, and returns a
controller. It never counts its own cost: the monitor does. Training ends when the monitor
raises :class:`~robo_arena.bench.monitor.TrainingStopped` (solved, or budget spent); a
method should let that exception propagate (the harness catches it), and must not build
environments of its own.

Methods are registered by name as zero-argument factories (:mod:`robo_arena.bench.registry`:
an entry point in the group ``robo_arena.methods``, or :func:`register_method`), so that a grid
can name them in plain data and build them inside worker processes. :data:`METHODS` is the
registry as a ``{name: factory}`` mapping.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from robo_arena.bench.monitor import LearningCostMonitor
from robo_arena.bench.reference_methods import BBRMethod, RandomMethod
from robo_arena.bench.registry import REGISTRY, MethodTable, check_method, make_method, register_method
from robo_arena.bench.tasks import Task


@runtime_checkable
class Method(Protocol):
    """A learning method. ``name`` is how results and reports refer to it."""

    name: str

    def train(self, task: Task, monitor: LearningCostMonitor, seed: int) -> Any:
        """Train until the monitor stops it; return the controller learned so far."""


METHODS = MethodTable(REGISTRY)

__all__ = ["BBRMethod", "METHODS", "Method", "RandomMethod", "check_method", "make_method", "register_method"]
