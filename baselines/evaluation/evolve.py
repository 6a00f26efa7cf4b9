"""Evolve race drivers: ``python -m baselines.evaluation.evolve --help``.

Runs one evolution on race_v0 with a progress bar, checkpointing every generation into
``--out`` (rerun the same command to resume an interrupted run) and writing
``curve.csv``, ``curve.png`` (best / mean / worst fitness per generation) and
``summary.json`` there.

Algorithms (``--algo``):

* ``rankga``: seed 000. RankGA (pop 80, R = 5, K = 3.5), FeedForward(60, (10,), 5), torcs
  sensors, manual gearbox through ``race_torcs_actions``, k cars a race, cars collide.
* ``rankga-auto``: the same with 3 outputs (steer, accelerator, brake) and the automatic gearbox.
* ``ga-seed003``: seed 003. ``GA.preset("seed003")`` (the two best breed, uniform crossover,
  gene reset with p = 0.05), FeedForward(8, (64, 64), 2) on lasers7 with discrete actions,
  ghost cars (no car-car collisions), pop 10 by default.

``--hidden`` and ``--activation`` change the network (default per ``--algo``, sigmoid units).
``--inputs centred`` feeds the network re-centred sensors
(:mod:`baselines.race_inputs`) instead of race_v0's observation; with it ``rankga``
drives clean laps of ``circuit`` (``docs/baselines/evolution.md``).

Fitness is the race distance (m along the centreline from the start line, capped at
``--max-laps`` laps; the same for every grid slot, see :mod:`baselines.evaluation.race`);
RankGA ranks by (-distance left, -time) as in seed 000.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from baselines.controllers.activations import ACTIVATIONS
from baselines.race_inputs import RACE_INPUTS
from baselines.evaluation.executors import KINDS, make_executor
from baselines.evaluation.race import RaceEvaluator
from baselines.evaluation.runner import CURVE_FIELDS, RunResult, run_evolution
from baselines.evolution import GA, RankGA, RankGAConfig
from robo_arena.sim.validation import check_output_dir, number, whole_number
from robo_arena.errors import UserError

ALGOS = {
    "rankga": dict(sensors="torcs", actions="torcs", hidden=(10,), car_collisions=True, pop=80),
    "rankga-auto": dict(sensors="torcs", actions="continuous", hidden=(10,), car_collisions=True, pop=80),
    "ga-seed003": dict(sensors="lasers7", actions="discrete", hidden=(64, 64), car_collisions=False, pop=10),
}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m baselines.evaluation.evolve", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=sorted(ALGOS), default="rankga", help="algorithm and controller preset")
    p.add_argument("--track", default="circuit", help="race_v0 track: circuit or oval")
    p.add_argument("--k", type=whole_number(1, 16), default=8, help="cars per race (seed 000 raced 1, 2, 4, 8, 16)")
    p.add_argument("--generations", type=whole_number(0), default=40, help="generations to run (RankGA: while-loop passes)")
    p.add_argument("--pop", type=whole_number(2), default=None, help="population size (default: rankga 80, ga-seed003 10)")
    p.add_argument("--seed", type=whole_number(0, 2**32 - 1), default=0, help="run seed (algorithm generator and race seeds)")
    p.add_argument("--executor", choices=KINDS, default="serial", help="where races run")
    p.add_argument("--workers", type=whole_number(1), default=None, help="processes for --executor process/dask")
    p.add_argument("--out", type=Path, required=True, help="run directory: checkpoint, curve.csv, curve.png")
    p.add_argument("--max-steps", type=whole_number(1), default=1500, help="control steps per race (20 Hz)")
    p.add_argument("--max-laps", type=whole_number(1), default=2, help="laps that finish a race")
    p.add_argument("--crash", choices=("destroy", "damage"), default="destroy", help="race_v0 crash rule")
    p.add_argument("--car-collisions", choices=("default", "on", "off"), default="default",
                   help="cars collide with each other (default: on for rankga, off for ga-seed003)")
    p.add_argument("--hidden", type=whole_number(1), nargs="*", default=None, help="hidden layer widths (default per --algo)")
    p.add_argument("--activation", choices=sorted(ACTIVATIONS), default="sigmoid",
                   help="hidden and output units (default sigmoid, as seeds 000 and 003)")
    p.add_argument("--max-minutes", type=number(0, low_inclusive=False), default=None,
                   help="stop after the generation that passes this wall-clock budget (rerun to continue)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--inputs", choices=RACE_INPUTS, default="unit",
                   help="network inputs: race_v0's observation (unit) or re-centred (centred)")
    p.add_argument("--shared-space", action="store_true",
                   help="race a generation's races in one simulation (faster; identical while no car passes ~39 m/s)")
    return p.parse_args(argv)


def build(args: argparse.Namespace):
    """(algorithm, evaluator) for parsed arguments."""
    preset = ALGOS[args.algo]
    collisions = preset["car_collisions"] if args.car_collisions == "default" else args.car_collisions == "on"
    hidden = tuple(preset["hidden"] if args.hidden is None else args.hidden)
    evaluator = RaceEvaluator(track=args.track, k=args.k, sensors=preset["sensors"], actions=preset["actions"],
                              crash=args.crash, car_collisions=collisions, max_steps=args.max_steps,
                              max_laps=args.max_laps, hidden=hidden, shared_space=args.shared_space,
                              inputs=args.inputs, activation=args.activation)
    pop = preset["pop"] if args.pop is None else args.pop
    rng = np.random.default_rng(args.seed)
    if args.algo.startswith("rankga"):
        algorithm = RankGA(evaluator.n_params, rng, RankGAConfig(pop_size=pop, n_generations=args.generations))
    else:
        algorithm = GA.preset("seed003", evaluator.n_params, rng, pop_size=pop, n_generations=args.generations)
    return algorithm, evaluator


def write_curve(out: Path, result: RunResult, title: str) -> None:
    curve = result.curve
    with open(out / "curve.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CURVE_FIELDS)
        for row in zip(*(curve[name] for name in CURVE_FIELDS)):
            writer.writerow([repr(float(v)) if isinstance(v, float) and not float(v).is_integer() else int(v)
                             for v in row])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    g = curve["generation"]
    ax.plot(g, curve["best"], label="best", color="tab:green")
    ax.plot(g, curve["mean"], label="mean", color="tab:blue")
    ax.plot(g, curve["worst"], label="worst", color="tab:red")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness: race distance (m from the start line)")
    ax.set_title(title, fontsize=9)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    """Arguments and the output folder are checked before any race; a user error (a bad argument,
    a damaged checkpoint, a resume with changed settings) prints one line and returns 2."""
    args = parse_args(argv)
    try:
        return _run(args)
    except UserError as error:
        print(f"evolve: error: {error}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    check_output_dir(args.out, "--out")
    try:
        algorithm, evaluator = build(args)
    except UserError:
        raise
    except (ValueError, TypeError) as error:
        raise UserError(str(error)) from error
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    budget = None if args.max_minutes is None else 60.0 * args.max_minutes
    stop = None if budget is None else (lambda: time.perf_counter() - start > budget)
    with make_executor(args.executor, n_workers=args.workers) as executor:
        result = run_evolution(algorithm, evaluator, args.generations, args.seed, executor,
                               checkpoint_dir=args.out, progress=not args.no_progress, stop=stop)
    elapsed = time.perf_counter() - start
    title = f"{args.algo} on {args.track}, k={args.k}, seed {args.seed}" + (
        f", {args.inputs} inputs" if args.inputs != "unit" else "")
    write_curve(args.out, result, title)
    curve = result.curve
    summary = {
        "algo": args.algo, "track": args.track, "k": args.k, "seed": args.seed, "executor": args.executor,
        "generations": result.generation, "evaluations": int(curve["evaluations"][-1]) if len(curve["evaluations"]) else 0,
        "best_fitness": result.best_fitness, "best_criteria": None if result.best_criteria is None else result.best_criteria.tolist(),
        "max_laps": int(curve["max_laps"].max()) if len(curve["max_laps"]) else 0,
        "max_clean_laps": int(curve["max_clean_laps"].max()) if len(curve["max_clean_laps"]) else 0,
        "agent_steps": int(curve["agent_steps"][-1]) if len(curve["agent_steps"]) else 0,
        "wall_s_this_session": elapsed, "resumed_from": result.resumed_from, "evaluator": evaluator.to_dict(),
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    np.save(args.out / "best_genome.npy", result.best_genome, allow_pickle=False)
    print(f"best fitness {result.best_fitness:.1f} m, max laps {summary['max_laps']}, "
          f"max clean laps {summary['max_clean_laps']}, {elapsed:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
