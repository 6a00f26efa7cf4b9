"""Benchmark grids: methods x tasks x seeds, each finished run one JSON line.

``run_grid`` runs every (task, method, seed) not yet in ``results_dir/results.jsonl`` and
appends each finished run as one line (flushed and fsynced), so an interrupted grid loses
nothing that had finished and a re-run skips it. Runs are independent units of work, so the
grid runs them serially, in a local process pool or on a Dask cluster through one
``concurrent.futures``-style ``map``; each run is seeded only by its own seed, so the results
do not depend on the executor (wall times aside).
"""

from __future__ import annotations

import json
import os
import platform
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robo_arena.bench.methods import check_method, make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import check_budget, get_task

RESULTS_FILE = "results.jsonl"
EXECUTORS = ("serial", "process", "dask")


@dataclass(frozen=True)
class RunSpec:
    """One cell of a grid (plain data, so it travels to worker processes)."""

    task: str
    method: str
    seed: int
    budget: int | None = None
    target: float | None = None

    @property
    def task_id(self) -> str:
        return self.make_task().id

    def make_task(self):
        overrides = {} if self.target is None else {"target": self.target}
        return get_task(self.task, **overrides)

    def key(self) -> tuple:
        return (self.task_id, self.method, self.seed)

    def check(self) -> None:
        """ValueError naming what is wrong (task, method, seed, budget, target), before any run starts."""
        self.make_task()  # an unknown task or a target the task does not allow
        check_method(self.method)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed < 2**32:
            raise ValueError(f"seed={self.seed!r} is not allowed; allowed: a whole number from 0 to 2**32 - 1")
        if self.budget is not None:
            check_budget(self.budget)


def run_one(spec: RunSpec) -> dict:
    """Train one method on one task with one seed; return the result record."""
    spec.check()
    task = spec.make_task()
    method = make_method(spec.method)
    monitor = LearningCostMonitor(task, budget=spec.budget)
    np.random.seed(spec.seed)  # for any library that still reads the global generator
    started = time.perf_counter()
    try:
        method.train(task, monitor, spec.seed)
        reason = "returned"  # the method stopped by itself before success or budget
    except TrainingStopped as stop:
        reason = stop.reason
    record = monitor.summary()
    if record["bypassed"]:
        reason = "bypassed"
    cost = record["cost_at_success"] if record["solved"] else record["cost"]
    return {
        "task": task.id,
        "method": spec.method,
        "seed": spec.seed,
        "budget": monitor.budget,
        "target": task.target,
        "solved": record["solved"],
        "stop_reason": reason,
        "cost": cost,
        "cost_name": task.cost,
        "env_steps": record["env_steps_at_success"] if record["solved"] else record["env_steps"],
        "agent_steps": record["agent_steps_at_success"] if record["solved"] else record["agent_steps"],
        "episodes": record["episodes"],
        "best_progress": record["best_progress"],
        "wall_time": time.perf_counter() - started,
        "curve": record["curve"],
        "evaluations": record["evaluations"],
        "bypassed": record["bypassed"],
        # every axis (robo_arena.bench.monitor): the attempts rule's figure beside the task's cost
        "cost_rule": record["cost_rule"],
        "attempts": record["attempts"],
        "cars_destroyed": record["cars_destroyed"],
        "learner_agent_steps": record["learner_agent_steps"],
        "cpu_time": record["cpu_time_at_success"] if record["solved"] else record["cpu_time"],
        "validation_score": record["validation_score"],
        "test_score": record["test_score"],
        "score": record["score"],
        **({"race": record["race"]} if record["race"] is not None else {}),
        "python": platform.python_version(),
    }


def load_results(results_dir: str | os.PathLike) -> list[dict]:
    """Every finished run in a results directory (a torn last line is ignored)."""
    path = Path(results_dir) / RESULTS_FILE
    if not path.exists():
        return []
    results = []
    for line in path.read_text().splitlines():
        try:
            results.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a line cut short by a kill; that run is simply redone
    return results


def append_result(path: Path, result: dict) -> None:
    """Append ``result`` as one JSON line, flushed and fsynced. A last line torn by a kill is
    closed first, so the new record starts a line of its own (the torn line stays, and
    :func:`load_results` skips it)."""
    with open(path, "a+b") as handle:  # appends go to the end whatever the read position
        if handle.tell():
            handle.seek(-1, os.SEEK_END)
            if handle.read(1) != b"\n":
                handle.write(b"\n")
        handle.write((json.dumps(result, sort_keys=True) + "\n").encode("utf-8"))
        handle.flush()
        os.fsync(handle.fileno())


class _SerialExecutor:
    def completed(self, fn, items):
        return map(fn, items)

    def shutdown(self, wait=True):
        pass


def make_executor(kind: str, n_workers: int | None = None):
    """``serial``, ``process`` (a local pool) or ``dask`` (a LocalCluster on 127.0.0.1)."""
    if kind == "serial":
        return _SerialExecutor()
    if kind == "process":
        return ProcessPoolExecutor(max_workers=n_workers)
    if kind == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError as error:
            raise ImportError('the dask executor needs: pip install "robo-arena[distributed]"') from error
        cluster = LocalCluster(
            host="127.0.0.1", n_workers=n_workers or 2, threads_per_worker=1, processes=True, dashboard_address=None
        )
        return _DaskExecutor(Client(cluster))
    raise ValueError(f"executor={kind!r}; allowed: {', '.join(EXECUTORS)}")


class _DaskExecutor:
    """A ``distributed.Client`` behind the small interface the grid uses."""

    def __init__(self, client):
        self.client = client

    def completed(self, fn, items):
        from distributed import as_completed

        for future in as_completed(self.client.map(fn, list(items), pure=False)):
            yield future.result()

    def shutdown(self, wait=True):
        cluster = self.client.cluster
        self.client.close()
        if cluster is not None:
            cluster.close()


def _completed(pool, fn, items):
    """Results as each run finishes (so a kill loses only the runs still going)."""
    if hasattr(pool, "completed"):
        yield from pool.completed(fn, items)
    elif hasattr(pool, "submit"):
        from concurrent.futures import as_completed

        for future in as_completed([pool.submit(fn, item) for item in items]):
            yield future.result()
    else:
        yield from pool.map(fn, items)


def run_grid(
    specs: list[RunSpec],
    results_dir: str | os.PathLike,
    executor: str | Executor = "serial",
    n_workers: int | None = None,
    progress: bool = True,
) -> list[dict]:
    """Run the cells of ``specs`` that are not finished yet; return all results of the grid."""
    for spec in specs:  # bad input fails here, not in a worker after other runs have started
        spec.check()
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    path = results_dir / RESULTS_FILE
    finished = {(r["task"], r["method"], r["seed"]) for r in load_results(results_dir)}
    todo = [spec for spec in specs if spec.key() not in finished]
    owned = isinstance(executor, str)
    pool = make_executor(executor, n_workers) if owned else executor
    bar = None
    if progress and todo:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), desc="grid", unit="run")
    try:
        for result in _completed(pool, run_one, todo):
            append_result(path, result)
            if bar is not None:
                bar.set_postfix_str(f"{result['method']} seed {result['seed']}: cost {result['cost']}")
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if owned:
            pool.shutdown()
    wanted = {spec.key() for spec in specs}
    return [r for r in load_results(results_dir) if (r["task"], r["method"], r["seed"]) in wanted]
