"""PPO training throughput on race_v0 beside PPO on a trivial env with the same spaces.

Run: ``python benchmarks/ppo_throughput.py [--timesteps 131072] [--repeats 3] [--spare-copies 2]
[--reset-below 4] [--batched-races 16] [--batched-n-steps 128] [--batched-spare 4 ...]
[--no-default-layout] [--no-car-restarts]``

Two slot layouts, each with its own trivial baselines, all in one process:

1. The race_v0 default PPOConfig (``PPO_DEFAULTS["race_v0"]``: 2 copies x 8 cars, lasers7
   observations, MultiDiscrete([3, 3]) actions, 2 x 64 networks, one torch thread, 256 steps a
   rollout) with :class:`MaskedPPO`, through
   * the default adapter (:class:`ParallelEnvVecEnv`, one race_v0 per copy);
   * the same with two optional adapter modes, not the default (``0`` leaves one out):
     ``--spare-copies M`` (slot recycling: M extra env copies start new episodes in the slots
     of cars that have crashed; episodes are not shortened) and ``--reset-below K`` (early
     reset: a copy resets once fewer than K of its 8 cars are running, the rest truncated);
   * :class:`RaceVecEnv` (``batched=True``: the 2 copies as 2 races of one simulation);
   * ``race_v0 replayed (env free)`` (``--replay N``, default 4; 0 skips it): N rollouts of the
     default adapter's race, recorded from the start of a training run (observations, rewards,
     dones, infos and live masks) and replayed whatever PPO's actions are: PPO's own cost on the
     race's data, waiting slots included, with an env and adapter that cost nothing, i.e. the
     most any speed-up of race_v0's step or of the adapter could give this layout.
   ``--no-default-layout`` skips it.
2. ``--batched-races R`` copies (default 16; 0 skips the layout) as R races of one simulation
   (``batched=True, n_envs=R``, ``n_steps=--batched-n-steps``, default 128: 16384 rows a
   rollout), alone and with each ``--batched-spare M`` spare races (default 4: slot
   recycling, the slots of crashed cars go to a new race as soon as 8 are free) and with car
   restarts (``restart="car"``: each car restarts in its slot as soon as it ends, so no row
   waits; ``--no-car-restarts`` skips it). This layout
   learns at least as well per agent-step as the default (``benchmarks/ppo_race.py --batched
   --n-envs 16 --n-steps 128 --spare-copies 4``; figures in ``docs/baselines/ppo.md``).

Trivial baselines, per layout: ``trivial`` is an env of 8 agents with the same spaces through
the same ParallelEnvVecEnv (constant observations, never ends an agent early: PPO's own cost
plus the adapter's); ``trivial arrays`` is a VecEnv that returns preallocated arrays (PPO's
cost alone, the strictest peer).

The variants of a layout train side by side, interleaved: each *round* advances every
variant by one rollout and its update, so the machine's slow and fast spells fall on all of
them alike (other jobs change the CPU time of a measurement too, not only its wall time).
``--timesteps`` is each variant's budget per repeat: the race's figures cover that much of a
training run, from the random policy on. Early rollouts crash most cars within a few seconds,
so their races end together; later some cars run to the time limit while others crash, and
more rows wait. A budget of 1M slot-steps (``--timesteps 1048576``, about 2 minutes a variant)
spans a whole run of the 16-race layout up to laps. Figures, over all rounds and repeats:

* ``slot-steps/s``: SB3's timesteps per second (every slot, every step, waiting slots included);
* ``agent-steps/s``: live agent-steps per second (the transitions PPO learns from);
* ``cpu agent-steps/s``: the same per second of this process's CPU time (``time.process_time``;
  one torch thread, so this is the single core's work);
* ``env share``: the part of the CPU time spent inside the env copies' ``step`` calls (for
  RaceVecEnv: the simulation's step, observe and race or car restarts); ``vecenv share``: inside the
  VecEnv's ``step_wait`` (the env plus the adapter around it);
* ratio = race agent-steps/s / trivial arrays agent-steps/s of the same layout (goal >= 0.8),
  on wall and on CPU time, with the per-repeat ratios and the median and quartiles of the
  per-round ratios; then the same rates' ratio to ``trivial`` (the trivial env behind the
  per-copy adapter: the issue's "trivial environment with the same observation and action
  sizes" as a user would run it), wall and CPU.

Each env's first reset (race_v0 builds its sensor-culling tables, about 1 s) and one warm-up
round per variant are done before the clock starts.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from baselines.ppo.config import default_config
from baselines.ppo.masked import live_mask
from baselines.ppo.race_vec_env import RaceVecEnv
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


class ArrayVecEnv(VecEnv):
    """The VecEnv methods that a VecEnv of plain arrays, with no env behind it, answers alike."""

    def step_async(self, actions):
        pass

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        if attr_name == "render_mode":
            return [None] * self.num_envs
        raise AttributeError(attr_name)

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(attr_name)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(method_name)

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


class TrivialVecEnv(ArrayVecEnv):
    """``num_envs`` slots of the given spaces as preallocated arrays: constant observations,
    reward 0, every slot truncated together at ``max_steps`` (with ``terminal_observation``)."""

    def __init__(self, num_envs: int, observation_space: spaces.Space, action_space: spaces.Space, max_steps: int):
        super().__init__(num_envs, observation_space, action_space)
        self.max_steps = max_steps
        self._obs = np.full((num_envs, *observation_space.shape), 0.5, dtype=observation_space.dtype)
        self._rewards = np.zeros(num_envs, dtype=np.float32)
        self._running = np.zeros(num_envs, dtype=bool)
        self._ending = np.ones(num_envs, dtype=bool)
        self._empty = [{} for _ in range(num_envs)]
        self.t = 0

    def reset(self):
        self.t = 0
        return self._obs.copy()

    def step_wait(self):
        self.t += 1
        if self.t < self.max_steps:
            return self._obs.copy(), self._rewards.copy(), self._running.copy(), list(self._empty)
        self.t = 0
        infos = [{"terminal_observation": self._obs[0].copy(), "TimeLimit.truncated": True} for _ in range(self.num_envs)]
        return self._obs.copy(), self._rewards.copy(), self._ending.copy(), infos


class RecordingVecEnv(VecEnvWrapper):
    """Passes a VecEnv through and keeps every step's outputs and live mask (for :class:`ReplayVecEnv`)."""

    def __init__(self, venv: VecEnv):
        super().__init__(venv)
        self.first_obs = None
        self.steps: list[tuple] = []

    def reset(self):
        obs = self.venv.reset()
        self.first_obs = obs.copy() if self.first_obs is None else self.first_obs
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self.steps.append((obs.copy(), rewards.copy(), dones.copy(), [dict(info) for info in infos],
                           live_mask(self.venv).copy()))
        return obs, rewards, dones, infos


