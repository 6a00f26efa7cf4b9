"""Benchmark grids: methods x tasks x seeds, each finished run one record in a run store.

``run_grid`` runs every cell of a grid that its results directory's run store
(:mod:`robo_arena.bench.store`) has not finished: each cell is claimed before it starts, so
concurrent grids on one directory share the work, and each finished run is appended to
``results.jsonl`` (flushed and fsynced), so an interrupted grid loses nothing that had finished.
A cell is known by the hash of everything that decides its result (task and its settings,
budget, method and all its settings, seed, package version): a changed budget or method
setting is a new run; a cell named twice runs once.

Runs are independent units of work, run serially, in a local process pool or on a Dask
cluster (:mod:`robo_arena.bench.executors`); each is seeded only by its own seed, so the
results do not depend on the executor (wall times aside). A run lost with its pool worker
(killed, out of memory) is resubmitted once, alone in a fresh pool; lost again, it is recorded
as failed with the reason, and the grid goes on.
"""

from __future__ import annotations

import concurrent.futures
import functools
import logging
import os
import platform
import tempfile
import time
from collections import deque
from concurrent.futures import Executor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robo_arena.bench.executors import KINDS, SerialExecutor, make_executor, n_workers_of
from robo_arena.bench.methods import check_method, make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.provenance import provenance, run_settings
from robo_arena.bench.store import RESULTS_FILE, RunStore, append_result, load_results, run_key  # noqa: F401
from robo_arena.bench.tasks import check_budget, check_cost_budget, get_task
from robo_arena.errors import UserError

EXECUTORS = KINDS
REPORT_FILES = ("report.md", "marl_eval.json", "runs.csv")
WAIT_POLL_S = 0.5  # how often a grid looks whether runs claimed by other processes are done

log = logging.getLogger(__name__)


def cost_name(record: dict) -> str:
    """What a result record's ``cost`` counts: ``"attempts"`` under the attempts rule, else the
    task's counter (``cost_name``)."""
    return "attempts" if record.get("cost_rule") == "attempts" else record.get("cost_name", "cost")


@dataclass(frozen=True)
class RunSpec:
    """One cell of a grid (plain data, so it travels to worker processes)."""

    task: str
    method: str
    seed: int
    budget: int | None = None
    target: float | None = None
    cost_budget: int | None = None  # stop once the cost can no longer stay below it (monitor)

    @property
    def task_id(self) -> str:
        return self.make_task().id

    def make_task(self):
        overrides = {} if self.target is None else {"target": self.target}
        return get_task(self.task, **overrides)

    def settings(self, method=None) -> dict:
        """Everything that decides this run's result (:func:`~robo_arena.bench.provenance.run_settings`)."""
        task = self.make_task()
        budget = task.budget if self.budget is None else check_budget(self.budget)
        return run_settings(task, budget, self.method, make_method(self.method) if method is None else method,
                            self.seed, self.cost_budget)

    def key(self) -> str:
        """The run store's key: the hash of :meth:`settings`."""
        return run_key(self.settings())

    def check(self) -> None:
        """ValueError naming what is wrong (task, method, seed, budget, target), before any run starts."""
        self.make_task()  # an unknown task or a target the task does not allow
        check_method(self.method, self.make_task())  # a method that does not fit the task, too
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed < 2**32:
            raise ValueError(f"seed={self.seed!r} is not allowed; allowed: a whole number from 0 to 2**32 - 1")
        if self.budget is not None:
            check_budget(self.budget)
        if self.cost_budget is not None:
            check_cost_budget(self.cost_budget, self.make_task())


def _watchers(spec: RunSpec, task, budget: int, progress: bool, tensorboard) -> list:
    """The run's watchers (:mod:`robo_arena.bench.watchers`): its progress bar (``progress``)
    and its TensorBoard scalars (``tensorboard``: the folder of every run's logs)."""
    from robo_arena.bench import watchers

    chosen = []
    if progress:
        chosen.append(watchers.ProgressBar(budget, f"{spec.method} seed {spec.seed}"))
    if tensorboard is not None:
        chosen.append(watchers.TensorBoardScalars(watchers.run_log_dir(tensorboard, task.id, spec.method, spec.seed)))
    return chosen


