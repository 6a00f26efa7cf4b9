"""What each deviation from ``ga-seed003-paper`` does to its cost on race-clean-laps-v1: the table
of docs/baselines/evolution.md (issue 24, Must show 5).

``python -m baselines.studies.kth_ablations results/published/race-clean-laps-v1
results/published/race-clean-laps-v1-ablations`` reads the grids' ``results.jsonl`` and prints one
Markdown row per ``ga-seed003-paper`` variant on the task (its ablations and the 5-car setting):
each seed's cars charged until 100 clean laps (censored runs marked), the runs that got there
with their 95 % Wilson interval, the Kaplan-Meier median, and
the one-sided tests against ``ga-seed003-paper``: Fisher's exact test that the method reaches
100 laps more often, and the log-rank test that it reaches them at a lower cost (a run that did
not is censored at its cost, never counted as solved).
"""

from __future__ import annotations

import sys
from pathlib import Path

from robo_arena.bench.grid import load_results
from robo_arena.bench.stats import compare_success, compare_survival, kaplan_meier, km_median, wilson_interval

TASK = "race-clean-laps-v1"
REFERENCE = "ga-seed003-paper"
HEADER = ("| method | runs | cars charged until 100 clean laps, seed by seed (c: censored) | reached 100 laps "
          "[95 % Wilson] | Kaplan-Meier median | Fisher p, reaches more often than ga-seed003-paper | "
          "log-rank p, cheaper than ga-seed003-paper |")


def _p(value: float | None) -> str:
    return "—" if value is None else "< 0.001" if value < 0.001 else f"{value:.3f}"


def ablation_rows(results: list[dict]) -> list[str]:
    """The table's header and rows: ``ga-seed003-paper`` first, then the other methods by name."""
    by_method: dict[str, list[dict]] = {}
    for result in results:
        if result.get("task") == TASK and result["method"].startswith(REFERENCE):
            by_method.setdefault(result["method"], []).append(result)
    if REFERENCE not in by_method:
        raise ValueError(f"no {REFERENCE} runs of {TASK} among the results: the rows compare against them")
    reference = by_method[REFERENCE]
    ref_costs, ref_solved = [r["cost"] for r in reference], [bool(r["solved"]) for r in reference]
    lines = [HEADER, "|" + "---|" * HEADER.count(" | ") + "---|"]
    for method in sorted(by_method, key=lambda m: (m != REFERENCE, m)):
        runs = sorted(by_method[method], key=lambda r: r["seed"])
        costs, solved = [r["cost"] for r in runs], [bool(r["solved"]) for r in runs]
        low, high = wilson_interval(sum(solved), len(runs))
        median = km_median(kaplan_meier(costs, solved))
        seeds = ", ".join(f"{int(c):,}" + ("" if ok else " c") for c, ok in zip(costs, solved))
        if method == REFERENCE:
            fisher, logrank = "", ""
        else:
            fisher = _p(compare_success(sum(solved), len(runs), sum(ref_solved), len(reference))[0])
            survival = compare_survival(costs, solved, ref_costs, ref_solved)
            logrank = _p(None if survival is None else survival[0])
        lines.append(f"| `{method}` | {len(runs)} | {seeds} | {sum(solved)}/{len(runs)} [{low:.2f}, {high:.2f}] | "
                     f"{'not reached' if median is None else f'{median:,.0f}'} | {fisher} | {logrank} |")
    return lines


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(__doc__)
        return 2
    results = [r for folder in argv for r in load_results(Path(folder))]
    print("\n".join(ablation_rows(results)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
