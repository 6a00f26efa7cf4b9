"""Env-only cost of PPO's batched races, and what two of its speed-ups save, in one run.

Run: ``python benchmarks/race_batch_throughput.py [--driver ppo] [--train-timesteps 1000000]
[--steps 3000] [--repeats 5] [--races 16] [--spare 4]``

The env is PPO's race_v0 (``PPO_DEFAULTS["race_v0"]``: 8 cars, lasers7, discrete actions) as
``RaceVecEnv(n_races=--races, spare_races=--spare)``. One sequence of actions is recorded
before the clock starts and replayed for each variant, alternating, ``--repeats`` times:

* ``--driver ppo`` (default): PPO trained first on the same batch (``PPO_DEFAULTS["race_v0"]``
  with ``n_steps=128``, ``--train-timesteps`` slot-steps: about a minute, far enough for cars
  that lap), then its sampled actions. As in training, the races drive much the same line,
  close together, and restart together after the time limit;
* ``--driver bbr``: the hand-coded race driver (:class:`baselines.bbr.race.RaceBBR`) with
  ``--random-share`` (default 0.1) of its actions replaced by random ones;
* ``--driver random``: steering uniform, throttle mostly "accelerate" (cars drive a little,
  crash and restart; races soon drift apart).

Variants:

* ``default``: as shipped;
* ``one space``: all races in one pymunk space
  (``simulation.RACES_PER_SPACE`` raised above the race count for that run); pymunk's broad
  phase then pairs up the cars of different races that overlap;
* ``200 m table``: the lasers (50 m) through the torcs rangefinders' culling table instead of
  their own (:data:`robo_arena.envs.race.track_sensing.SHORT_RANGE`).

Every variant gives the same observations bit for bit (the script checks), so a difference is
the change alone. Figures: CPU microseconds per live agent-step (medians), and the ratio of
``default`` to each other variant; and the CPU microseconds of pymunk's space steps per
control step (what ``one space`` changes; steadier than the total on a shared machine).
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import time

import numpy as np
import pymunk

from baselines.bbr.race import RaceBBR
from baselines.ppo.config import default_config
from baselines.ppo.race_vec_env import RaceVecEnv
from baselines.ppo.train import build_model
from robo_arena.envs.race import simulation
from robo_arena.envs.race.track_sensing import CULL_RANGE

VARIANTS = ("default", "one space", "200 m table")


def make_env(races: int, spare: int) -> RaceVecEnv:
    env = RaceVecEnv(dict(default_config("race_v0").env_kwargs), n_races=races, spare_races=spare)
    env.seed(0)
    return env


def trained_policy(races: int, spare: int, timesteps: int):
    """A PPO model trained on the batch for ``timesteps`` slot-steps (not timed)."""
    env = make_env(races, spare)
    config = default_config("race_v0").replace(batched=True, n_envs=races, n_steps=128, progress_bar=False)
    model = build_model(env, config)
    model.learn(total_timesteps=timesteps)
    env.close()
    return model


def record_actions(driver: str, steps: int, races: int, spare: int, random_share: float = 0.1,
                   train_timesteps: int = 1_000_000) -> list[np.ndarray]:
    """The actions of ``steps`` steps of the driver (not timed)."""
    model = trained_policy(races, spare, train_timesteps) if driver == "ppo" else None
    env = make_env(races, spare)
    observations = env.reset()
    rng = np.random.default_rng(0)
    bbr = RaceBBR("lasers7", "discrete")
    actions = []
    for _ in range(steps):
        if driver == "ppo":
            action, _ = model.predict(observations, deterministic=False)
        else:
            noise = np.stack([rng.integers(0, 3, env.num_envs), rng.choice(3, env.num_envs, p=[0.1, 0.85, 0.05])],
                             axis=1)
            action = np.where(rng.random((env.num_envs, 1)) < random_share, noise, bbr.act(observations)) \
                if driver == "bbr" else noise
        actions.append(action)
        env.step_async(action)
        observations, *_ = env.step_wait()
    return actions


def run(actions: list[np.ndarray], races: int, spare: int, variant: str) -> tuple[float, float, str]:
    """(CPU us per live agent-step, CPU us of space steps per control step, digest of the
    observations) for one replay."""
    races_per_space = simulation.RACES_PER_SPACE
    if variant == "one space":
        simulation.RACES_PER_SPACE = races + spare
    try:
        env = make_env(races, spare)
        env.reset()  # builds the culling table and the spaces, outside the clock
    finally:
        simulation.RACES_PER_SPACE = races_per_space
    sensing = env.sim.sensing  # cached per track: shared by every run of this process
    if variant == "200 m table":
        long_ = sensing.tables(CULL_RANGE)
        sensing.tables = lambda max_range: long_  # every ray through the 200 m table
    digest = hashlib.sha256()
    live = 0
    space_step, physics = pymunk.Space.step, [0.0]

    def timed_space_step(space, dt):
        t0 = time.process_time()
        space_step(space, dt)
        physics[0] += time.process_time() - t0

    pymunk.Space.step = timed_space_step
    try:
        start = time.process_time()
        for action in actions:
            live += int(env.live.sum())
            env.step_async(action)
            observations, *_ = env.step_wait()
            digest.update(observations.tobytes())
        seconds = time.process_time() - start
    finally:
        pymunk.Space.step = space_step
        sensing.__dict__.pop("tables", None)  # the next run gets the class's method again
    return seconds / live * 1e6, physics[0] / len(actions) * 1e6, digest.hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--driver", choices=("ppo", "bbr", "random"), default="ppo")
    parser.add_argument("--train-timesteps", type=int, default=1_000_000,
                        help="--driver ppo: slot-steps of training before the actions are recorded")
    parser.add_argument("--random-share", type=float, default=0.1,
                        help="share of the bbr driver's actions replaced by random ones (default 0.1)")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--races", type=int, default=16)
    parser.add_argument("--spare", type=int, default=4)
    args = parser.parse_args()
    actions = record_actions(args.driver, args.steps, args.races, args.spare, args.random_share,
                             args.train_timesteps)
    results: dict[str, list[float]] = {name: [] for name in VARIANTS}
    physics: dict[str, list[float]] = {name: [] for name in VARIANTS}
    digests = set()
    for _ in range(args.repeats):
        for name in results:
            us, space_us, digest = run(actions, args.races, args.spare, name)
            results[name].append(us)
            physics[name].append(space_us)
            digests.add(digest)
    if len(digests) != 1:
        raise SystemExit("the variants gave different observations")
    print(f"RaceVecEnv, {args.races} races + {args.spare} spare, driver {args.driver}, {args.steps} steps x "
          f"{args.repeats} repeats, {simulation.RACES_PER_SPACE} races a space by default; CPU us per live "
          "agent-step (median; per repeat):")
    for name, values in results.items():
        print(f"  {name:12s} {statistics.median(values):6.2f}  ({', '.join(f'{v:.2f}' for v in values)}); "
              f"space steps {statistics.median(physics[name]):4.0f} us a control step")
    default = statistics.median(results["default"])
    for name in VARIANTS[1:]:
        print(f"  ratio default / {name}: {default / statistics.median(results[name]):.2f} (identical observations)")


if __name__ == "__main__":
    main()