def run_one(spec: RunSpec, progress: bool = False, tensorboard: str | os.PathLike | None = None) -> dict:
    """Train one method on one task with one seed; return the result record.

    ``progress``: show a bar of the run (agent-steps against the budget, cost so far) on a
    terminal; ``tensorboard``: a folder to log the run's scalars in (its own sub-folder
    ``<task>/<method>/seed<k>``). Neither changes the result."""
    spec.check()
    task = spec.make_task()
    method = make_method(spec.method)
    settings = spec.settings(method)
    monitor = LearningCostMonitor(task, budget=spec.budget, cost_budget=spec.cost_budget)
    watchers = _watchers(spec, task, monitor.budget, progress, tensorboard)
    for watcher in watchers:
        monitor.watch(watcher)
    np.random.seed(spec.seed)  # for any library that still reads the global generator
    started = time.perf_counter()
    try:
        method.train(task, monitor, spec.seed)
        reason = "returned"  # the method stopped by itself before success or budget
    except TrainingStopped as stop:
        reason = stop.reason
    finally:
        for watcher in watchers:
            watcher.close()
    record = monitor.summary()
    if record["bypassed"]:
        reason = "bypassed"
    cost = record["cost_at_success"] if record["solved"] else record["cost"]
    return {
        "task": task.id,
        "method": spec.method,
        "seed": spec.seed,
        "budget": monitor.budget,
        **({"cost_budget": monitor.cost_budget} if monitor.cost_budget is not None else {}),
        "target": task.target,
        "solved": record["solved"],
        "stop_reason": reason,
        "cost": cost,
        "cost_name": "attempts" if task.cost_rule == "attempts" else task.cost,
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
        "key": run_key(settings),
        "run": settings,
        "provenance": provenance(),
    }


def _writable_dir(folder: Path, what: str) -> None:
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise UserError(f"{what}: cannot write in {str(folder)!r} ({error.strerror or error})") from None


def check_results_dir(results_dir: str | os.PathLike, files=(RESULTS_FILE, *REPORT_FILES), option: str = "--out") -> None:
    """UserError unless ``results_dir`` is (or can be made) a writable directory whose result
    and report files can be written; creates nothing."""
    path = Path(results_dir)
    what = f"{option} {str(path)!r}"
    if path.exists() and not path.is_dir():
        raise UserError(f"{what} is a file; allowed: a results directory (existing or new)")
    if not path.exists():
        ancestor = path.parent
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise UserError(f"{what}: {str(ancestor)!r} is a file, so the results directory cannot be made")
        _writable_dir(ancestor, what)
        return
    _writable_dir(path, what)
    for name in files:
        file = path / name
        if file.exists() and (file.is_dir() or not os.access(file, os.W_OK)):
            raise UserError(f"{what}: {name} there is {'a directory' if file.is_dir() else 'not writable'}")


def _unique(specs: list[RunSpec]) -> dict[str, RunSpec]:
    """Key -> spec, each run once, in the order first named."""
    cells: dict[str, RunSpec] = {}
    for spec in specs:
        cells.setdefault(spec.key(), spec)
    return cells


class _Scheduler:
    """Claims runs one at a time as workers free up, records them, replaces a broken pool."""

    def __init__(self, store: RunStore, cells: dict[str, RunSpec], make_pool, pool, bar, run=run_one):
        self.store, self.cells, self.make_pool, self.pool, self.bar = store, cells, make_pool, pool, bar
        self.run_cell = run  # run_one, or run_one with its watchers' options
        self.queue = deque(cells)
        self.suspects: deque[str] = deque()  # lost with a dead worker once: rerun alone
        self.elsewhere: set[str] = set()  # claimed by another live process
        self.in_flight: dict = {}  # future -> key
        self.lost = {}  # key -> times lost with a worker

    def _submit(self, key: str) -> None:
        self.in_flight[self.pool.submit(self.run_cell, self.cells[key])] = key

    def _fill(self) -> None:
        if self.suspects and not self.in_flight and not self.queue:
            key = self.suspects.popleft()
            self._submit(key)  # alone: if it dies again, it is the one that kills its worker
            return
        if self.in_flight and self.in_flight_suspect():
            return
        while self.queue and len(self.in_flight) < n_workers_of(self.pool):
            key = self.queue.popleft()
            state = self.store.claim(key)
            if state == "claimed":
                self._submit(key)
            elif state == "busy":
                self.elsewhere.add(key)

    def in_flight_suspect(self) -> bool:
        return any(key in self.lost for key in self.in_flight.values())

    def _recheck_elsewhere(self) -> None:
        for key in list(self.elsewhere):
            status = self.store.status(key)
            if status in ("done", "failed"):
                self.elsewhere.discard(key)
            elif self.store.claim(key) == "claimed":  # its process died: take it over
                self.elsewhere.discard(key)
                self.queue.append(key)
                log.info("run %s: its claiming process is gone; taken over", key[:12])
            # else still running elsewhere (or claimed again, "busy")

    def run(self) -> None:
        while self.queue or self.suspects or self.in_flight or self.elsewhere:
            self._fill()
            if not self.in_flight:
                if self.queue or self.suspects:
                    continue
                time.sleep(WAIT_POLL_S)
                self._recheck_elsewhere()
                continue
            done = _first_completed(list(self.in_flight))
            broken = False
            for future in done:
                key = self.in_flight.pop(future)
                try:
                    result = future.result()
                except BrokenProcessPool as error:
                    broken = True
                    self._lost(key, f"its worker process died ({type(error).__name__}: {error})")
                    continue
                except Exception as error:  # noqa: BLE001 - a Dask worker that died every retry
                    if type(error).__name__ != "KilledWorker":
                        raise
                    self._fail(key, f"its Dask worker died on every retry ({error})")
                    continue
                self.store.record(key, result)
                self._progress(result)
            if broken:
                self._replace_pool()
            if self.elsewhere and not self.queue:
                self._recheck_elsewhere()

    def _lost(self, key: str, reason: str) -> None:
        self.lost[key] = self.lost.get(key, 0) + 1
        if self.lost[key] >= 2:
            self._fail(key, reason)
        else:
            log.warning("run %s (%s): %s; resubmitted once", key[:12], _label(self.cells[key]), reason)
            self.suspects.append(key)

    def _fail(self, key: str, reason: str) -> None:
        log.error("run %s (%s) failed: %s", key[:12], _label(self.cells[key]), reason)
        self.store.fail(key, reason)
        if self.bar is not None:
            self.bar.update(1)

    def _replace_pool(self) -> None:
        """All runs still in the broken pool are lost with it; a fresh pool takes over."""
        for future, key in list(self.in_flight.items()):
            error = future.exception()  # waits: a broken pool fails every future it holds
            if error is None:
                self.store.record(key, future.result())
                self._progress(future.result())
            elif isinstance(error, BrokenProcessPool):
                self._lost(key, f"its worker process died ({type(error).__name__}: {error})")
            else:
                raise error
        self.in_flight.clear()
        self.pool.shutdown(wait=True)
        self.pool = self.make_pool()

    def _progress(self, result: dict) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"{result['method']} seed {result['seed']}: cost {result['cost']}")
            self.bar.update(1)