class ReplayVecEnv(ArrayVecEnv):
    """A recorded run's outputs (observations, rewards, dones, infos, live masks), step after
    step and round again, whatever the actions: PPO's cost on the race's data with an env that
    costs nothing (the bound on what a faster env could give)."""

    def __init__(self, recording: RecordingVecEnv):
        super().__init__(recording.num_envs, recording.observation_space, recording.action_space)
        self._first, self._steps, self._next = recording.first_obs, recording.steps, 0
        self.step_live = np.ones(self.num_envs, dtype=bool)

    def reset(self):
        self.step_live = np.ones(self.num_envs, dtype=bool)
        return self._first.copy()

    def step_wait(self):
        obs, rewards, dones, infos, live = self._steps[self._next]
        self._next = (self._next + 1) % len(self._steps)
        self.step_live = live
        return obs.copy(), rewards.copy(), dones.copy(), [dict(info) for info in infos]


def record_race(config, rollouts: int) -> RecordingVecEnv:
    """``rollouts`` rollouts of PPO on the default race_v0 path, recorded from the start of training."""
    recording = RecordingVecEnv(make_vec_env("race_v0", config))
    model = build_model(recording, config)
    model.learn(total_timesteps=rollouts * config.n_steps * recording.num_envs)
    recording.close()
    return recording


class LiveCounter(BaseCallback):
    def __init__(self):
        super().__init__()
        self.live = 0

    def _on_step(self) -> bool:
        mask = live_mask(self.training_env)
        self.live += int(mask.sum()) if mask is not None else self.training_env.num_envs
        return True


def timed_calls(owner, names, spent: list[float]) -> None:
    """Replace ``owner``'s methods ``names`` by wrappers that add their CPU seconds to ``spent[0]``."""

    def timed(call):
        def wrapper(*args):
            t0 = time.process_time()
            try:
                return call(*args)
            finally:
                spent[0] += time.process_time() - t0

        return wrapper

    for name in names:
        setattr(owner, name, timed(getattr(owner, name)))


