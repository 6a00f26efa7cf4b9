"""Why seed 003's GA stops at `circuit`'s hairpin: two cheap probes.

Run: ``python benchmarks/ga_hairpin_probe.py [--generations 600] [--seeds 0 1 2] [--workers 2]
[--governed]``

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

3. *What the hairpin asks of a driver* (seconds): hand-written discrete drivers on a lone car
   (steer towards the side whose two outer lasers read more, full lock; throttle: accelerate
   below a speed cap, do nothing above it), for caps from 8 m/s to flat out. Printed per
   cap: the speed 85 m from the line, how far the car got, and whether it lapped.
4. ``--governed``: evolution as in 2 (unscaled inputs), but the throttle is taken from the
   network and given to a governor (accelerate below ``--speed-cap`` m/s, default 12, else
   do nothing): the GA only has to learn to steer. This separates the two things a seed-003
   driver must learn on ``circuit``.

The hairpin entry is 90 m from the start line (apex 107 m, exit 125 m).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from baselines.controllers import FeedForward
from baselines.controllers.adapters import DISCRETE_HIGH
from baselines.evaluation.race import RaceEvaluator
from baselines.evolution import GA
from robo_arena import race_v0
from robo_arena.envs.race.sensors import SPEED_SCALE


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


@dataclass(frozen=True)
class GovernedThrottle(RaceEvaluator):
    """RaceEvaluator whose cars accelerate below ``speed_cap`` m/s and do nothing above it,
    whatever the network's throttle output; the network steers. Single-race path only (the
    governor reads the speeds that ``_observe`` last returned)."""

    speed_cap: float = 12.0
    last_observation: list = field(default_factory=lambda: [None], compare=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.shared_space:  # that path senses per simulation, not through _observe
            raise ValueError("GovernedThrottle: shared_space=True is not supported (the governor reads _observe)")

    def _observe(self, sims):
        observation = super()._observe(sims)
        self.last_observation[0] = observation
        return observation

    def controls(self, outputs):
        controls = super().controls(outputs)
        speed = self.last_observation[0][:, 7] * SPEED_SCALE
        controls[:, 1] = speed < self.speed_cap  # throttle
        controls[:, 2] = 0.0  # brake
        return controls


def steer_by_lasers(observation: np.ndarray, speed_cap: float) -> np.ndarray:
    """A hand-written discrete driver: full lock towards the side whose two outer lasers read
    more (straight on a tie), accelerate below ``speed_cap`` m/s, else do nothing."""
    left, right = observation[0] + observation[1], observation[5] + observation[6]
    steer = 0 if left == right else (2 if left > right else 1)
    return np.array([steer, 1 if observation[7] * SPEED_SCALE < speed_cap else 0])


def hairpin_demand(caps=(8.0, 10.0, 12.0, 14.0, 16.0, 20.0, 25.0, np.inf)) -> list[dict]:
    """Drive one car round ``circuit`` with :func:`steer_by_lasers` for each speed cap."""
    rows = []
    for cap in caps:
        env = race_v0.parallel_env(n_cars=1, track="circuit", action_type="discrete", sensors="lasers7",
                                   max_laps=2, max_steps=1200)
        observations, infos = env.reset(seed=0)
        agent, speed_at_85 = env.agents[0], None
        while env.agents:
            observation = observations[agent]
            observations, _, _, _, infos = env.step({agent: steer_by_lasers(observation, cap)})
            if speed_at_85 is None and infos[agent]["race_distance"] > 85.0:
                speed_at_85 = float(observation[7] * SPEED_SCALE)
        info = infos[agent]
        rows.append({"cap": cap, "speed_at_85": speed_at_85, "race_distance": info["race_distance"],
                     "laps": info["lap"], "crashed": info["crashed"]})
    return rows


def evolve(args: tuple) -> dict:
    seed, input_scale, generations, speed_cap = args
    common = dict(track="circuit", k=8, sensors="lasers7", actions="discrete", car_collisions=False,
                  max_steps=1200, max_laps=2, hidden=(64, 64))
    if speed_cap is None:
        evaluator = ScaledInputs(**common, input_scale=input_scale)
    else:
        evaluator = GovernedThrottle(**common, speed_cap=speed_cap)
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
    return {"seed": seed, "input_scale": input_scale, "speed_cap": speed_cap, "generations": generation + 1,
            "best_m": best, "clean_lap_at": lap_at, "cars": cars}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--generations", type=int, default=600)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--input-scale", type=float, default=10.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--governed", action="store_true",
                   help="evolve with the throttle governed (probe 4) instead of probe 2")
    p.add_argument("--speed-cap", type=float, default=12.0, help="the governor's speed, m/s (default 12)")
    args = p.parse_args()
    s = input_sensitivity()
    print(f"output std over one genome's inputs: {np.round(s['std over inputs'], 3)}; "
          f"over genomes: {np.round(s['std over genomes'], 3)}; "
          f"genomes with responsive steering: {s['responsive steering']:.0%}")
    print("\nhand-written driver, one car: | speed cap (m/s) | speed at 85 m | race distance (m) | laps | crashed |")
    for r in hairpin_demand():
        print(f"| {r['cap']:g} | {r['speed_at_85']:.1f} | {r['race_distance']:.1f} | {r['laps']} | {r['crashed']} |")
    if args.governed:
        jobs = [(seed, 1.0, args.generations, args.speed_cap) for seed in args.seeds]
    else:
        jobs = [(seed, scale, args.generations, None) for scale in (1.0, args.input_scale) for seed in args.seeds]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(evolve, jobs))
    print("\n| input scale | throttle | seed | generations | best race distance (m) | clean lap | cars destroyed |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        lap = "no" if r["clean_lap_at"] is None else f"generation {r['clean_lap_at']}"
        throttle = "network" if r["speed_cap"] is None else f"governed, {r['speed_cap']:g} m/s"
        print(f"| {r['input_scale']:g} | {throttle} | {r['seed']} | {r['generations']} | {r['best_m']:.1f} | {lap} "
              f"| {r['cars']} |")


if __name__ == "__main__":
    main()
