"""Best / mean / worst fitness per generation of one harness run of a race neuro-evolution method.

Run: ``python benchmarks/harness_fitness_curve.py --method ga-seed003 --task race-clean-laps-v0
--target 1 --seed 0 [--budget N] --out docs/baselines/evolution_ga_seed003_harness_seed0``

The harness records what a run cost (cars destroyed, agent-steps), not what the method's
fitness did. For the race methods of :mod:`baselines.harness_methods` (``ga-seed003``,
``ga-seed003-c5``, ``rankga-seed000`` and its variants) this script repeats one cell of a
grid, ``run_one(RunSpec(task, method, seed, budget, target))``, with a recorder around the
method's algorithm: it keeps the fitness of every genome that the method ``tell``s and the
monitor's agent-steps and cost at that moment.
Nothing else changes, so the run is the grid's run (a fixed seed gives the same run): the
script prints the record's cost and agent-steps, to compare with the grid's ``results.jsonl``.

Writes ``OUT.csv`` (one row a ``tell``: round, generation, agent_steps, cost, best, mean,
worst) and ``OUT.png`` (seed 001 Fig. 3 style: best, mean and worst fitness per generation).
A GA tells once a generation; RankGA twice (after recombination and after mutation, seed 000
Algorithm 1), so its rows are half a generation apart, and it tells (distance, -time): the
fitness plotted is the distance.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

import robo_arena.bench.grid as grid
from baselines.evolution import RankGA
from baselines.harness_methods import NeuroEvolutionMethod


class _Recorder:
    """An ask/tell algorithm, unchanged, that logs the fitness of each ``tell``."""

    def __init__(self, algorithm, rows: list, monitors: list):
        self._algorithm = algorithm
        self._tells_a_generation = 2 if isinstance(algorithm, RankGA) else 1
        self._rows = rows
        self._monitors = monitors

    def ask(self):
        return self._algorithm.ask()

    def tell(self, fitness):
        values = np.asarray(fitness, dtype=float)
        distance = values[:, 0] if values.ndim == 2 else values
        record = self._monitors[-1].record
        round_ = len(self._rows)
        self._rows.append((round_, round_ / self._tells_a_generation, record.agent_steps, record.cost,
                           float(np.max(distance)), float(np.mean(distance)), float(np.min(distance))))
        return self._algorithm.tell(fitness)

    def __getattr__(self, name):
        return getattr(self._algorithm, name)


def run(method: str, task: str, seed: int, budget: int | None, target: float | None):
    """(the grid's result record, one row a tell: round, generation, agent_steps, cost, best, mean, worst)."""
    rows: list = []
    monitors: list = []
    make_method, monitor_class = grid.make_method, grid.LearningCostMonitor

    class RecordedMonitor(monitor_class):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            monitors.append(self)

    def recorded_method(name):
        learner = make_method(name)
        if not isinstance(learner, NeuroEvolutionMethod):
            raise SystemExit(f"{name} is not a race neuro-evolution method of baselines.harness_methods "
                             "(NeuroEvolutionMethod)")
        make_algorithm = learner.make_algorithm
        learner.make_algorithm = lambda n, rng: _Recorder(make_algorithm(n, rng), rows, monitors)
        return learner

    grid.make_method, grid.LearningCostMonitor = recorded_method, RecordedMonitor
    try:
        result = grid.run_one(grid.RunSpec(task, method, seed, budget=budget, target=target))
    finally:
        grid.make_method, grid.LearningCostMonitor = make_method, monitor_class
    return result, rows


def _step(rows: list) -> float:
    """Generations from one row to the next: 1 (GA) or 0.5 (RankGA)."""
    return rows[1][1] - rows[0][1] if len(rows) > 1 else 1.0


def plot(rows: list, title: str, lap: float | None, solved: bool, path: Path) -> None:
    """Best, mean and worst per generation; with ``solved``, a star where the run stopped: the
    monitor ends training inside the race that solves the task, so that generation's fitness
    is never told (on a lap target its best car has driven the lap)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, generation, _, _, best, mean, worst = (np.array(column) for column in zip(*rows))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(generation, best, label="best", color="tab:green", linewidth=0.8)
    ax.plot(generation, mean, label="mean", color="tab:blue", linewidth=0.8)
    ax.plot(generation, worst, label="worst", color="tab:red", linewidth=0.8)
    if lap is not None:
        ax.axhline(lap, color="grey", linestyle=":", label="one lap")
        if solved:
            ax.plot([generation[-1] + _step(rows)], [lap], marker="*", markersize=12, color="tab:green", linestyle="none",
                    label="solved (the run stops)")
    ax.set_xlabel("generation (from 0)")
    ax.set_ylabel("fitness: race distance (m from the start line)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default="ga-seed003")
    parser.add_argument("--task", default="race-clean-laps-v0")
    parser.add_argument("--target", type=float, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=int, default=None, help="agent-steps (default: the task's)")
    parser.add_argument("--out", type=Path, required=True, help="path without suffix: writes OUT.csv and OUT.png")
    args = parser.parse_args()
    result, rows = run(args.method, args.task, args.seed, args.budget, args.target)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(("round", "generation", "agent_steps", "cost", "best", "mean", "worst"))
        writer.writerows(rows)
    task = grid.RunSpec(args.task, args.method, args.seed, target=args.target).make_task()
    lap = None
    if task.env_name == "race_v0":
        from robo_arena.envs.race.tracks import make_track

        lap = make_track(task.env_kwargs["track"]).length
    generations = len(rows) * _step(rows)
    cost = f"{result['cost']:,} {result['cost_name'].replace('_', ' ')}"
    outcome = (f"solved in generation {generations:g} (from 0), after {cost}" if result["solved"] else
               f"not solved ({result['stop_reason']}) after {generations:g} generations, {cost}")
    title = f"{args.method} on {result['task']}, seed {args.seed}:\n{outcome}"
    plot(rows, title, lap, result["solved"], args.out.with_suffix(".png"))
    print(f"{result['task']} {args.method} seed {args.seed}: solved {result['solved']} ({result['stop_reason']}), "
          f"cost {result['cost']}, agent_steps {result['agent_steps']}, env_steps {result['env_steps']}, "
          f"{len(rows)} tells, best fitness {max(row[4] for row in rows):.1f}, "
          f"{result['wall_time']:.0f} s -> {args.out}.csv/.png")


if __name__ == "__main__":
    main()
