"""Exports of a results directory's run records for the tools researchers use.

* :func:`marl_eval_export`: marl-eval's JSON layout in full, which its ``data_process_pipeline``
  and ``create_matrices_for_rliable`` read: ``env -> task -> algorithm -> run ->`` one entry
  ``step_<k>`` per point of a common step grid (``step_count`` and the metrics there) and
  ``absolute_metrics`` (the run's final figures). Every metric is a list (marl-eval's evaluation
  episodes; a run record gives one value).
* :func:`rliable_score_matrices`: ``{method: (runs, tasks) array}`` of one figure, the score
  dictionary that rliable's ``get_interval_estimates`` and plots take.
* :func:`write_runs_csv`: a tidy CSV, one row per run, one column per scalar field of the
  records (nested dicts flattened to ``outer.inner``; the curve and evaluations, which are
  series, are left out).

marl-eval and rliable assume a complete grid: every method of a task on the same seeds, and every
task of an environment with the same methods; on any other grid their functions fail.
:func:`complete_grid` keeps the largest such part of a set of records (the marl-eval export does
by default); the CSV always holds every run.
"""

from __future__ import annotations

import csv
import os
from collections import defaultdict
from pathlib import Path

import numpy as np

MARL_EVAL_STEPS = 20  # points of the common step grid of each task
# The first columns of the CSV, in this order; any other scalar field follows, sorted by name.
RUN_COLUMNS = (
    "task", "method", "seed", "solved", "cost", "cost_name", "target", "best_progress", "budget",
    "env_steps", "agent_steps", "episodes", "wall_time", "stop_reason", "bypassed",
)
SERIES_FIELDS = ("curve", "evaluations")


def _run_key(result: dict) -> str:
    return f"seed_{result['seed']}"


def _state_at(result: dict, agent_steps: float) -> tuple[float, float, float]:
    """(cost so far, best progress so far, solved so far: 0 or 1) of a run after ``agent_steps``
    agent-steps: its last curve sample at or before then (the first sample before the curve
    starts); past the run's end, its final figures."""
    if agent_steps >= result["agent_steps"] or not result.get("curve"):
        return float(result["cost"]), float(result.get("best_progress", 0.0)), float(bool(result["solved"]))
    curve = result["curve"]
    at = max(0, int(np.searchsorted([sample[0] for sample in curve], agent_steps, side="right")) - 1)
    _, cost, progress = curve[at]
    return float(cost), float(progress), 0.0


def _environment(task: str) -> str:
    return task.partition("-")[0]


def complete_grid(results: list[dict]) -> tuple[list[dict], list[dict]]:
    """``(kept, dropped)``: of each environment's records, those of the methods that ran every
    task of it, on the seeds that every such (task, method) cell ran; ``dropped`` is the rest."""
    by_env: dict[str, list[dict]] = defaultdict(list)
    for result in results:
        by_env[_environment(result["task"])].append(result)
    keep_ids = set()
    for runs in by_env.values():
        tasks = {r["task"] for r in runs}
        cells: dict[tuple, set] = defaultdict(set)
        for r in runs:
            cells[(r["task"], r["method"])].add(r["seed"])
        methods = {m for (_, m) in cells if all((t, m) in cells for t in tasks)}
        seeds = set.intersection(*(cells[(t, m)] for t in tasks for m in methods)) if methods else set()
        keep_ids.update(id(r) for r in runs if r["method"] in methods and r["seed"] in seeds)
    kept = [r for r in results if id(r) in keep_ids]
    return kept, [r for r in results if id(r) not in keep_ids]


