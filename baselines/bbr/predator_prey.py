"""predator_prey_v0's BBR baseline: the scripted opponents that live beside the environment.

:class:`PredatorBBR`, :class:`PreyBBR`, :class:`TeamPolicy` and :func:`play_epochs` are
:mod:`robo_arena.envs.predator_prey.heuristic`'s own, under the names the baselines have always
used. ``python -m baselines.bbr.predator_prey`` prints the BBR predator's capture rate against
the BBR prey in each arena.
"""

from __future__ import annotations

import argparse

from robo_arena.envs.predator_prey.heuristic import (
    IR,
    LIGHT,
    LIGHT_BEARINGS,
    ROD,
    SIDE_TURN_WEIGHTS,
    TURN_WEIGHTS,
    PredatorBBR,
    PredatorParams,
    PreyBBR,
    PreyParams,
    TeamPolicy,
    pixel_bearings,
    play_epochs,
)

__all__ = [
    "IR", "LIGHT", "LIGHT_BEARINGS", "ROD", "SIDE_TURN_WEIGHTS", "TURN_WEIGHTS", "PredatorBBR", "PredatorParams",
    "PreyBBR", "PreyParams", "TeamPolicy", "main", "pixel_bearings", "play_epochs",
]


def main() -> None:
    from robo_arena import predator_prey_v0

    parser = argparse.ArgumentParser(description="BBR predator vs BBR prey capture rates")
    parser.add_argument("--epochs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--light-sensors", action="store_true")
    args = parser.parse_args()
    for arena in ("empty", "obstacles", "random"):
        env = predator_prey_v0.parallel_env(arena=arena, light_sensors=args.light_sensors)
        result = play_epochs(env, TeamPolicy.for_env(env), args.epochs, args.seed)
        print(f"{arena:9s}  capture rate {result['capture_rate']:.3f}  predator fitness "
              f"{result['predator_fitness']:.3f}  prey fitness {result['prey_fitness']:.3f}  "
              f"mean Tc {result['mean_time_to_contact']}", flush=True)


if __name__ == "__main__":
    main()
