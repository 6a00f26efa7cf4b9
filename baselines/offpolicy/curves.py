"""Learning curves of harness runs, from the monitor's records (``results.jsonl``).

Every record of ``robo-arena bench`` carries the monitor's ``curve``: samples of
``(agent_steps, cost, best_progress)`` taken every 2,000 agent-steps and at the stop. This
plots, per task, the cost charged so far and the best value of the success measure (clean laps
in a row, or cars that finished) against agent-steps, one line per run, one colour per method,
and marks where a run reached the target.

    python -m baselines.offpolicy.curves results/published/race-sb3-offpolicy \\
        --compare results/published/race-clean-laps-v0:ppo --task "race-clean-laps-v0[target=1]" \\
        --out docs/baselines/sb3_offpolicy_clean_laps.png

``--compare FOLDER:METHOD`` adds another published grid's runs of one method on the same task,
cut at the largest budget of the main folder's runs, so that methods run at other budgets are
compared over the same agent-steps.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from robo_arena.bench.grid import load_results
from robo_arena.errors import UserError

COST_LABEL = {"cars_destroyed": "cars destroyed (charged)", "episodes": "races run (charged)"}
PROGRESS_LABEL = {"clean_laps": "best clean laps in a row", "finished": "cars that finished a race"}


def runs_of(folder: str | Path, task: str, methods: list[str] | None = None) -> list[dict]:
    """The records of ``folder`` on ``task`` (of ``methods`` only, if given), by method and seed."""
    records = [r for r in load_results(folder) if r.get("task") == task and (methods is None or r["method"] in methods)]
    return sorted(records, key=lambda r: (r["method"], r["seed"]))


def cut(record: dict, agent_steps: int) -> list[tuple]:
    """The record's curve up to ``agent_steps``."""
    return [point for point in record["curve"] if point[0] <= agent_steps]


def plot(records: list[dict], compare: list[dict], path: str | Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not records:
        raise UserError("no runs to plot: the folder holds no record of that task")
    horizon = max(r["budget"] for r in records)
    every = records + compare
    methods = list(dict.fromkeys(r["method"] for r in every))
    colours = dict(zip(methods, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    success = {"race-cars-per-race-v0": "finished"}.get(records[0]["task"].split("[")[0], "clean_laps")
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for record in every:
        points = cut(record, horizon)
        if not points:
            continue
        steps, cost, progress = zip(*points)
        style = dict(color=colours[record["method"]], alpha=0.8, linewidth=1.2,
                     label=f"{record['method']} ({sum(r['method'] == record['method'] for r in every)} runs)")
        left.plot(steps, cost, **style)
        right.step(steps, progress, where="post", **style)
        if record["solved"] and record["agent_steps"] <= horizon:
            right.plot(record["agent_steps"], record["best_progress"], "*", color=style["color"], markersize=9)
    for axis, ylabel in ((left, COST_LABEL.get(records[0]["cost_name"], records[0]["cost_name"])),
                         (right, PROGRESS_LABEL[success])):
        handles, labels = axis.get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        axis.legend(unique.values(), unique.keys(), fontsize=8)
        axis.set_xlabel("agent-steps (the monitor's count)")
        axis.set_ylabel(ylabel)
        axis.set_xlim(0, horizon)
    top = max([records[0]["target"], *(r["best_progress"] for r in every)])
    right.set_ylim(-0.05 * top, 1.1 * top)  # the target in view, whether or not a run reached it
    right.set_title(f"target {records[0]['target']:g} (a star: the run reached it)", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.offpolicy.curves", description=__doc__.split("\n")[0])
    parser.add_argument("folder", help="a results folder of robo-arena bench (its results.jsonl)")
    parser.add_argument("--task", required=True, help="the task id of the runs, e.g. 'race-clean-laps-v0[target=1]'")
    parser.add_argument("--compare", nargs="*", default=[], metavar="FOLDER:METHOD",
                        help="runs of METHOD on the same task from another folder")
    parser.add_argument("--out", required=True, help="the PNG to write")
    parser.add_argument("--title", default="", help="the figure's title")
    args = parser.parse_args(argv)
    try:
        records = runs_of(args.folder, args.task)
        compare = []
        for item in args.compare:
            folder, _, method = item.rpartition(":")
            if not folder:
                raise UserError(f"--compare {item!r}; allowed: FOLDER:METHOD")
            compare += runs_of(folder, args.task, [method])
        plot(records, compare, args.out, args.title or f"{args.task}: the monitor's learning curves")
    except UserError as error:
        parser.error(str(error))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
