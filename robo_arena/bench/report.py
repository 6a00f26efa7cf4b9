"""The Markdown report of a results directory: table, box plots, learning curves, and an
export in marl-eval's JSON layout.

``write_report(results_dir)`` writes ``report.md``, ``cost_boxplot_<task>.png`` (seed 003
Figs 4.1-4.2 style: one box per method), ``curves_<task>.png`` (cost against agent-steps,
one line per run, beside the success measure: the best progress seen during training, or the
scores of the evaluations for tasks judged by evaluation, with the target) and
``marl_eval.json``. Race tasks that record seed 000 Table 4's figures get a second table
(finishers, best car's time, distance left and damage); runs the monitor caught stepping an
environment behind its back are listed by name.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path

from robo_arena.bench.exports import marl_eval_export
from robo_arena.bench.grid import load_results
from robo_arena.bench.stats import summarise

COLUMNS = (
    "method", "runs", "success rate", "mean cost", "median", "IQM", "95% CI (mean)",
    "env steps", "agent-steps", "wall time (s)",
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
    axes.set_ylabel(f"learning cost ({summaries[0].runs} runs each)")
    axes.set_title(task)
    figure.tight_layout()
    figure.savefig(path, metadata={"Software": None})  # no version stamp: a rebuild writes the same bytes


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


def _race_table(task_results: list[dict]) -> list[str]:
    """Seed 000 Table 4's columns, per method: mean over runs of the finishers, and the median of
    the best car's time, distance left and damage."""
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

    lines = [
        "Seed 000 Table 4's figures (median over runs of the best car of each run):", "",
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
    summaries = summarise(results)
    by_task = defaultdict(list)
    for summary in summaries:
        by_task[summary.task].append(summary)
    lines = ["# robo_arena benchmark report", "", f"{len(results)} runs from `{results_dir}`.", ""]
    for task, rows in by_task.items():
        task_results = [r for r in results if r["task"] == task]
        box = results_dir / f"cost_boxplot_{_slug(task)}.png"
        curves = results_dir / f"curves_{_slug(task)}.png"
        _boxplot(task, rows, box)
        _curves(task, task_results, curves)
        cost_name = task_results[0].get("cost_name", "cost")
        lines += [f"## {task}", "", f"Learning cost: {cost_name} (until success, or the whole budget).", ""]
        lines.append("| " + " | ".join(COLUMNS) + " |")
        lines.append("|" + "---|" * len(COLUMNS))
        for s in rows:
            lines.append(
                f"| {s.method} | {s.runs} | {s.success_rate:.0%} | {s.mean:.1f} | {s.median:.1f} | {s.iqm:.1f} | "
                f"[{s.ci_low:.1f}, {s.ci_high:.1f}] | {s.env_steps:,.0f} | {s.agent_steps:,.0f} | {s.wall_time:.1f} |"
            )
        lines.append("")
        lines += _race_table(task_results)
        bypassed = [f"{r['method']} seed {r['seed']}" for r in task_results if r.get("bypassed")]
        if bypassed:
            lines += [f"Stepped an environment behind the monitor (counted as unsolved): {', '.join(bypassed)}.", ""]
        lines += [f"![cost per method]({box.name})", "", f"![cost and success measure during training]({curves.name})", ""]
    (results_dir / "marl_eval.json").write_text(json.dumps(marl_eval_export(results), indent=1))
    report = results_dir / "report.md"
    report.write_text("\n".join(lines))
    return report
