"""Agent-steps per second of predator_prey_v0 (1v1 and 4v4), beside MPE simple_tag, in one run.

Run: ``python benchmarks/predator_prey_throughput.py [--steps 2000] [--repeats 3]``

For each team size and arena, two figures, medians of ``--repeats`` runs, environment time
only (actions are drawn before the clock starts):

* ``bbr``: the BBR predators against the BBR prey (``baselines/bbr/predator_prey.py``), their
  actions recorded and replayed, resetting whenever an epoch ends;
* ``random``: uniformly random wheel commands, resetting whenever an epoch ends.

MPE ``simple_tag_v4`` (mpe2; 4 agents: 3 adversaries, 1 good agent, 2 obstacles; random
discrete actions, resetting every 25 cycles) is timed in the same run and the ratios are
printed. This machine is shared and noisy: compare the ratios, not the absolute figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from baselines.bbr.predator_prey import TeamPolicy
from robo_arena import predator_prey_v0

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_rate, mpe_simple_tag, random_pool, recorded_pool  # noqa: E402


def predator_prey(n: int, arena: str, steps: int, repeats: int, kind: str) -> float:
    env = predator_prey_v0.parallel_env(n_predators=n, n_prey=n, arena=arena)
    # the BBR's actions are replayed from the seed they were recorded on, so its epochs repeat exactly
    pool = recorded_pool(env, TeamPolicy.for_env(env), steps, 0) if kind == "bbr" else random_pool(env, steps, 0)
    return median_rate(env, pool, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="environment steps per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median)")
    args = parser.parse_args()
    mpe = mpe_simple_tag(args.steps, args.repeats)
    if mpe is None:
        print("MPE simple_tag_v4: mpe2 not installed (pip install mpe2) - no ratio")
    else:
        print(f"MPE simple_tag_v4 (4 agents, random): {mpe:10,.0f} agent-steps/s", flush=True)
    for n in (1, 4):
        for arena in ("empty", "obstacles"):
            bbr = predator_prey(n, arena, args.steps, args.repeats, "bbr")
            rnd = predator_prey(n, arena, args.steps, args.repeats, "random")
            line = f"predator_prey_v0 {n}v{n} {arena:9s}: bbr {bbr:9,.0f}   random {rnd:9,.0f} agent-steps/s"
            if mpe:
                line += f"   (x{bbr / mpe:.2f} / x{rnd / mpe:.2f} of MPE simple_tag)"
            print(line, flush=True)


if __name__ == "__main__":
    main()
