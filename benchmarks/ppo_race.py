"""PPO on race_v0 `circuit` for a wall-clock budget: distance, laps and crashes over training.

Run: ``python benchmarks/ppo_race.py [--minutes 10] [--out /tmp/ppo_race] [--env-kwargs JSON]
[--batched] [--n-envs N] [--n-steps N] [--spare-copies M] [--restart-cars]``

1. A uniformly random policy drives ``--random-episodes`` episodes: its mean distance per car
   per episode is the baseline.
2. PPO with ``PPO_DEFAULTS["race_v0"]`` (env kwargs overridable) trains until ``--minutes``
   have passed (or ``--timesteps``). Every finished episode of an env copy is recorded.
   ``--batched`` trains on :class:`~baselines.ppo.race_vec_env.RaceVecEnv` (the copies as races
   of one simulation); ``--n-envs`` and ``--n-steps`` override the copies and the rollout length;
   ``--spare-copies M`` turns on slot recycling with M extra copies (spare races when batched);
   ``--restart-cars`` (with ``--batched``) restarts each car in its slot as soon as it ends
   (``restart="car"``: no slot waits; every car's episode is then a record of its own, so
   "episodes" below are cars, not races of 8).
3. Printed at ten points of training: agent-steps, episodes, the mean distance of the last
   20 episodes, laps, cars destroyed so far (seed 003's learning cost), best clean laps.
   Seed 003's success: some car drives ``--clean-laps`` (100) laps without contact; the cost
   is the number of cars destroyed until then (needs ``max_steps`` and ``max_laps`` large enough
   for a 100-lap episode, e.g. ``--env-kwargs '{"max_steps": 60000, "max_laps": 100}'``).

Writes ``curve.csv`` and ``curve.png`` (mean distance per episode, random baseline dashed)
and the trained model ``ppo_race.zip`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from baselines.ppo.config import default_config
from baselines.ppo.train import StopAfterSeconds, save, train_ppo
from robo_arena import race_v0


def random_policy_distance(env_kwargs: dict, episodes: int, seed: int = 0) -> tuple[float, float]:
    """(mean distance per car per episode, mean episode length) of uniform random actions."""
    env = race_v0.parallel_env(**env_kwargs)
    distances, lengths = [], []
    for episode in range(episodes):
        _, _ = env.reset(seed=seed + episode)
        space = env.action_space(env.possible_agents[0])
        space.seed(seed + episode)
        final, steps = {}, 0
        while env.agents:
            _, _, term, trunc, infos = env.step({a: space.sample() for a in env.agents})
            steps += 1
            for agent, info in infos.items():
                if term[agent] or trunc[agent]:
                    final[agent] = info["distance"]
        distances.append(np.mean(list(final.values())))
        lengths.append(steps)
    env.close()
    return float(np.mean(distances)), float(np.mean(lengths))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--timesteps", type=int, default=10**9, help="SB3 timesteps cap")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", default="{}", help="JSON merged into the default env_kwargs")
    parser.add_argument("--random-episodes", type=int, default=4)
    parser.add_argument("--clean-laps", type=int, default=100)
    parser.add_argument("--out", default="/tmp/ppo_race")
    parser.add_argument("--progress-bar", action="store_true")
    parser.add_argument("--batched", action="store_true", help="copies as races of one simulation (RaceVecEnv)")
    parser.add_argument("--n-envs", type=int, default=None, help="env copies (default: PPO_DEFAULTS)")
    parser.add_argument("--n-steps", type=int, default=None, help="rollout steps per slot (default: PPO_DEFAULTS)")
    parser.add_argument("--spare-copies", type=int, default=0, help="slot recycling: extra copies (default 0: off)")
    parser.add_argument("--restart-cars", action="store_true",
                        help="with --batched: each car restarts in its slot as soon as it ends (restart='car')")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config = default_config("race_v0").replace(
        env_kwargs=json.loads(args.env_kwargs), seed=args.seed, total_timesteps=args.timesteps,
        progress_bar=args.progress_bar, batched=args.batched,
    )
    if args.n_envs is not None:
        config = config.replace(n_envs=args.n_envs)
    if args.n_steps is not None:
        config = config.replace(n_steps=args.n_steps)
    restart = "car" if args.restart_cars else "race"
    print(f"env_kwargs: {config.env_kwargs}; n_envs {config.n_envs}, n_steps {config.n_steps}, "
          f"batched {config.batched}, spare copies {args.spare_copies}, restart {restart}")
    baseline, baseline_len = random_policy_distance(config.env_kwargs, args.random_episodes, args.seed)
    print(f"random policy: mean distance {baseline:.1f} m per car per episode (episode {baseline_len:.0f} steps)")

    start = time.perf_counter()
    model, curve = train_ppo("race_v0", config, callback=StopAfterSeconds(args.minutes * 60),
                             spare_copies=args.spare_copies, restart=restart)
    minutes = (time.perf_counter() - start) / 60
    records = curve.records
    if not records:
        print("no episode finished; train longer")
        return
    crashed = np.cumsum([r["crashed"] for r in records])
    print(f"\nPPO, {minutes:.1f} min, {model.num_timesteps} slot-steps, {records[-1]['agent_steps']} agent-steps, "
          f"{len(records)} episodes (x {1 if restart == 'car' else config.env_kwargs.get('n_cars', 4)} cars)")
    print(f"{'min':>5} {'agent-steps':>11} {'episodes':>8} {'dist(last20)':>12} {'laps/ep':>7} "
          f"{'destroyed':>9} {'best clean laps':>15}")
    for i in np.unique(np.linspace(0, len(records) - 1, 10).astype(int)):
        window = records[max(0, i - 19) : i + 1]
        print(f"{records[i]['wall_s'] / 60:5.1f} {records[i]['agent_steps']:11d} {i + 1:8d} "
              f"{np.mean([r['mean_distance'] for r in window]):12.1f} {np.mean([r['laps'] for r in window]):7.2f} "
              f"{crashed[i]:9d} {max(r['max_clean_laps'] for r in records[: i + 1]):15d}")
    last = records[-20:]
    print(f"\nmean distance: random {baseline:.1f} m -> PPO last {len(last)} episodes "
          f"{np.mean([r['mean_distance'] for r in last]):.1f} m "
          f"(best 20-episode window {max(np.mean([r['mean_distance'] for r in records[j:j + 20]]) for j in range(max(1, len(records) - 19))):.1f} m)")
    best_clean = max(r["max_clean_laps"] for r in records)
    reached = [i for i, r in enumerate(records) if r["max_clean_laps"] >= args.clean_laps]
    if reached:
        print(f"seed 003 success: {args.clean_laps} clean laps after {crashed[reached[0]]} cars destroyed")
    else:
        print(f"seed 003 success not reached: best {best_clean} clean laps, {crashed[-1]} cars destroyed "
              f"in {minutes:.1f} min")
    curve.save_csv(out / "curve.csv")
    curve.plot(out / "curve.png", baseline=baseline,
               title=f"PPO on race_v0 circuit ({minutes:.1f} min, 2 x 64, lasers7, discrete)")
    save(model, out / "ppo_race.zip")
    print(f"wrote {out / 'curve.csv'}, {out / 'curve.png'}, {out / 'ppo_race.zip'}")


if __name__ == "__main__":
    main()
