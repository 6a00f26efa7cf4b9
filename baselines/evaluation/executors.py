"""Executors for population evaluation: the harness's executors, :mod:`robo_arena.bench.executors`.

One implementation serves grids and evolution runs; this module re-exports it under the names
the evolution code and its users import (``make_executor``, ``SerialExecutor``,
``DaskExecutor``, ``n_workers_of``, ``map_in_order``, ``KINDS``).
"""

from robo_arena.bench.executors import (  # noqa: F401
    DASK_INSTALL,
    KINDS,
    DaskExecutor,
    SerialExecutor,
    local_cluster,
    make_executor,
    map_in_order,
    n_workers_of,
)

__all__ = ["DASK_INSTALL", "KINDS", "DaskExecutor", "SerialExecutor", "local_cluster", "make_executor",
           "map_in_order", "n_workers_of"]
