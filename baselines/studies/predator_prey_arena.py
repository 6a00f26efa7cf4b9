"""Which side an arena and a sensor favour, measured with fixed behaviours (seed 004 §6).

Seed 004 reports that the obstacle arena is "totally favourable for the prey" and that the
ambient-light sensors help the predator. Evolved controllers change with every run, so this
study holds the behaviours fixed — the BBR predator against the BBR prey
(:mod:`baselines.bbr.predator_prey`) — and changes one thing at a time:

* ``arena``: ``"empty"`` or ``"obstacles"`` (predator without light sensors), and
* ``predator_light``: the predator's BBR reads the 8 ambient-light sensors (in the obstacle
  arena; the prey's BBR ignores them in both conditions, so only the predator gains).

A run is one (condition, seed): ``epochs`` epochs with switched starts, epoch ``e`` on reset
seed ``FIRST_SEED + seed * epochs + e`` (so seeds never share an epoch and every condition
plays the same starts), scored by the capture rate. One JSON line per run in
``OUT/results.jsonl`` (re-running skips finished runs)::

    python -m baselines.studies.predator_prey_arena --seeds 10 --epochs 20 \\
        --out results/published/predator-prey-arena-v0
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from robo_arena.bench.grid import RESULTS_FILE, append_result, load_results

STUDY = "predator-prey-arena-v0"
FIRST_SEED = 50_000  # apart from hunt-v0's evaluation epochs (10000-10039)
CONDITIONS = (
    {"arena": "empty", "predator_light": False},
    {"arena": "obstacles", "predator_light": False},
    {"arena": "obstacles", "predator_light": True},
)


def play_condition(arena: str, predator_light: bool, seed: int, epochs: int) -> dict:
    """One run: the BBR predator (with or without light sensors) against the BBR prey."""
    from baselines.bbr.predator_prey import PredatorBBR, PreyBBR, TeamPolicy, play_epochs
    from robo_arena import predator_prey_v0

    env = predator_prey_v0.parallel_env(arena=arena, light_sensors=predator_light)
    config = env.config
    policy = TeamPolicy(PredatorBBR(config.rod_fov, predator_light), PreyBBR(config.rod_fov, False))
    started = time.perf_counter()
    try:
        played = play_epochs(env, policy, epochs, FIRST_SEED + seed * epochs)
    finally:
        env.close()
    return {
        "study": STUDY, "arena": arena, "predator_light": predator_light, "seed": seed, "epochs": epochs,
        "capture_rate": float(played["capture_rate"]), "predator_fitness": float(played["predator_fitness"]),
        "prey_fitness": float(played["prey_fitness"]), "wall_time": time.perf_counter() - started,
    }


def _key(record: dict) -> tuple:
    return (record["arena"], record["predator_light"], record["seed"], record["epochs"])


def run_study(out, seeds: int = 10, epochs: int = 20) -> list[dict]:
    """Play every (condition, seed) not yet in ``out/results.jsonl``; return all records."""
    for name, value in (("seeds", seeds), ("epochs", epochs)):
        if not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = {_key(r) for r in load_results(out)}
    for condition in CONDITIONS:
        for seed in range(seeds):
            if (condition["arena"], condition["predator_light"], seed, epochs) not in done:
                append_result(out / RESULTS_FILE, play_condition(condition["arena"], condition["predator_light"], seed, epochs))
    return load_results(out)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--out", default=f"results/{STUDY}")
    args = parser.parse_args(argv)
    records = run_study(args.out, args.seeds, args.epochs)
    for condition in CONDITIONS:
        rates = [r["capture_rate"] for r in records if all(r[k] == v for k, v in condition.items())]
        print(f"{condition}: mean capture rate {sum(rates) / len(rates):.3f} over {len(rates)} runs")


if __name__ == "__main__":
    main()
