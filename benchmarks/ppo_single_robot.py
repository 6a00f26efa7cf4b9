"""PPO on the single-robot environments (rover_v0, phototaxis_v0): success before and after a
time-boxed training run, judged by the harness's own evaluation, beside the BBR.

Run: ``python benchmarks/ppo_single_robot.py --env rover_v0 [--minutes 4] [--seed 0]
[--out docs/baselines/ppo_rover.png]`` (or ``--env phototaxis_v0``).

1. The task's evaluation (rover-route-v0: 10 episodes, beacon lit / unlit alternately, success
   = goal by the correct route with no collision; phototaxis-v0: 20 new layouts, success =
   reaching the light) is played by the BBR and by PPO's random initialisation (the network
   training starts from: same seed), deterministic actions.
2. PPO trains with ``PPO_DEFAULTS[env]`` (reward "progress") for ``--minutes`` of wall-clock time.
3. The trained policy plays the same evaluation. Printed: the three success rates, training
   minutes and agent-steps as JSON; written: the learning curve (share of training episodes that
   reached the goal, running mean) as a PNG.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from baselines.bbr import bbr_for_env
from baselines.ppo.config import default_config
from baselines.ppo.selfplay import FrozenPolicy
from baselines.ppo.train import StopAfterSeconds, build_model, make_vec_env, train_ppo
from robo_arena.bench.evaluation import evaluator
from robo_arena.bench.tasks import get_task

TASK_OF = {"rover_v0": "rover-route-v0", "phototaxis_v0": "phototaxis-v0"}


def evaluate(task, controller) -> float:
    spec = task.evaluation
    return evaluator(task)(task, controller, spec["epochs"], spec["seed"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=sorted(TASK_OF), default="rover_v0")
    parser.add_argument("--minutes", type=float, default=4.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="learning-curve PNG (default docs/baselines/ppo_<env>.png)")
    args = parser.parse_args()

    task = get_task(TASK_OF[args.env])
    config = default_config(args.env).replace(seed=args.seed, total_timesteps=10**9, progress_bar=False)
    # the evaluation plays the task's environment with the sensors / actions PPO trains with
    choices = {key: value for key, value in config.env_kwargs.items() if key in task.tunable}
    import dataclasses

    task = dataclasses.replace(task, env_kwargs={**task.env_kwargs, **choices})
    probe = task.make_env()
    bbr = evaluate(task, bbr_for_env(args.env, probe))
    venv = make_vec_env(args.env, config)
    before = evaluate(task, FrozenPolicy(build_model(venv, config)))
    venv.close()
    print(f"{task.id}: BBR {bbr:.2f}, PPO at its random init {before:.2f}", flush=True)

    t0 = time.perf_counter()
    model, curve = train_ppo(args.env, config, callback=StopAfterSeconds(60 * args.minutes))
    minutes = (time.perf_counter() - t0) / 60
    after = evaluate(task, FrozenPolicy(model))
    reached = curve.column("reached")
    summary = {
        "task": task.id,
        "minutes": round(minutes, 2),
        "agent_steps": curve.records[-1]["agent_steps"] if curve.records else 0,
        "training_episodes": len(curve.records),
        "train_reached_first_50": float(reached[:50].mean()) if len(reached) else None,
        "train_reached_last_50": float(reached[-50:].mean()) if len(reached) else None,
        **({"train_route_progress_first_50": float(curve.column("route_progress")[:50].mean()),
            "train_route_progress_last_50": float(curve.column("route_progress")[-50:].mean())}
           if curve.records and "route_progress" in curve.records[0] else {}),
        "eval_bbr": bbr,
        "eval_before": before,
        "eval_after": after,
    }
    print(json.dumps(summary, indent=2))
    out = Path(args.out or f"docs/baselines/ppo_{args.env.removesuffix('_v0')}.png")
    plot(curve, out, f"PPO on {args.env} ({minutes:.1f} min): evaluation {before:.2f} -> {after:.2f}, BBR {bbr:.2f}")
    print(f"wrote {out}")


def plot(curve, path: Path, title: str, window: int = 20) -> None:
    """Share of training episodes that reached the goal (and, on the rover, the fraction of the
    correct route covered), running means against agent-steps."""
    from matplotlib.figure import Figure

    columns = [("reached", "reached the goal (share of episodes)")]
    if curve.records and "route_progress" in curve.records[0]:
        columns.append(("route_progress", "fraction of the correct route covered"))
    figure = Figure(figsize=(7, 4))
    axes = figure.add_subplot()
    x = curve.column("agent_steps")
    for column, label in columns:
        y = curve.column(column)
        if len(y) >= window:
            axes.plot(x[window - 1:], np.convolve(y, np.ones(window) / window, mode="valid"), label=f"{label}, mean of {window}")
        else:
            axes.plot(x, y, ".", label=label)
    axes.set_ylim(-0.03, 1.03)
    axes.set_xlabel("agent-steps")
    axes.set_title(title, fontsize=10)
    axes.legend(fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
