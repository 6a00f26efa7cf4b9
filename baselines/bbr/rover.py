"""rover_v0's BBR baseline: the heuristic controller that lives beside the environment.

:class:`RoverBBR` and :class:`RoverParams` are :mod:`robo_arena.envs.rover.heuristic`'s own,
under the names the baselines have always used. :func:`run_episodes` plays the BBR for some
seeds and beacon states; ``python -m baselines.bbr.rover`` prints the table (success,
collisions, time to the zone).
"""

from __future__ import annotations

import argparse

import numpy as np

from robo_arena.envs.rover.heuristic import RoverBBR, RoverParams

__all__ = ["RoverBBR", "RoverParams", "main", "run_episode", "run_episodes", "summary"]


def run_episode(env, policy: RoverBBR, seed: int, beacon: bool) -> dict:
    """One episode, ``reset(seed=seed, options={"beacon": beacon})``; the final info of each rover."""
    observations, infos = env.reset(seed=seed, options={"beacon": beacon})
    policy.reset()
    final = dict(infos)
    for _ in range(env.sim.max_steps + 1):  # capped: the episode ends by the time limit
        if not env.agents:
            break
        observations, _, _, _, infos = env.step(policy(observations))
        final.update(infos)
        observations = {agent: observations[agent] for agent in env.agents}
    return final


def run_episodes(env, seeds=range(10), beacons=(True, False)) -> list[dict]:
    """Per (beacon, seed, rover): success, reached_goal, route, collisions and elapsed_s."""
    policy = RoverBBR.for_env(env)
    rows = []
    for beacon in beacons:
        for seed in seeds:
            for agent, info in run_episode(env, policy, seed, beacon).items():
                rows.append({"beacon": beacon, "seed": seed, "agent": agent,
                             "success": info["reached_goal"] and info["correct_route"], **info})
    return rows


def summary(rows: list[dict]) -> list[dict]:
    """Per beacon state: runs, successes, total collisions, mean and max time to the zone (s)."""
    out = []
    for beacon in sorted({r["beacon"] for r in rows}, reverse=True):
        group = [r for r in rows if r["beacon"] == beacon]
        times = [r["elapsed_s"] for r in group if r["success"]]
        out.append({"beacon": "lit (route A)" if beacon else "unlit (route B)", "runs": len(group),
                    "success": sum(r["success"] for r in group), "collisions": sum(r["collisions"] for r in group),
                    "mean_time_s": float(np.mean(times)) if times else float("nan"),
                    "max_time_s": float(np.max(times)) if times else float("nan")})
    return out


def main() -> None:
    from robo_arena import rover_v0

    parser = argparse.ArgumentParser(description="rover_v0 BBR: success and time to the zone per beacon state")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--n-rovers", type=int, default=1)
    parser.add_argument("--sensors", default="all8", choices=("all8", "front6"))
    args = parser.parse_args()
    env = rover_v0.parallel_env(n_rovers=args.n_rovers, sensors=args.sensors)
    rows = run_episodes(env, range(args.seeds))
    print(f"rover_v0 BBR, {args.n_rovers} rover(s), sensors={args.sensors}, seeds 0-{args.seeds - 1}")
    print("| beacon | runs | success | collisions | mean time to zone (s) | max (s) |")
    print("|---|---|---|---|---|---|")
    for s in summary(rows):
        print(f"| {s['beacon']} | {s['runs']} | {s['success']} | {s['collisions']} | "
              f"{s['mean_time_s']:.1f} | {s['max_time_s']:.1f} |")


if __name__ == "__main__":
    main()
