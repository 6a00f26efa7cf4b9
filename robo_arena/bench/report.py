"""The Markdown report of a results directory: table, survival curves, box plots, learning
curves, and an export in marl-eval's JSON layout.

``write_report(results_dir)`` writes ``report.md`` (per task and method: success rate with its
Wilson interval, the censoring count, the Kaplan-Meier median cost or "not reached", and the
restricted mean cost; :mod:`robo_arena.bench.stats` says how), ``survival_<task>.png`` (the
fraction of runs still unsolved against the cost, one step line per method),
``cost_boxplot_<task>.png`` (seed 003 Figs 4.1-4.2 style: one box per method, solved and
censored runs marked apart), ``curves_<task>.png`` (cost against agent-steps,
one line per run, beside the success measure: the best progress seen during training, or the
scores of the evaluations for tasks judged by evaluation, with the target) and
``marl_eval.json`` and ``runs.csv`` (one row per run, every scalar field of its record:
:func:`~robo_arena.bench.exports.write_runs_csv`). Race tasks that record seed 000 Table 4's figures get a second table
(finishers, best car's time, distance left and damage); runs the monitor caught stepping an
environment behind its back are listed by name.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path

from robo_arena.bench.exports import marl_eval_export, write_runs_csv
from robo_arena.bench.grid import cost_name as record_cost_name, load_results
from robo_arena.bench.stats import budgets_apart, pairwise_tests, summarise

COLUMNS = (
    "method", "runs", "reached the target [95% Wilson]", "censored", "KM median cost", "RMST (horizon)",
    "agent-steps (mean per run)", "env steps (mean per run)", "wall time (s, mean per run)",
)


HOW_TO_READ = (
    "How to read the tables: *reached the target* is k/n runs with the 95 % Wilson interval of the "
    "success rate; *censored* counts the runs that spent their budget without reaching it; *KM median "
    "cost* is the Kaplan-Meier median of the cost to reach the target (\"not reached\" when more than "
    "half the runs are censored first); *RMST* is the restricted mean cost, the area under the "
    "Kaplan-Meier curve up to the horizon in brackets (the largest cost observed in the cell): the mean "
    "cost when every run is solved, a lower bound of it otherwise. Agent-steps, env steps and wall time "
    "are spent per run until it stopped.",
)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def _figure():
    from matplotlib.figure import Figure  # no global backend: safe in headless workers

    return Figure(figsize=(6.4, 4.0), dpi=100)


def _boxplot(task: str, summaries, path: Path) -> None:
    figure = _figure()
    axes = figure.add_subplot()
    axes.boxplot([s.costs for s in summaries], tick_labels=[s.method for s in summaries])
    label = "did not reach the target (lower bound)"
    for i, s in enumerate(summaries, start=1):  # censored costs are lower bounds: marked apart
        censored = [c for c, ok in zip(s.costs, s.solved_flags) if not ok]
        if censored:
            axes.plot([i] * len(censored), censored, "^", color="C3", alpha=0.6, markersize=5, label=label)
            label = None
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize="small")
    axes.set_ylabel("learning cost")
    axes.set_title(task)
    axes.tick_params(axis="x", labelsize="small", labelrotation=20)
    figure.tight_layout()
    figure.savefig(path, metadata={"Software": None})  # no version stamp: a rebuild writes the same bytes


def survival_figure(task: str, summaries, path: Path) -> Path:
    """The Kaplan-Meier curves of a task: fraction of runs still unsolved against the cost."""
    figure = _figure()
    axes = figure.add_subplot()
    for i, s in enumerate(summaries):
        costs = [0.0, *s.survival.costs]
        unsolved = [1.0, *s.survival.unsolved]
        axes.step(costs, unsolved, where="post", color=f"C{i}", label=f"{s.method} ({s.solved}/{s.runs} solved)")
        censored = [c for c, ok in zip(s.costs, s.solved_flags) if not ok]
        axes.plot(censored, [s.survival.at(c) for c in censored], "|", color=f"C{i}", markersize=10)
    axes.set_ylim(-0.03, 1.03)
    axes.set_xlabel("learning cost (| : a run censored at the end of its budget)")
    axes.set_ylabel("fraction of runs still unsolved")
    axes.set_title(task)
    axes.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, metadata={"Software": None})  # no version stamp: a rebuild writes the same bytes
    return path


def format_cost(value: float) -> str:
    return f"{value:,.0f}" if abs(value) >= 100 else f"{value:,.1f}"


def km_median_text(s) -> str:
    return format_cost(s.km_median) if s.km_median is not None else f"not reached ({s.censored} of {s.runs} censored)"


def rmst_text(s) -> str:
    if s.solved == 0:
        return "— (no run solved)"
    return f"{format_cost(s.rmst)} ({format_cost(s.horizon)})"


def _curves(task: str, results: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11.0, 4.0), dpi=100)
    cost_axes, progress_axes = figure.subplots(1, 2)
    colours: dict = {}
    for result in sorted(results, key=lambda r: (r["method"], r["seed"])):
        first_of_method = result["method"] not in colours
        colour = colours.setdefault(result["method"], f"C{len(colours)}")
        label = result["method"] if first_of_method else None
        if result["curve"]:
            steps, cost, progress = zip(*result["curve"])
            cost_axes.plot(steps, cost, color=colour, alpha=0.8, label=label)
            if not result.get("evaluations"):
                progress_axes.plot(steps, progress, color=colour, alpha=0.8, label=label)
        if result.get("evaluations"):
            _, steps, _, score = zip(*result["evaluations"])
            progress_axes.plot(steps, score, "o-", color=colour, alpha=0.8, markersize=3, label=label)
    target = results[0].get("target")
    if target is not None:
        progress_axes.axhline(target, color="grey", linestyle="--", linewidth=1, label="target")
    cost_axes.set_xlabel("agent-steps")
    cost_axes.set_ylabel("cumulative cost")
    cost_axes.set_title(task)
    judged = "evaluation score" if any(r.get("evaluations") for r in results) else "best progress"
    progress_axes.set_xlabel("agent-steps")
    progress_axes.set_ylabel(f"success measure ({judged})")
    for axes in (cost_axes, progress_axes):
        if axes.get_legend_handles_labels()[0]:
            axes.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, metadata={"Software": None})  # no version stamp: a rebuild writes the same bytes


def _pairwise_table(summaries) -> list[str]:
    """Two-sided tests between the methods of a task (pairs where some run was solved)."""
    pairs = pairwise_tests(summaries)
    if not pairs:
        return []

    def p(value):
        return "—" if value is None else "< 0.001" if value < 0.001 else f"{value:.3f}"

    lines = ["Between methods (two-sided; Fisher's exact test of the success counts, log-rank test of the "
             "Kaplan-Meier curves of cost to success; — : no run reached the target while both were at risk):", "",
             "| methods | Fisher p | log-rank p |", "|---|---|---|"]
    lines += [f"| {a} vs {b} | {p(fisher)} | {p(logrank)} |" for a, b, fisher, logrank in pairs]
    return lines + [""]


def _race_table(task_results: list[dict]) -> list[str]:
    """Seed 000 Table 4's columns, per method: mean over runs of the finishers, and the median of
    the best car's time, distance left and damage (of the final population's cars for a record
    that has one: race-cars-per-race-v1's)."""
    import numpy as np

    by_method = defaultdict(list)
    for result in task_results:
        if result.get("race"):
            by_method[result["method"]].append(result["race"])
    if not by_method:
        return []

    def median(values):
        values = [v for v in values if v is not None]
        return f"{np.median(values):,.1f}" if values else "NA"

    populations = {r.get("population") for races in by_method.values() for r in races}
    if populations == {None}:
        whose = "the best car of each run"
    elif None in populations:
        whose = "the best car of each run, or of its final population where the run judges one"
    else:
        sizes = ", ".join(f"{size:,}" for size in sorted(populations))
        whose = f"the best car of each run's final population (its last {sizes} cars; finishers counted among them)"
    lines = [
        f"Seed 000 Table 4's figures (median over runs of {whose}):", "",
        "| method | runs | finishers (mean) | best time (s) | distance left (m) | damage |", "|---|---|---|---|---|---|",
    ]
    for method, races in sorted(by_method.items()):
        lines.append(
            f"| {method} | {len(races)} | {np.mean([r['finishers'] for r in races]):.1f} | "
            f"{median(r['best_time_s'] for r in races)} | {median(r['best_distance_left_m'] for r in races)} | "
            f"{median(r['best_damage'] for r in races)} |"
        )
    return lines + [""]