def marl_eval_export(results: list[dict], n_steps: int = MARL_EVAL_STEPS, complete: bool = True) -> dict:
    """The run records in marl-eval's layout (see the module docstring); with ``complete``
    (default) only those of :func:`complete_grid`, the part that marl-eval's functions can take.

    The environment is the task name's first word (``race`` of ``race-clean-laps-v0``). A task's
    step grid is ``n_steps`` points evenly spaced up to the longest of its runs in agent-steps;
    at each point a run has ``learning_cost`` and ``progress`` so far and ``solved`` (1 from the
    point it stopped on success). ``absolute_metrics``: the same three, final (marl-eval's
    sample-efficiency matrices need every absolute metric at every step; the steps and wall time
    of a run are in the CSV).
    """
    if complete:
        results = complete_grid(results)[0]
    by_task: dict[str, list[dict]] = defaultdict(list)
    for result in results:
        by_task[result["task"]].append(result)
    tree: dict = {}
    for task, runs in by_task.items():
        env = _environment(task)
        horizon = max(max(int(r["agent_steps"]) for r in runs), n_steps)
        counts = [round(horizon * (k + 1) / n_steps) for k in range(n_steps)]
        algorithms = tree.setdefault(env, {}).setdefault(task, {})
        for result in runs:
            entry: dict = {}
            for k, count in enumerate(counts):
                cost, progress, solved = _state_at(result, count)
                entry[f"step_{k}"] = {"step_count": count, "learning_cost": [cost], "progress": [progress],
                                      "solved": [solved]}
            entry["absolute_metrics"] = {
                "learning_cost": [float(result["cost"])],
                "solved": [float(bool(result["solved"]))],
                "progress": [float(result.get("best_progress", 0.0))],
            }
            algorithms.setdefault(result["method"], {})[_run_key(result)] = entry
    return tree


def rliable_score_matrices(results: list[dict], field: str = "cost", tasks: list[str] | None = None) -> dict:
    """``{method: array}`` of the records' ``field`` (``cost``, ``solved``, ``best_progress``, ...),
    each array (runs, tasks): one row per seed in increasing order, one column per task of
    ``tasks`` (default: every task, in order of first appearance). Raises ValueError when a method
    lacks a task or its tasks differ in seeds (rliable needs one matrix per method)."""
    tasks = list(dict.fromkeys(r["task"] for r in results)) if tasks is None else list(tasks)
    cells: dict[str, dict[str, dict]] = defaultdict(lambda: defaultdict(dict))
    for result in results:
        if result["task"] in tasks:
            cells[result["method"]][result["task"]][result["seed"]] = float(result[field])
    matrices = {}
    for method, by_task in cells.items():
        missing = [task for task in tasks if task not in by_task]
        if missing:
            raise ValueError(f"rliable_score_matrices: method {method!r} has no runs on task(s) {missing}")
        seeds = sorted(by_task[tasks[0]])
        for task in tasks:
            if sorted(by_task[task]) != seeds:
                raise ValueError(f"rliable_score_matrices: method {method!r} ran seeds {sorted(by_task[task])} "
                                 f"on {task!r} but {seeds} on {tasks[0]!r}")
        matrices[method] = np.array([[by_task[task][seed] for task in tasks] for seed in seeds])
    return matrices


def _flatten(record: dict, prefix: str = "") -> dict:
    row = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            row.update(_flatten(value, f"{name}."))
        elif not isinstance(value, (list, tuple)):
            row[name] = value
    return row


def runs_table(results: list[dict]) -> tuple[list[str], list[dict]]:
    """The CSV's columns and rows (one flat dict per run; see the module docstring)."""
    rows = [_flatten({k: v for k, v in result.items() if k not in SERIES_FIELDS}) for result in results]
    present = set().union(*rows) if rows else set()
    columns = [c for c in RUN_COLUMNS if c in present] + sorted(present - set(RUN_COLUMNS))
    return columns, rows


def write_runs_csv(results: list[dict], path: str | os.PathLike) -> Path:
    """Write :func:`runs_table` as a CSV file (a field a run lacks is an empty cell)."""
    columns, rows = runs_table(results)
    path = Path(path)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows(rows)
    return path
