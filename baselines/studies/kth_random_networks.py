"""How often a random seed-003 network laps race-clean-laps-v1's circuit, and at what car speed cap
that becomes rare (docs/tasks/race-clean-laps-v1.md, "Why the paper's GA is cheap here").

Each network is ``ga-seed003-paper``'s first generation: the 7-64-64-2 sigmoid network without
bias units, weights U(-1, 1). Networks race 10 at a time (ghost cars, the task's grid) on the
task's environment with fewer laps (``--laps``) and, per condition, another ``max_speed``; a
network *laps* when its car completes ``--laps`` clean laps. The lap rate r of random networks
bounds what any GA has to beat: random search would be charged about 1 / r cars.

``python -m baselines.studies.kth_random_networks --networks 200 --speeds 15 20 25 --out DIR``
writes ``DIR/results.json`` and ``DIR/lap_rate.png``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.stats import binomtest

from baselines.ga_seed003_paper import PaperGAMethod, race_generation, setup_of
from baselines.evolution.kth_ga import KthGA
from robo_arena import race_v0
from robo_arena.bench.tasks import KTH_LAP_STEPS, get_task


def lap_rate(n_networks: int, max_speed: float, laps: int, seed: int = 0) -> dict:
    """Race ``n_networks`` random first-generation networks (10 a race) for ``laps`` laps."""
    task = get_task("race-clean-laps-v1")
    kwargs = {**task.env_kwargs, "max_laps": laps, "max_steps": laps * KTH_LAP_STEPS, "max_speed": max_speed}
    env = race_v0.parallel_env(**kwargs)
    method_setup = setup_of("ga-seed003-paper")
    network = PaperGAMethod(method_setup).network()
    rng = np.random.default_rng(seed)
    cars = kwargs["n_cars"]
    laps_done = []
    for _ in range(-(-n_networks // cars)):
        genomes = KthGA(network.n_params, rng, method_setup.ga).ask()
        _, _, clean = race_generation(env, network, genomes, int(rng.integers(2**31)))
        laps_done += clean.tolist()
    laps_done = np.array(laps_done[:n_networks])
    lapped = int((laps_done >= laps).sum())
    ci = binomtest(lapped, n_networks).proportion_ci(method="wilson")
    return dict(max_speed=max_speed, laps=laps, networks=n_networks, lapped=lapped,
                rate=lapped / n_networks, ci=[ci.low, ci.high],
                first_lap=int((laps_done >= 1).sum()))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--networks", type=int, default=200)
    parser.add_argument("--speeds", type=float, nargs="+", default=[15.0, 20.0, 25.0])
    parser.add_argument("--laps", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for speed in args.speeds:
        rows.append(lap_rate(args.networks, speed, args.laps, args.seed))
        print(json.dumps(rows[-1]), flush=True)
        (args.out / "results.json").write_text(json.dumps(rows, indent=1) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2))
    speeds = [r["max_speed"] for r in rows]
    rates = np.array([r["rate"] for r in rows])
    low = rates - np.array([r["ci"][0] for r in rows])
    high = np.array([r["ci"][1] for r in rows]) - rates
    ax.errorbar(speeds, rates, yerr=[low, high], marker="o", capsize=3)
    ax.set_xlabel("speed cap max_speed (m/s); the task's: 15")
    ax.set_ylabel(f"random networks that drive {args.laps} clean laps")
    ax.set_title("race-clean-laps-v1: random 7-64-64-2 networks, U(-1, 1)", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out / "lap_rate.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