def write_report(results_dir) -> Path:
    results_dir = Path(results_dir)
    results = load_results(results_dir)
    if not results:
        raise ValueError(f"no results in {results_dir} (expected {results_dir / 'results.jsonl'})")
    results = budgets_apart(results)
    summaries = summarise(results)
    by_task = defaultdict(list)
    for summary in summaries:
        by_task[summary.task].append(summary)
    lines = ["# robo_arena benchmark report", "", f"{len(results)} runs from `{results_dir}`.", "", *HOW_TO_READ, ""]
    for task, rows in by_task.items():
        task_results = [r for r in results if r["task"] == task]
        box = results_dir / f"cost_boxplot_{_slug(task)}.png"
        curves = results_dir / f"curves_{_slug(task)}.png"
        survival = results_dir / f"survival_{_slug(task)}.png"
        survival_figure(task, rows, survival)
        _boxplot(task, rows, box)
        _curves(task, task_results, curves)
        cost_name = record_cost_name(task_results[0])
        lines += [f"## {task}", "", f"Learning cost: {cost_name} until the run reached its target; a run that "
                  "spent its budget first is censored (its cost then is a lower bound) and is never averaged "
                  "as if solved.", ""]
        lines.append("| " + " | ".join(COLUMNS) + " |")
        lines.append("|" + "---|" * len(COLUMNS))
        for s in rows:
            lines.append(
                f"| {s.method} | {s.runs} | {s.solved}/{s.runs} [{s.success_low:.2f}, {s.success_high:.2f}] | "
                f"{s.censored} | {km_median_text(s)} | {rmst_text(s)} | {s.agent_steps:,.0f} | {s.env_steps:,.0f} | "
                f"{s.wall_time:.1f} |"
            )
        lines.append("")
        lines += _pairwise_table(rows)
        lines += _race_table(task_results)
        bypassed = [f"{r['method']} seed {r['seed']}" for r in task_results if r.get("bypassed")]
        if bypassed:
            lines += [f"Stepped an environment behind the monitor (counted as unsolved): {', '.join(bypassed)}.", ""]
        lines += [f"![fraction of runs still unsolved against the cost]({survival.name})", "",
                  f"![cost per method]({box.name})", "",
                  f"![cost and success measure during training]({curves.name})", ""]
    (results_dir / "marl_eval.json").write_text(json.dumps(marl_eval_export(results), indent=1))
    write_runs_csv(results, results_dir / "runs.csv")
    report = results_dir / "report.md"
    report.write_text("\n".join(lines))
    return report
