"""Try to evolve a race driver on `circuit`: RankGA (seed 000) and the GA seed-003 preset.

Run: ``python benchmarks/evolve_race.py [--algos rankga ga-seed003] [--minutes 9] [--seeds 0]
[--generations N] [--inputs unit|centred] [--hidden W ...] [--activation sigmoid|tanh] [--shared-space]
[--out runs/evolve_race]``

Seed 000's RankGA laps `circuit` with re-centred network inputs (``docs/baselines/evolution.md``):
``python benchmarks/evolve_race.py --algos rankga --inputs centred --shared-space --seeds 0 1 2 3 4
--generations 200 --minutes 15``.

Each (algo, seed) runs ``python -m baselines.evaluation.evolve`` in-process with a wall-clock
budget (it stops after the generation that passes it; rerunning continues from the
checkpoint) and writes ``OUT/ALGO__seed/{curve.csv, curve.png, summary.json, checkpoint.npz}``.
The table printed at the end says whether a car completed a clean lap (a completed lap with
``crash="destroy"`` is clean by construction: any contact destroys the car).

Settings: RankGA pop 80, k = 8 cars a race that collide, FeedForward(60, (10,), 5), torcs
sensors, manual gearbox (``--algos rankga-auto`` for 3 outputs + automatic gearbox);
GA seed003: pop 10 (one race of 8 + one of 2 ghost-car races), FeedForward(8, (64, 64), 2),
lasers7, discrete actions. Races: 2 laps or 1200 steps (60 s), a race ends when no car gained
1 m in 5 s.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from baselines.controllers.activations import ACTIVATIONS
from baselines.race_inputs import RACE_INPUTS
from baselines.evaluation import evolve


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algos", nargs="+", default=["rankga", "ga-seed003"], choices=sorted(evolve.ALGOS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--minutes", type=float, default=9.0, help="wall-clock budget per run")
    p.add_argument("--generations", type=int, default=10000, help="upper bound on generations")
    p.add_argument("--inputs", choices=RACE_INPUTS, default="unit", help="network inputs (evolve --inputs)")
    p.add_argument("--shared-space", action="store_true", help="a generation's races in one simulation (faster)")
    p.add_argument("--activation", choices=sorted(ACTIVATIONS), default="sigmoid",
                   help="hidden and output units (evolve --activation)")
    p.add_argument("--hidden", type=int, nargs="*", default=None,
                   help="hidden layer widths (evolve --hidden; default per algo: rankga 10, ga-seed003 64 64)")
    p.add_argument("--executor", default="serial")
    p.add_argument("--out", type=Path, default=Path("runs/evolve_race"))
    args = p.parse_args()
    rows = []
    for algo in args.algos:
        for seed in args.seeds:
            hidden = "" if args.hidden is None else "__h" + "-".join(map(str, args.hidden))
            activation = "" if args.activation == "sigmoid" else f"__{args.activation}"
            out = args.out / f"{algo}__{args.inputs}{hidden}{activation}__{seed}"
            evolve.main(["--algo", algo, "--track", "circuit", "--k", "8", "--seed", str(seed),
                         "--generations", str(args.generations), "--max-minutes", str(args.minutes),
                         "--max-steps", "1200", "--max-laps", "2", "--executor", args.executor,
                         "--inputs", args.inputs, "--activation", args.activation, "--out", str(out), "--no-progress"]
                        + (["--shared-space"] if args.shared_space else [])
                        + ([] if args.hidden is None else ["--hidden", *map(str, args.hidden)]))
            summary = json.loads((out / "summary.json").read_text())
            with open(out / "curve.csv") as fh:
                curve = list(csv.DictReader(fh))
            lapped = [row for row in curve if int(row["max_clean_laps"]) >= 1]
            summary["first_lap"] = (int(lapped[0]["generation"]), int(lapped[0]["evaluations"]),
                                    int(lapped[0]["agent_steps"])) if lapped else None
            summary["lap_generations"] = len(lapped)
            rows.append(summary)
    print("| algo | inputs | hidden | activation | seed | generations | genomes evaluated | best fitness (m) | first clean lap: "
          "generation, genomes, agent-steps | generations with a clean lap | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        first = "none" if r["first_lap"] is None else ", ".join(f"{v:,}" for v in r["first_lap"])
        hidden = "-".join(map(str, r["evaluator"]["hidden"]))
        print(f"| {r['algo']} | {r['evaluator']['inputs']} | {hidden} | {r['evaluator']['activation']} | {r['seed']} | {r['generations']} | {r['evaluations']:,} | "
              f"{r['best_fitness']:.1f} | {first} | {r['lap_generations']} | {r['wall_s_this_session']:.0f} |")


if __name__ == "__main__":
    main()