def _first_completed(futures: list) -> set:
    """The finished ones of ``futures`` (concurrent or Dask futures), once one has finished."""
    if all(isinstance(future, concurrent.futures.Future) for future in futures):
        return concurrent.futures.wait(futures, return_when=concurrent.futures.FIRST_COMPLETED).done
    from distributed import wait

    return set(wait(futures, return_when="FIRST_COMPLETED").done)


def _label(spec: RunSpec) -> str:
    return f"{spec.task}, {spec.method}, seed {spec.seed}"


def run_grid(
    specs: list[RunSpec],
    results_dir: str | os.PathLike,
    executor: str | Executor = "serial",
    n_workers: int | None = None,
    progress: bool = True,
    scheduler: str | None = None,
    tensorboard: str | os.PathLike | None = None,
) -> list[dict]:
    """Run the cells of ``specs`` that are not finished yet; return the grid's records.

    ``executor``: "serial", "process", "dask" or an executor of your own; ``scheduler``: the
    address of an existing Dask scheduler (with ``executor="dask"``). Waits for the cells that
    concurrent grids on ``results_dir`` are running, so that on return every cell is finished
    (or recorded failed, logged as an error). ``progress``: a bar of the grid's runs on a
    terminal and, with the serial executor, one of the running run (:func:`run_one`);
    ``tensorboard``: the folder of every run's TensorBoard scalars.
    """
    for spec in specs:  # bad input fails here, not in a worker after other runs have started
        spec.check()
    check_results_dir(results_dir)
    cells = _unique(specs)
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    store = RunStore(results_dir)
    owned = isinstance(executor, str)
    pool = None
    try:
        store.sync()
        todo = {key: spec for key, spec in cells.items() if store.status(key) != "done"}
        bar = None
        if todo:
            if owned:
                make_pool = functools.partial(make_executor, executor, n_workers, scheduler=scheduler)
            else:  # a broken pool of the caller's is replaced by one of ours of its size
                make_pool = functools.partial(concurrent.futures.ProcessPoolExecutor, n_workers_of(executor))
            pool = make_pool() if owned else executor
            if progress:
                from tqdm.auto import tqdm

                bar = tqdm(total=len(todo), desc="grid", unit="run", disable=None)  # off unless a terminal
            run_bar = progress and isinstance(pool, SerialExecutor)  # a worker's bar would garble the grid's
            cell = functools.partial(run_one, progress=run_bar, tensorboard=None if tensorboard is None else str(tensorboard))
            run = _Scheduler(store, todo, make_pool, pool, bar, run=cell)
            try:
                run.run()
            finally:
                pool = run.pool
                store.release(todo)  # the claims of runs this process did not finish
                if bar is not None:
                    bar.close()
        failed = store.failures(cells)
        for key, reason in failed.items():
            log.error("run %s (%s) failed: %s", key[:12], _label(cells[key]), reason)
        return store.records(cells)
    finally:
        if pool is not None and (owned or pool is not executor):
            pool.shutdown()
        store.close()
