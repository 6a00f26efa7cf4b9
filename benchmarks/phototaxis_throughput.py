"""Agent-steps per second of phototaxis_v0 (1 and 4 robots, both action types).

Run: ``python benchmarks/phototaxis_throughput.py [--steps 2000] [--repeats 3]``

:func:`phototaxis` gives one figure, the median of ``repeats`` timed runs of environment time
only (the actions are drawn before the clock starts), resetting whenever a run ends:

* ``"bbr"``: the Braitenberg BBR's actions (``baselines/bbr/phototaxis.py``), recorded and
  replayed from the same seed, so the same runs repeat exactly;
* ``"random"``: uniformly random actions.

This machine is shared and noisy: compare figures from one run, not across runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from baselines.bbr.phototaxis import PhototaxisBBR
from robo_arena import phototaxis_v0

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_rate, random_pool, recorded_pool  # noqa: E402


def phototaxis(n_robots: int, steps: int, repeats: int, controller: str, action_type: str = "angle") -> float:
    """Median agent-steps/s of ``repeats`` runs of ``steps`` steps with ``controller`` ("bbr" or "random")."""
    if controller not in ("bbr", "random"):
        raise ValueError(f"controller={controller!r} is not allowed; choose 'bbr' or 'random'")
    env = phototaxis_v0.parallel_env(n_robots=n_robots, action_type=action_type)
    pool = recorded_pool(env, PhototaxisBBR.for_env(env), steps, 0) if controller == "bbr" else random_pool(env, steps, 0)
    return median_rate(env, pool, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="environment steps per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median)")
    args = parser.parse_args()
    for action_type in ("angle", "wheels"):
        for n in (1, 4):
            bbr = phototaxis(n, args.steps, args.repeats, "bbr", action_type)
            rnd = phototaxis(n, args.steps, args.repeats, "random", action_type)
            print(f"phototaxis_v0 {action_type:6s} {n} robot(s): bbr {bbr:9,.0f}   random {rnd:9,.0f} agent-steps/s",
                  flush=True)


if __name__ == "__main__":
    main()
