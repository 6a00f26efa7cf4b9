"""Agent-steps per second of rover_v0 with 1 and 4 rovers, BBR and random actions.

Run: ``python benchmarks/rover_throughput.py [--steps 2000] [--repeats 3]``

For each number of rovers, two figures, medians of ``--repeats`` runs, environment time only
(actions are drawn before the clock starts), resetting whenever an episode ends:

* ``bbr``: the BBR (``baselines/bbr/rover.py``), its actions recorded from a seeded run and
  replayed from the same seed (so the same episodes repeat exactly);
* ``random``: uniformly random wheel commands.

The BBR's own cost per step (``act`` on the whole batch) is printed beside it. This machine is
shared and noisy: compare figures taken in one run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from baselines.bbr.rover import RoverBBR
from robo_arena import rover_v0

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_rate, random_pool, recorded_pool  # noqa: E402


def rover(n_rovers: int, steps: int = 2000, repeats: int = 3, controller: str = "bbr") -> float:
    """Median agent-steps/s of ``n_rovers`` rovers driven by ``controller`` ("bbr" or "random")."""
    if controller not in ("bbr", "random"):
        raise ValueError(f"controller={controller!r} is not allowed; choose 'bbr' or 'random'")
    env = rover_v0.parallel_env(n_rovers=n_rovers)
    pool = recorded_pool(env, RoverBBR.for_env(env), steps, 0) if controller == "bbr" else random_pool(env, steps, 0)
    return median_rate(env, pool, repeats)


def bbr_act_seconds(n_rovers: int, calls: int = 2000) -> float:
    """Seconds per ``RoverBBR.act`` call on a batch of ``n_rovers`` observations."""
    env = rover_v0.parallel_env(n_rovers=n_rovers)
    observations, _ = env.reset(seed=0)
    batch = np.stack([observations[a] for a in env.possible_agents])
    policy = RoverBBR.for_env(env)
    start = time.perf_counter()
    for _ in range(calls):
        policy.act(batch)
    return (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="environment steps per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median)")
    args = parser.parse_args()
    for n in (1, 4):
        bbr = rover(n, args.steps, args.repeats, "bbr")
        rnd = rover(n, args.steps, args.repeats, "random")
        act = bbr_act_seconds(n) * 1e6
        print(f"rover_v0 {n} rover(s): bbr {bbr:9,.0f}   random {rnd:9,.0f} agent-steps/s   "
              f"(RoverBBR.act: {act:.0f} us per call)", flush=True)


if __name__ == "__main__":
    main()
