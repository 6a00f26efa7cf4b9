"""phototaxis_v0's BBR baseline: the heuristic controller that lives beside the environment.

:class:`PhototaxisBBR` and :class:`PhototaxisParams` are
:mod:`robo_arena.envs.phototaxis.heuristic`'s own, under the names the baselines have always
used. :func:`evaluate` measures the success rate and the mean time to the light over random
layouts; ``python -m baselines.bbr.phototaxis`` prints them.
"""

from __future__ import annotations

import argparse

import numpy as np

from robo_arena.envs.phototaxis.heuristic import PhototaxisBBR, PhototaxisParams, obs_front

__all__ = ["PhototaxisBBR", "PhototaxisParams", "evaluate", "main", "obs_front"]


def evaluate(env, policy: PhototaxisBBR, n_layouts: int = 50, seed: int = 0) -> dict:
    """Run ``n_layouts`` episodes, layout ``e`` from ``reset(seed=seed + e)``.

    Returns the success rate (robots that reached the light / robots), the mean time to the
    light of those that did (steps and seconds), and the mean normalised fitness (Eq. 2).
    """
    reached, total, times, fitness = 0, 0, [], []
    for e in range(n_layouts):
        observations, infos = env.reset(seed=seed + e)
        policy.reset()
        final = dict(infos)
        for _ in range(env.config.max_steps + 1):  # capped: a run ends by max_steps
            if not env.agents:
                break
            live = {agent: observations[agent] for agent in env.agents}
            observations, _, _, _, infos = env.step(policy(live))
            final.update(infos)
        for info in final.values():
            total += 1
            reached += info["reached_light"]
            fitness.append(info["fitness"])
            if info["reached_light"]:
                times.append(info["elapsed_steps"])
    mean_steps = float(np.mean(times)) if times else None
    return {
        "layouts": n_layouts,
        "success_rate": reached / total,
        "mean_steps": mean_steps,
        "mean_seconds": None if mean_steps is None else mean_steps * env.sim.dt,
        "mean_fitness": float(np.mean(fitness)),
    }


def main() -> None:
    from robo_arena import phototaxis_v0

    parser = argparse.ArgumentParser(description="BBR success rate and mean time to the light on random layouts")
    parser.add_argument("--layouts", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for action_type in ("angle", "wheels"):
        for n_robots in (1, 4):
            env = phototaxis_v0.parallel_env(n_robots=n_robots, action_type=action_type)
            r = evaluate(env, PhototaxisBBR.for_env(env), args.layouts, args.seed)
            print(f"action_type={action_type:6s} n_robots={n_robots}: reached the light {r['success_rate']:.1%} "
                  f"of {args.layouts} layouts, mean time {r['mean_steps']:.1f} steps ({r['mean_seconds']:.1f} s), "
                  f"mean fitness {r['mean_fitness']:.3f}", flush=True)


if __name__ == "__main__":
    main()