class Measured:
    """One variant's PPO, advanced one rollout and its update at a time (:meth:`round`), with
    the CPU time of the round, of the env's own calls (``env``: each env copy's ``step``, or
    the batched simulation's ``step``, ``observe``, ``reset_races`` and ``reset_cars``) and of the VecEnv's
    ``step_wait`` (``vecenv``: the env plus the adapter around it)."""

    def __init__(self, vec_env, config):
        self.model = build_model(vec_env, config)
        vec_env.reset()  # warm-up: race_v0's first reset builds its sensor tables (~1 s)
        self.vec_env = vec_env
        self.counter = LiveCounter()
        self.env_cpu, self.vecenv_cpu = [0.0], [0.0]
        if isinstance(vec_env, RaceVecEnv):
            timed_calls(vec_env.sim, ("step", "observe", "reset_races", "reset_cars"), self.env_cpu)
        for env in getattr(vec_env, "envs", []):
            timed_calls(env, ("step",), self.env_cpu)
        timed_calls(vec_env, ("step_wait",), self.vecenv_cpu)
        self.rollout = config.n_steps * vec_env.num_envs
        self.rounds: list[dict[str, float]] = []
        self.round()  # warm-up round (torch's first passes, the first reset), not recorded
        self.rounds.clear()

    def round(self) -> None:
        live0, slots0 = self.counter.live, self.model.num_timesteps
        env0, vecenv0 = self.env_cpu[0], self.vecenv_cpu[0]
        start, cpu0 = time.perf_counter(), time.process_time()
        self.model.learn(total_timesteps=self.rollout, callback=self.counter, reset_num_timesteps=False)
        self.rounds.append({
            "wall": time.perf_counter() - start, "cpu": time.process_time() - cpu0,
            "live": self.counter.live - live0, "slots": self.model.num_timesteps - slots0,
            "env": self.env_cpu[0] - env0, "vecenv": self.vecenv_cpu[0] - vecenv0,
        })

    def totals(self) -> dict[str, float]:
        return summarise(self.rounds)


def summarise(rounds: list[dict[str, float]]) -> dict[str, float]:
    """Rates and shares of the sums over ``rounds`` (see the module docstring)."""
    total = {key: sum(r[key] for r in rounds) for key in rounds[0]}
    return {
        "slot": total["slots"] / total["wall"],
        "live": total["live"] / total["wall"],
        "cpu_live": total["live"] / total["cpu"],
        "live_fraction": total["live"] / total["slots"],
        "env_share": total["env"] / total["cpu"],
        "vecenv_share": total["vecenv"] / total["cpu"],
    }


