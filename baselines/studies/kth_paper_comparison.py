"""ga-seed003-paper's cost on race-clean-laps-v1 beside seed 003's Table 4.2, in one figure.

``python -m baselines.studies.kth_paper_comparison results/published/race-clean-laps-v1
docs/tasks/race_clean_laps_v1_costs.png`` reads the grid's ``results.jsonl`` (every learning method in it)
and draws each run's attempts (solved runs as dots, budget-censored ones as open triangles at
their lower bound) on a log axis beside Table 4.2's two columns (ten runs each of 5 and of 10 cars
a generation), and prints how many of each method's runs fall inside the range of its own column:
``ga-seed003-paper-c5`` races 5 cars a generation, every other method of the task 10.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from robo_arena.bench.grid import load_results

# seed 003, Table 4.2: cars destroyed to finish 100 laps (tests 1-10), by cars each generation
TABLE_4_2 = {
    5: (12424, 13704, 9234, 8474, 5234, 17263, 18712, 2164, 5624, 15672),
    10: (3869, 2409, 4499, 819, 6559, 1789, 1299, 939, 3229, 4639),
}


FIXED_REFERENCES = ("bbr", "random")


def cars_a_generation(method: str) -> int:
    """The Table 4.2 column a method of race-clean-laps-v1 is compared with: 5 for the ``-c5``
    preset, else 10 (``ga-seed003-paper`` and the ES race 10 cars at a time)."""
    return 5 if method.endswith("-c5") else 10


def inside_table_range(cost: float, cars: int = 10) -> bool:
    """Whether a cost lies within Table 4.2's range for ``cars`` a generation (10: 819-6,559
    cars; 5: 2,164-18,712)."""
    column = TABLE_4_2[cars]
    return min(column) <= cost <= max(column)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print(__doc__)
        return 2
    folder, figure = Path(argv[0]), Path(argv[1])
    # the learning methods: the fixed references (bbr, random) learn nothing to compare
    results = [r for r in load_results(folder)
               if r.get("task") == "race-clean-laps-v1" and r.get("method") not in FIXED_REFERENCES]
    methods = sorted({r["method"] for r in results}, key=lambda m: (m != "ga-seed003-paper", m))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table_rows = [10, 5]  # Table 4.2's columns, drawn above the methods
    fig, ax = plt.subplots(figsize=(7.5, 0.9 + 0.45 * (len(methods) + len(table_rows))))
    rng = np.random.default_rng(0)
    labels = []
    for row, cars in enumerate(table_rows):
        labels.append(f"seed 003 Table 4.2 ({cars} cars a generation)")
        ax.scatter(TABLE_4_2[cars], row + rng.uniform(-0.12, 0.12, 10), color="black", s=18)
    for row, method in enumerate(methods, start=len(table_rows)):
        runs = [r for r in results if r["method"] == method]
        solved = [r["cost"] for r in runs if r["solved"]]
        censored = [r["cost"] for r in runs if not r["solved"]]
        jitter = rng.uniform(-0.12, 0.12, len(runs))
        ax.scatter(solved, row + jitter[: len(solved)], s=18)
        if censored:
            ax.scatter(censored, row + jitter[len(solved):], marker=">", facecolors="none", edgecolors="red", s=30)
        cars = cars_a_generation(method)
        inside = sum(inside_table_range(c, cars) for c in solved)
        labels.append(f"{method} ({len(solved)}/{len(runs)} solved; vs {cars} cars)")
        print(f"{method}: {len(runs)} runs, {len(solved)} solved, {inside} inside {min(TABLE_4_2[cars]):,}-"
              f"{max(TABLE_4_2[cars]):,} (Table 4.2, {cars} cars a generation); attempts "
              f"{sorted(int(c) for c in solved)}" + (f", censored at {sorted(int(c) for c in censored)}" if censored else ""))
    for row, cars in enumerate(table_rows + [cars_a_generation(m) for m in methods]):
        ax.fill_betweenx([row - 0.4, row + 0.4], min(TABLE_4_2[cars]), max(TABLE_4_2[cars]), color="grey", alpha=0.15)
    ax.set_xscale("log")
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlabel("cars charged until 100 clean laps (grey: the row's Table 4.2 range)")
    ax.invert_yaxis()
    fig.tight_layout()
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
