"""Env-only cost of PPO's batched races: RaceVecEnv steps with the lasers' own culling table
beside the same steps with the 200 m table, in one run.

Run: ``python benchmarks/race_batch_throughput.py [--steps 2000] [--repeats 5] [--races 16]
[--spare 4]``

The env is PPO's race_v0 (``PPO_DEFAULTS["race_v0"]``: 8 cars, lasers7, discrete actions) as
``RaceVecEnv(n_races=--races, spare_races=--spare)``. One sequence of actions is drawn before
the clock starts (steer uniform, throttle mostly "accelerate", so cars drive, crash and
restart) and replayed for each variant, alternating, ``--repeats`` times:

* ``laser table``: the default; the lasers (50 m) use their own culling table
  (:data:`robo_arena.envs.race.track_sensing.SHORT_RANGE`);
* ``200 m table``: the lasers use the torcs rangefinders' table, as before 2026-12-15.

Both give the same observations bit for bit (the script checks), so the difference is the
table alone. Figures: CPU microseconds per live agent-step (medians), and their ratio.
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import time

import numpy as np

from baselines.ppo.config import default_config
from baselines.ppo.race_vec_env import RaceVecEnv
from robo_arena.envs.race.track_sensing import CULL_RANGE


def run(actions: list[np.ndarray], races: int, spare: int, long_table: bool) -> tuple[float, str]:
    """(CPU us per live agent-step, digest of the observations) for one replay."""
    env = RaceVecEnv(dict(default_config("race_v0").env_kwargs), n_races=races, spare_races=spare)
    env.seed(0)
    env.reset()  # builds the culling table, outside the clock
    sensing = env.sim.sensing  # cached per track: shared by every run of this process
    if long_table:
        long_ = sensing.tables(CULL_RANGE)
        sensing.tables = lambda max_range: long_  # every ray through the 200 m table
    digest = hashlib.sha256()
    live = 0
    try:
        start = time.process_time()
        for action in actions:
            live += int(env.live.sum())
            env.step_async(action)
            observations, *_ = env.step_wait()
            digest.update(observations.tobytes())
        seconds = time.process_time() - start
    finally:
        sensing.__dict__.pop("tables", None)  # the next run gets the class's method again
    return seconds / live * 1e6, digest.hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--races", type=int, default=16)
    parser.add_argument("--spare", type=int, default=4)
    args = parser.parse_args()
    slots = args.races * default_config("race_v0").env_kwargs.get("n_cars", 8)
    rng = np.random.default_rng(0)
    actions = [np.stack([rng.integers(0, 3, slots), rng.choice(3, slots, p=[0.1, 0.85, 0.05])], axis=1)
               for _ in range(args.steps)]
    results: dict[str, list[float]] = {"laser table": [], "200 m table": []}
    digests = set()
    for _ in range(args.repeats):
        for name in results:
            us, digest = run(actions, args.races, args.spare, long_table=name == "200 m table")
            results[name].append(us)
            digests.add(digest)
    if len(digests) != 1:
        raise SystemExit("the two tables gave different observations")
    print(f"RaceVecEnv, {args.races} races + {args.spare} spare, {args.steps} steps x {args.repeats} repeats; "
          "CPU us per live agent-step (median; per repeat):")
    for name, values in results.items():
        print(f"  {name:12s} {statistics.median(values):6.2f}  ({', '.join(f'{v:.2f}' for v in values)})")
    ratio = statistics.median(results["laser table"]) / statistics.median(results["200 m table"])
    print(f"  ratio laser table / 200 m table: {ratio:.2f} (identical observations)")


if __name__ == "__main__":
    main()
