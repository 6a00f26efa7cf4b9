"""Agent-steps per second of race_v0 with the kinematic car against the single-track car.

Both drive the same BBR driver (torcs sensors, continuous actions) on ``kth_circuit``, in
alternating bursts of ``--steps`` steps (episodes reset when they end), so the machine's load
falls on both alike; prints each dynamics' median and the ratio.

    python benchmarks/kinematic_throughput.py --cars 10 --steps 500 --repeats 5
"""

from __future__ import annotations

import argparse
import statistics
import time

from baselines.bbr.race import RaceBBR
from robo_arena import race_v0


def burst(env, driver, state, steps: int) -> float:
    """Agent-steps per second of ``steps`` env steps (``state``: the observations carried on)."""
    agent_steps = 0
    start = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            state["obs"], _ = env.reset()
        agent_steps += len(env.agents)
        state["obs"], *_ = env.step(driver({agent: state["obs"][agent] for agent in env.agents}))
    return agent_steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cars", type=int, default=10)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    runs = {}
    for dynamics in ("single_track", "kinematic"):
        env = race_v0.parallel_env(n_cars=args.cars, track="kth_circuit", dynamics=dynamics, max_steps=2000)
        obs, _ = env.reset(seed=0)
        runs[dynamics] = (env, RaceBBR.for_env(env), {"obs": obs}, [])
        burst(env, runs[dynamics][1], runs[dynamics][2], 50)  # warm-up (compiled kernels, tables)
    for _ in range(args.repeats):
        for env, driver, state, rates in runs.values():
            rates.append(burst(env, driver, state, args.steps))
    medians = {dynamics: statistics.median(run[3]) for dynamics, run in runs.items()}
    for dynamics, median in medians.items():
        print(f"{dynamics:>12}: {median:,.0f} agent-steps/s (median of {args.repeats} bursts of {args.steps} steps)")
    print(f"kinematic / single_track: x{medians['kinematic'] / medians['single_track']:.2f}")


if __name__ == "__main__":
    main()
