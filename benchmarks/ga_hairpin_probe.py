"""Why seed 003's GA stops at `circuit`'s hairpin: two cheap probes.

Run: ``python benchmarks/ga_hairpin_probe.py [--generations 600] [--seeds 0 1 2] [--workers 2]``

1. *Input sensitivity* of seed 003's controller, no racing: 200 random genomes of
   FeedForward(8, (64, 64), 2) (U[-1, 1], the preset's initialisation) on 500 random
   observations each (lasers in [0, 1], speed in [0, 0.4]). Printed: the spread of an output
   over the inputs of one genome, beside its spread over genomes; and the share of genomes
   whose steering output crosses the left-turn threshold (0.6) for 5-95 % of the inputs, that
   is, genomes that steer *in response to* what the lasers see.
2. *Evolution* with ``GA.preset("seed003")`` (10 cars a generation, race distance fitness)
   through :class:`~baselines.evaluation.race.RaceEvaluator` (k = 8 ghost cars, lasers7,
   discrete actions, 2-lap races of at most 1200 steps), for each seed: as it is, and with the
   observations multiplied by ``--input-scale`` before the network (a stand-in for seed 003's
   raw laser distances). Printed per run: best race distance, whether a car drove a clean lap,
   and the cars destroyed.

The hairpin entry is 90 m from the start line (apex 107 m, exit 125 m).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from baselines.controllers import FeedForward
from baselines.controllers.adapters import DISCRETE_HIGH
from baselines.evaluation.race import RaceEvaluator
from baselines.evolution import GA


def input_sensitivity(n_genomes: int = 200, n_inputs: int = 500, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    net = FeedForward(8, (64, 64), 2)
    params = net.from_genomes(rng.uniform(-1.0, 1.0, (n_genomes, net.n_params)))
    obs = rng.uniform(0.0, 1.0, (n_genomes, n_inputs, 8))
    obs[:, :, 7] *= 0.4  # forward speed / 100 m/s: 0-40 m/s
    out, _ = net.act(params, obs, None)
    left = (out[..., 0] > DISCRETE_HIGH).mean(axis=1)
    return {
        "std over inputs": out.std(axis=1).mean(axis=0),
        "std over genomes": out.mean(axis=1).std(axis=0),
        "responsive steering": float(((left > 0.05) & (left < 0.95)).mean()),
    }


@dataclass(frozen=True)
class ScaledInputs(RaceEvaluator):
    """RaceEvaluator whose controller sees the observations times ``input_scale``."""

    input_scale: float = 1.0

    def _observe(self, sims):
        return super()._observe(sims) * self.input_scale


def evolve(args: tuple) -> dict:
    seed, input_scale, generations = args
    evaluator = ScaledInputs(track="circuit", k=8, sensors="lasers7", actions="discrete", car_collisions=False,
                             max_steps=1200, max_laps=2, hidden=(64, 64), input_scale=input_scale)
    rng = np.random.default_rng(seed)
    ga = GA.preset("seed003", evaluator.n_params, rng, pop_size=10)
    best, cars, lap_at = -np.inf, 0, None
    for generation in range(generations):
        result = evaluator.evaluate(ga.ask(), seed=int(rng.integers(2**31)))
        ga.tell(result.fitness)
        best, cars = max(best, float(result.fitness.max())), cars + int(result.crashed.sum())
        if result.clean_laps.max() >= 1:
            lap_at = generation
            break
    return {"seed": seed, "input_scale": input_scale, "generations": generation + 1, "best_m": best,
            "clean_lap_at": lap_at, "cars": cars}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--generations", type=int, default=600)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--input-scale", type=float, default=10.0)
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args()
    s = input_sensitivity()
    print(f"output std over one genome's inputs: {np.round(s['std over inputs'], 3)}; "
          f"over genomes: {np.round(s['std over genomes'], 3)}; "
          f"genomes with responsive steering: {s['responsive steering']:.0%}")
    jobs = [(seed, scale, args.generations) for scale in (1.0, args.input_scale) for seed in args.seeds]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(evolve, jobs))
    print("| input scale | seed | generations | best race distance (m) | clean lap | cars destroyed |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        lap = "no" if r["clean_lap_at"] is None else f"generation {r['clean_lap_at']}"
        print(f"| {r['input_scale']:g} | {r['seed']} | {r['generations']} | {r['best_m']:.1f} | {lap} | {r['cars']} |")


if __name__ == "__main__":
    main()
