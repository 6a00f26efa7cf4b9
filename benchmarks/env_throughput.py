"""Agent-steps per second of race_v0 (1, 8, 16 cars, torcs sensors), predator_prey_v0 (1v1 and
4v4), rover_v0 and phototaxis_v0 (1 and 4 robots), beside MPE simple_tag.

Run: ``python benchmarks/env_throughput.py [--steps 1000] [--repeats 3]``

Two figures per car count, medians of ``--repeats`` runs, environment time only (actions
are prepared before the clock starts):

* ``driving``: the BBR driver's actions recorded on `circuit` and replayed, so every car
  keeps racing (no resets); this is what a learning method sees once it can drive.
* ``random``: uniformly random actions, resetting whenever the episode ends (cars crash
  into the walls within seconds, so resets are part of the cost).

predator_prey_v0, rover_v0 and phototaxis_v0 are timed by the functions of their own scripts
(``benchmarks/predator_prey_throughput.py``, ``rover_throughput.py``, ``phototaxis_throughput.py``:
BBR and random actions), which alone also cover their other configurations.

When ``mpe2`` is installed, MPE ``simple_tag_v4`` (4 agents, random actions, resetting at
the end of each episode) is timed in the same run and the ratios are printed. This machine
is shared and noisy: compare the ratios, not the absolute figures, across runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from robo_arena import race_v0

sys.path.insert(0, str(Path(__file__).resolve().parent))
from phototaxis_throughput import phototaxis  # noqa: E402
from predator_prey_throughput import predator_prey  # noqa: E402
from rover_throughput import rover  # noqa: E402
from timing import mpe_simple_tag, race_bbr_drive, random_pool, time_actions  # noqa: E402


def _time_replay(env, seed: int, recorded: list[dict]) -> float:
    env.reset(seed=seed)
    start = time.perf_counter()
    agent_steps = 0
    for actions in recorded:
        env.step(actions)
        agent_steps += len(actions)
    return agent_steps / (time.perf_counter() - start)


def race_driving(n_cars: int, steps: int, repeats: int) -> float:
    env, recorded = race_bbr_drive(n_cars, steps)
    return statistics.median(_time_replay(env, 0, recorded) for _ in range(repeats))


def _time_random(env, steps: int, seed: int) -> float:
    """Random actions drawn before the clock starts, resetting whenever the episode ends."""
    return time_actions(env, seed, random_pool(env, steps, seed))


def race_random(n_cars: int, steps: int, repeats: int) -> float:
    env = race_v0.parallel_env(n_cars=n_cars)
    return statistics.median(_time_random(env, steps, seed) for seed in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="environment steps per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median)")
    args = parser.parse_args()

    mpe = mpe_simple_tag(args.steps, args.repeats)
    if mpe is None:
        print("MPE simple_tag_v4: mpe2 not installed (pip install mpe2) - no ratio")
    else:
        print(f"MPE simple_tag_v4 (4 agents, random): {mpe:10,.0f} agent-steps/s")
    for n_cars in (1, 8, 16):
        driving = race_driving(n_cars, args.steps, args.repeats)
        random_actions = race_random(n_cars, args.steps, args.repeats)
        line = f"race_v0 {n_cars:2d} cars: driving {driving:10,.0f}   random {random_actions:10,.0f} agent-steps/s"
        if mpe:
            line += f"   (x{driving / mpe:.2f} / x{random_actions / mpe:.2f} of MPE simple_tag)"
        print(line, flush=True)
    for n in (1, 4):
        bbr = predator_prey(n, "obstacles", args.steps, args.repeats, "bbr")
        random_actions = predator_prey(n, "obstacles", args.steps, args.repeats, "random")
        line = f"predator_prey_v0 {n}v{n}: bbr {bbr:10,.0f}   random {random_actions:10,.0f} agent-steps/s"
        if mpe:
            line += f"   (x{bbr / mpe:.2f} / x{random_actions / mpe:.2f} of MPE simple_tag)"
        print(line, flush=True)
    for name, timer in (("rover_v0", rover), ("phototaxis_v0", phototaxis)):
        for n in (1, 4):
            bbr = timer(n, args.steps, args.repeats, "bbr")
            random_actions = timer(n, args.steps, args.repeats, "random")
            line = f"{name} {n} robot(s): bbr {bbr:10,.0f}   random {random_actions:10,.0f} agent-steps/s"
            if mpe:
                line += f"   (x{bbr / mpe:.2f} / x{random_actions / mpe:.2f} of MPE simple_tag)"
            print(line, flush=True)


if __name__ == "__main__":
    main()