def measure(makers: dict, config, timesteps: int) -> dict[str, Measured]:
    """Every variant's PPO, interleaved: each round advances every variant by one rollout
    (and its update), so the machine's slow and fast spells fall on all of them alike."""
    runs = {name: Measured(make(config), config) for name, make in makers.items()}
    n_rounds = max(1, timesteps // next(iter(runs.values())).rollout)
    for _ in range(n_rounds):
        for run in runs.values():
            run.round()
    for run in runs.values():
        run.vec_env.close()
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=131072,
                        help="SB3 timesteps per variant and repeat, in rounds of one rollout (default 131072)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--spare-copies", type=int, default=2,
                        help="also time race_v0 with ParallelEnvVecEnv(spare_copies=M) (0: skip; default 2)")
    parser.add_argument("--reset-below", type=int, default=4,
                        help="also time race_v0 with ParallelEnvVecEnv(reset_below=K) (0: skip; default 4)")
    parser.add_argument("--batched-races", type=int, default=16,
                        help="second layout: this many copies as races of one RaceVecEnv (0: skip; default 16)")
    parser.add_argument("--batched-n-steps", type=int, default=128,
                        help="rollout steps per slot of the second layout (default 128)")
    parser.add_argument("--batched-spare", type=int, nargs="*", default=[4],
                        help="also time the second layout with these many spare races (slot recycling; "
                             "default 4; none or 0: skip)")
    parser.add_argument("--car-restarts", action=argparse.BooleanOptionalAction, default=True,
                        help="also time the second layout with restart='car' (each car restarts as soon as it "
                             "ends); --no-car-restarts skips it")
    parser.add_argument("--replay", type=int, default=4,
                        help="also time PPO on a replay of this many recorded rollouts of the default layout's "
                             "race (the env costing nothing: the bound a faster env could reach; 0: skip; default 4)")
    parser.add_argument("--default-layout", action=argparse.BooleanOptionalAction, default=True,
                        help="time the first layout (PPO_DEFAULTS: 2 copies x 8 cars); --no-default-layout skips it")
    args = parser.parse_args()
    config = default_config("race_v0").replace(progress_bar=False)
    probe = race_v0.parallel_env(**config.env_kwargs)
    n_cars = len(probe.possible_agents)
    obs_space, act_space = probe.observation_space("car_0"), probe.action_space("car_0")
    max_steps = config.env_kwargs.get("max_steps", 3000)

    def trivial(cfg):
        return ParallelEnvVecEnv([lambda: TrivialEnv(n_cars, obs_space, act_space, max_steps) for _ in range(cfg.n_envs)])

    def trivial_arrays(cfg):
        return TrivialVecEnv(cfg.n_envs * n_cars, obs_space, act_space, max_steps)

    # layout name -> (config, {variant name: vec env factory}); the last two of each are trivial.
    default_variants = {"race_v0": lambda cfg: make_vec_env("race_v0", cfg)}
    if args.spare_copies:
        default_variants[f"race_v0 spare_copies={args.spare_copies}"] = (
            lambda cfg: make_vec_env("race_v0", cfg, spare_copies=args.spare_copies))
    if args.reset_below:
        default_variants[f"race_v0 reset_below={args.reset_below}"] = (
            lambda cfg: make_vec_env("race_v0", cfg, reset_below=args.reset_below))
    default_variants["race_v0 batched (RaceVecEnv)"] = lambda cfg: make_vec_env("race_v0", cfg.replace(batched=True))
    if args.replay and args.default_layout:
        recorded = record_race(config, args.replay)
        default_variants["race_v0 replayed (env free)"] = lambda cfg: ReplayVecEnv(recorded)
    layouts = {}
    if args.default_layout:
        layouts[f"{config.n_envs} copies x {n_cars} cars, n_steps {config.n_steps}"] = (config, default_variants)
    if args.batched_races:
        races = args.batched_races
        batched = config.replace(batched=True, n_envs=races, n_steps=args.batched_n_steps)
        variants = {"race_v0 batched (RaceVecEnv)": lambda cfg: make_vec_env("race_v0", cfg)}
        for spare in filter(None, args.batched_spare):
            variants[f"race_v0 batched, spare_races={spare}"] = (
                lambda cfg, spare=spare: make_vec_env("race_v0", cfg, spare_copies=spare))
        if args.car_restarts:
            variants["race_v0 batched, restart=car"] = lambda cfg: make_vec_env("race_v0", cfg, restart="car")
        layouts[f"{races} copies x {n_cars} cars, n_steps {batched.n_steps}"] = (batched, variants)
    for cfg, variants in layouts.values():
        variants["trivial"] = lambda cfg: trivial(cfg.replace(batched=False))
        variants["trivial arrays"] = trivial_arrays

    print(f"PPO, obs {obs_space.shape}, actions {act_space}, {args.timesteps} timesteps x {args.repeats} repeats, "
          "variants interleaved rollout by rollout:")
    for layout, (cfg0, variants) in layouts.items():
        runs: dict[str, list[Measured]] = {name: [] for name in variants}
        for repeat in range(args.repeats):
            for name, run in measure(variants, cfg0.replace(seed=repeat), args.timesteps).items():
                runs[name].append(run)
        n_rounds = sum(len(run.rounds) for run in runs["trivial arrays"])
        print(f"\n{layout} ({n_rounds} rounds of one rollout each):")
        totals = {name: summarise([r for run in rs for r in run.rounds]) for name, rs in runs.items()}
        width = max(len(name) for name in totals)
        for name, m in totals.items():
            print(f"  {name:{width}s}  slot-steps/s {m['slot']:6.0f}  agent-steps/s {m['live']:6.0f}  "
                  f"cpu agent-steps/s {m['cpu_live']:6.0f}  live fraction {m['live_fraction']:.2f}  "
                  f"env share {m['env_share']:.2f}  vecenv share {m['vecenv_share']:.2f}")
        peer = "trivial arrays"
        for name in totals:
            if name.startswith("trivial"):
                continue
            per_repeat = [run.totals()["cpu_live"] / base.totals()["cpu_live"] for run, base in zip(runs[name], runs[peer])]
            per_round = [(r["live"] / r["cpu"]) / (b["live"] / b["cpu"])
                         for run, base in zip(runs[name], runs[peer]) for r, b in zip(run.rounds, base.rounds)]
            q1, q2, q3 = statistics.quantiles(per_round, n=4) if len(per_round) > 1 else per_round * 3
            print(f"  ratio {name} / {peer}: agent-steps/s {totals[name]['live'] / totals[peer]['live']:.2f} (wall), "
                  f"{totals[name]['cpu_live'] / totals[peer]['cpu_live']:.2f} (cpu; per repeat "
                  f"{', '.join(f'{x:.2f}' for x in per_repeat)}; per round median {q2:.2f}, quartiles "
                  f"{q1:.2f}-{q3:.2f}), slot-steps/s {totals[name]['slot'] / totals[peer]['slot']:.2f} (goal >= 0.80)")
            print(f"  ratio {name} / trivial: agent-steps/s {totals[name]['live'] / totals['trivial']['live']:.2f} "
                  f"(wall), {totals[name]['cpu_live'] / totals['trivial']['cpu_live']:.2f} (cpu)")


if __name__ == "__main__":
    main()
