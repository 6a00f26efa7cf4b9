"""PPO training throughput on race_v0 beside PPO on a trivial env with the same spaces.

Run: ``python benchmarks/ppo_throughput.py [--timesteps 65536] [--repeats 3] [--spare-copies 2] [--reset-below 4]``

Both runs use the race_v0 default PPOConfig (``PPO_DEFAULTS["race_v0"]``: 2 copies x 8 cars,
lasers7 observations, MultiDiscrete([3, 3]) actions, 2 x 64 networks, one torch thread), the
same adapter (:class:`ParallelEnvVecEnv`) and :class:`MaskedPPO`, in one process, alternating.
The trivial env has 8 agents with the same observation and action spaces; its step returns
constant observations and never ends an agent early, so its cost is PPO's own (rollout forward
passes, adapter, SB3 book-keeping, the update). Figures, medians of ``--repeats``:

* ``slot-steps/s``: SB3's timesteps per second (every slot, every step, waiting slots included);
* ``agent-steps/s``: live agent-steps per second (the transitions PPO learns from);
* ``cpu agent-steps/s``: the same per second of this process's CPU time (``time.process_time``;
  one torch thread, so this is the single core's work). On a shared machine the CPU figure is
  the steadier one: other jobs change the wall clock of one measurement but not its CPU time;
* ``env share``: the part of the CPU time spent inside the env copies' ``step`` calls;
* ratio = race agent-steps/s / trivial agent-steps/s (goal >= 0.8), on wall and on CPU time.

Two optional adapter modes, not the default, are timed beside it (``0`` leaves one out):
``--spare-copies M`` (slot recycling: M extra env copies start new episodes in the slots of
cars that have crashed; episodes are not shortened) and ``--reset-below K`` (early reset: a copy
resets once fewer than K of its 8 cars are running, the rest truncated; see
``ParallelEnvVecEnv``).

Each env's first reset (race_v0 builds its sensor-culling tables, about 1 s) is done before
the clock starts.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from stable_baselines3.common.callbacks import BaseCallback

from baselines.ppo.config import default_config
from baselines.ppo.masked import live_mask
from baselines.ppo.train import build_model, make_vec_env
from baselines.ppo.vec_env import ParallelEnvVecEnv
from robo_arena import race_v0


class TrivialEnv(ParallelEnv):
    """n agents with the given spaces; constant observation, reward 0, truncation at max_steps."""

    metadata = {"name": "trivial_v0"}
    render_mode = None

    def __init__(self, n_agents: int, observation_space: spaces.Space, action_space: spaces.Space, max_steps: int):
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self._obs_space, self._act_space, self.max_steps = observation_space, action_space, max_steps
        self._obs = np.full(observation_space.shape, 0.5, dtype=observation_space.dtype)

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        self.t = 0
        self.agents = list(self.possible_agents)
        return {a: self._obs for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.t += 1
        done = self.t >= self.max_steps
        agents = self.agents
        if done:
            self.agents = []
        return (
            {a: self._obs for a in agents},
            {a: 0.0 for a in agents},
            {a: False for a in agents},
            {a: done for a in agents},
            {a: {} for a in agents},
        )


class LiveCounter(BaseCallback):
    def __init__(self):
        super().__init__()
        self.live = 0

    def _on_step(self) -> bool:
        mask = live_mask(self.training_env)
        self.live += int(mask.sum()) if mask is not None else self.training_env.num_envs
        return True


def time_env_steps(vec_env) -> list[float]:
    """Wrap each env copy's ``step`` to add its CPU seconds to the returned one-item list."""
    spent = [0.0]
    for env in vec_env.envs:
        step = env.step

        def timed(actions, step=step):
            t0 = time.process_time()
            try:
                return step(actions)
            finally:
                spent[0] += time.process_time() - t0

        env.step = timed
    return spent


def time_ppo(vec_env, config, timesteps: int) -> dict[str, float]:
    model = build_model(vec_env, config)
    vec_env.reset()  # warm-up: race_v0's first reset builds its sensor tables (~1 s), not timed
    counter = LiveCounter()
    env_cpu = time_env_steps(vec_env)
    start, cpu0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=timesteps, callback=counter)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu0
    vec_env.close()
    return {
        "slot": model.num_timesteps / seconds,
        "live": counter.live / seconds,
        "cpu_live": counter.live / cpu,
        "live_fraction": counter.live / model.num_timesteps,
        "env_share": env_cpu[0] / cpu,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=65536, help="SB3 timesteps per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--spare-copies", type=int, default=2,
                        help="also time race_v0 with ParallelEnvVecEnv(spare_copies=M) (0: skip; default 2)")
    parser.add_argument("--reset-below", type=int, default=4,
                        help="also time race_v0 with ParallelEnvVecEnv(reset_below=K) (0: skip; default 4)")
    args = parser.parse_args()
    config = default_config("race_v0").replace(progress_bar=False)
    probe = race_v0.parallel_env(**config.env_kwargs)
    n_cars = len(probe.possible_agents)
    obs_space, act_space = probe.observation_space("car_0"), probe.action_space("car_0")
    max_steps = config.env_kwargs.get("max_steps", 3000)
    variants = {"race_v0": {}}  # name -> make_vec_env keyword arguments
    if args.spare_copies:
        variants[f"race_v0 spare_copies={args.spare_copies}"] = {"spare_copies": args.spare_copies}
    if args.reset_below:
        variants[f"race_v0 reset_below={args.reset_below}"] = {"reset_below": args.reset_below}

    results: dict[str, list[dict]] = {name: [] for name in [*variants, "trivial"]}
    for repeat in range(args.repeats):
        cfg = config.replace(seed=repeat)
        for name, kwargs in variants.items():
            results[name].append(time_ppo(make_vec_env("race_v0", cfg, **kwargs), cfg, args.timesteps))
        trivial = ParallelEnvVecEnv(
            [lambda: TrivialEnv(n_cars, obs_space, act_space, max_steps) for _ in range(cfg.n_envs)]
        )
        results["trivial"].append(time_ppo(trivial, cfg, args.timesteps))

    print(f"PPO ({config.n_envs} copies x {n_cars} agents, obs {obs_space.shape}, actions {act_space}), "
          f"{args.timesteps} timesteps x {args.repeats} repeats, medians:")
    med = {name: {k: statistics.median(r[k] for r in rows) for k in rows[0]} for name, rows in results.items()}
    width = max(len(name) for name in med)
    for name, m in med.items():
        print(f"  {name:{width}s}  slot-steps/s {m['slot']:6.0f}  agent-steps/s {m['live']:6.0f}  "
              f"cpu agent-steps/s {m['cpu_live']:6.0f}  live fraction {m['live_fraction']:.2f}  "
              f"env share {m['env_share']:.2f}")
    for name in med:
        if name == "trivial":
            continue
        per_repeat = [r["cpu_live"] / t["cpu_live"] for r, t in zip(results[name], results["trivial"])]
        print(f"ratio {name} / trivial: agent-steps/s {med[name]['live'] / med['trivial']['live']:.2f} (wall), "
              f"{med[name]['cpu_live'] / med['trivial']['cpu_live']:.2f} (cpu; per repeat "
              f"{', '.join(f'{x:.2f}' for x in per_repeat)}), slot-steps/s "
              f"{med[name]['slot'] / med['trivial']['slot']:.2f} (goal >= 0.80)")


if __name__ == "__main__":
    main()
