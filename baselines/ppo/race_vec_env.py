"""race_v0 as a Stable-Baselines3 VecEnv whose env copies are races of one batched simulation.

:class:`~baselines.ppo.vec_env.ParallelEnvVecEnv` steps each copy of ``race_v0`` on its own:
one pymunk step, one dynamics call and one sensor call per copy and control step. The race's
step costs mostly per call, not per car, so
copies of 8 cars spend most of their time on call overhead. :class:`RaceVecEnv` runs the
``n_races`` copies as races side by side in one :class:`~robo_arena.envs.race.batch.RaceBatch`
(``race_v0.batch_env(n_races=R, ...)``) and reads and writes
slots as numpy arrays, with no per-agent dicts on the way: one call per control step for all
cars (``benchmarks/ppo_throughput.py`` measures both adapters).

Slots and their semantics are those of :class:`ParallelEnvVecEnv` without an opponent team
(slot ``r * n_cars + j`` is car ``j`` of race ``r``):

* an ending car's slot reports ``done=True`` with ``info["terminal_observation"]``,
  ``info["TimeLimit.truncated"]`` (True at ``max_steps`` only, so SB3 bootstraps there and not
  at a crash or the finish), ``info["episode"] = {"r", "l", "t"}`` and race_v0's info for the
  car (``lap``, ``distance``, ``race_distance``, ``crashed``, ...);
* it then *waits* until every car of its race has ended: zero observation, reward 0,
  ``done=True``, ``info["dead_slot"] = True``, ``step_live[slot]`` False (MaskedPPO trains on
  live rows only);
* when every car of a race has ended, that race restarts at once (the others go on) and the
  race's first slot gets ``info["env_episode"] = {"r", "l", "agent_infos"}``.

Slot recycling (``spare_races=M``, off by default; ``spare_copies`` of ``make_vec_env``/
``train_ppo`` when ``PPOConfig.batched``): the simulation holds M more races than slot groups.
A car that ends frees its slot at once (the slot then waits, masked, as above); after each
step, while ``n_cars`` slots are free and a race is idle (all its cars ended), the lowest idle
race starts anew with its cars in the lowest free slots, and a race that is over waits out of
the race (``RaceBatch.retire_races``) until then. Episodes run to their own end, nothing is
truncated or fabricated, and each hand-over is a ``done=True`` followed by a grid start's
observation, as :class:`ParallelEnvVecEnv`'s ``spare_copies`` does; ``env_episode`` comes on
the slot of the race's first car that ended in its last step. ``slot_car[s]`` is the
simulation row (race ``row // n_cars``, car ``row % n_cars``) in slot ``s``, -1 while free.

Car restarts (``restart="car"``, off by default; ``restart`` of ``make_vec_env``/``train_ppo``
when ``PPOConfig.batched``): every slot is a car of its own that starts anew as soon as it ends,
in the same step, as an SB3 VecEnv's sub-env resets itself. The ending step reports
``done=True`` with ``terminal_observation``, ``TimeLimit.truncated`` and ``episode`` as above;
the observation returned is the new car's at its grid place, so no slot ever waits
(``step_live`` stays True) and no spare races are needed. A car's time limit is ``max_steps``
of its own (``RaceBatch.car_steps``), and each car's episode is reported on its slot as an
``env_episode`` of one agent (``"l"``: the car's steps). Only for cars that cannot interact:
``car_collisions=False`` (ghost cars, PPO's default) and ``sensors="lasers7"`` (the torcs preset
senses opponents, who would no longer have started with the car); then a car's episode is
what it would be in a race of its own, and the batch is only a way to step many at once.

Differences, all documented choices:

* a running car's slot gets an empty info dict (race_v0's per-car info is built only for cars
  that end: building it for every car every step would cost more than the simulation of a
  car does); nothing in SB3 or in :mod:`baselines.ppo.train` reads it;
* one generator for the whole batch: ``seed(s)`` seeds the next ``reset()`` with ``s`` (not
  ``s + c`` per copy), and race restarts continue that generator;
* the batch shares the physics sub-step count of each control step (that of the fastest car of
  all races), so a race here is not bit-identical to a lone ``race_v0`` with the same actions
  (with ``n_races=1`` it is, and a test checks that slot by slot);
* ``track="random"`` is refused (all races need one track), and ``render_mode`` must be None.

The simulation counts its resets and steps as simulation calls
(:func:`robo_arena.sim.parallel_env.simulation_calls`), so the harness's monitor sees a method
that trains on a RaceVecEnv of its own behind the monitor's back. In the harness a method
passes the monitor's batch instead (``RaceVecEnv(simulation=monitor.make_race_batch(...))``,
:class:`robo_arena.bench.race_batch.MonitoredRaceBatch`): the monitor then counts every
race's cost, steps and agent-steps from the simulation itself (the ``ppo-batched`` method).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

from robo_arena import race_v0
from robo_arena.envs.race.env import action_controls
from robo_arena.errors import UserError
from robo_arena.sim.validation import check_action_rows, check_seed, whole_numbers

MAX_RACES = 4096  # n_races + spare_races of one batch


class RaceVecEnv(VecEnv):
    """``n_races`` copies of ``race_v0(**env_kwargs)`` as one batched race, one slot per car.

    :param env_kwargs: keyword arguments of ``race_v0.parallel_env`` (checked by it).
    :param n_races: env copies (races) that hold slots, at least 1; n_races + spare_races at most MAX_RACES.
    :param spare_races: extra races without slots (slot recycling; default 0: off). A car
        that ends frees its slot; as soon as ``n_cars`` slots are free and a race is idle,
        that race starts anew with its cars in the lowest free slots.
    :param restart: ``"race"`` (default): a race restarts when all its cars have ended, and
        the slots of its ended cars wait until then; ``"car"``: each car restarts in its slot
        as soon as it ends (ghost cars with lasers7 sensors only; not with spare races).
    :param simulation: a batch of ``n_races + spare_races`` races built by someone else (the
        harness's :meth:`~robo_arena.bench.monitor.LearningCostMonitor.make_race_batch`),
        with ``env`` (the race_v0 env that describes every race: config and spaces) and the
        :class:`~robo_arena.envs.race.batch.RaceBatch` interface; ``env_kwargs`` must then be
        empty. Default: ``race_v0.batch_env(n_races + spare_races, **env_kwargs)``.
    """

    def __init__(self, env_kwargs: dict[str, Any] | None = None, n_races: int = 2, spare_races: int = 0,
                 simulation: Any = None, restart: str = "race"):
        env_kwargs = dict(env_kwargs or {})
        if env_kwargs.get("render_mode") is not None:
            raise ValueError("RaceVecEnv: render_mode must be None (a batch of races has no single picture)")
        for name, value, low in (("n_races", n_races, 1), ("spare_races", spare_races, 0)):
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
                raise UserError(f"RaceVecEnv: {name}={value!r} is not allowed; allowed: {whole_numbers(low)}")
        if n_races + spare_races > MAX_RACES:
            raise UserError(f"RaceVecEnv: n_races={n_races} + spare_races={spare_races} is more than one batch "
                            f"holds; allowed: n_races + spare_races <= {MAX_RACES}")
        if simulation is None:
            self.sim = race_v0.batch_env(n_races + spare_races, **env_kwargs)  # checks the arguments and the track
            self.prototype = self.sim.env  # the race every copy runs: config and spaces
        else:
            if env_kwargs:
                raise ValueError(f"RaceVecEnv: pass env_kwargs or simulation, not both (env_kwargs={env_kwargs!r})")
            if simulation.n_races != n_races + spare_races:
                raise ValueError(f"RaceVecEnv: the simulation holds {simulation.n_races} races; n_races + "
                                 f"spare_races = {n_races + spare_races}")
            self.prototype, self.sim = simulation.env, simulation
        config = self.config = self.prototype.config
        if restart not in ("race", "car"):
            raise ValueError(f"RaceVecEnv: restart={restart!r}; allowed: 'race' (a race restarts when all its cars "
                             "have ended) or 'car' (each car restarts as soon as it ends)")
        if restart == "car":
            if config.car_collisions or config.sensors != "lasers7":
                raise ValueError(
                    f"RaceVecEnv: restart='car' needs cars that cannot interact: car_collisions=False and "
                    f"sensors='lasers7' (got car_collisions={config.car_collisions}, sensors={config.sensors!r})"
                )
            if spare_races:
                raise ValueError(f"RaceVecEnv: restart='car' never leaves a slot waiting; spare_races must be 0, "
                                 f"got {spare_races}")
            if not hasattr(self.sim, "reset_cars"):
                raise ValueError("RaceVecEnv: restart='car' needs a simulation with reset_cars(); "
                                 f"{type(self.sim).__name__} has none")
        self.restart = restart
        self.n_races, self.spare_races = int(n_races), int(spare_races)
        self.n_cars = k = config.n_cars
        self.agents = list(self.prototype.possible_agents)
        obs_space = self.prototype.observation_space(self.agents[0])
        act_space = self.prototype.action_space(self.agents[0])
        super().__init__(n_races * k, obs_space, act_space)
        self.discrete = config.action_type == "discrete"
        if self.discrete:  # every (steer, throttle) pair's controls, row steer * n_throttle + throttle
            pairs = np.stack(np.meshgrid(*map(np.arange, act_space.nvec), indexing="ij"), axis=-1).reshape(-1, 2)
            self._pair_controls = action_controls("discrete", pairs)
            self._pair_weights = np.array([act_space.nvec[1], 1])  # (steer, throttle) -> its row
        self.live = np.zeros(self.num_envs, dtype=bool)  # slot has a car that acts next step
        self.step_live = np.ones(self.num_envs, dtype=bool)  # slot's last transition was real
        self.slot_car = np.arange(self.num_envs)  # the car (simulation row) in each slot; -1: free
        self.car_running = np.zeros(self.sim.n, dtype=bool)  # car holds a slot and has not ended
        self._race_starts = np.arange(0, self.sim.n, k)
        self._obs = np.zeros((self.num_envs, *obs_space.shape), dtype=obs_space.dtype)
        self._ep_return = np.zeros(self.num_envs)
        self._ep_len = np.zeros(self.num_envs, dtype=np.int64)
        self._car_t0 = np.zeros(self.sim.n)  # perf_counter at each car's start
        self._final: list[dict] = [{} for _ in range(self.sim.n_races)]
        self._seed: int | None = None
        self.np_random, _ = seeding.np_random(None)
        self._has_reset = False
        self._actions: np.ndarray | None = None
        self._start_obs: np.ndarray | None = None
        self.closed = False

    # -- seeding and resets -------------------------------------------------------------

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed the next ``reset()`` (one generator for every race); returns the per-slot seeds."""
        seed = check_seed(seed, "RaceVecEnv")
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._seed = seed
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        if self._seed is not None or not self._has_reset:
            self.np_random, _ = seeding.np_random(self._seed)
        self._seed, self._has_reset = None, True
        sim = self.sim
        sim.reset(self.np_random)
        if self.spare_races:  # the spare races wait, out of the race, until slots are free
            sim.retire_races(np.arange(self.n_races, sim.n_races))
        self.slot_car = np.arange(self.num_envs)
        self.car_running[:] = False
        self.car_running[: self.num_envs] = True
        self._obs[:] = sim.observe(np.arange(self.num_envs))
        # restart="car" without sensor noise: a car at rest on its grid place always sees the
        # same, so a restarted car gets the first observation of its place from here
        cached = self.restart == "car" and self.config.sensor_noise == 0 and self.config.start == "grid"
        self._start_obs = self._obs[: self.n_cars].copy() if cached else None
        self.live[:] = True
        self.step_live = self.live.copy()
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        self._car_t0[:] = time.perf_counter()
        self._final = [{} for _ in range(sim.n_races)]
        self.reset_infos = sim.infos(range(self.num_envs))
        self._reset_options()
        return self._obs.copy()

    # -- stepping -----------------------------------------------------------------------

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def _controls(self, actions: np.ndarray, live: np.ndarray) -> np.ndarray:
        """SB3's (num_envs, action) array -> the simulation's (n, 4) controls (0 for cars
        without a live slot)."""
        if actions.shape != (self.num_envs, *self.action_space.shape):
            raise UserError(
                f"RaceVecEnv: actions have shape {actions.shape}; expected {(self.num_envs, *self.action_space.shape)}"
            )
        every_car = self.restart == "car"  # every slot live, slot s holds car s
        slots = None if every_car else np.flatnonzero(live)
        batch = check_action_rows(actions if every_car else actions[live], self.action_space,
                                  lambda i: f"slot {i if slots is None else int(slots[i])}")
        if self.discrete:
            pair = batch.astype(np.intp) @ self._pair_weights
            rows = self._pair_controls[pair]
        else:
            rows = action_controls(self.config.action_type, batch)
        if every_car:
            return rows
        controls = np.zeros((self.sim.n, 4))
        controls[self.slot_car[live]] = rows
        return controls

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("RaceVecEnv: step_wait() without step_async()")
        if not self._has_reset:
            raise RuntimeError("RaceVecEnv: step before reset(); call reset() first")
        actions, self._actions = self._actions, None
        sim = self.sim
        step_live = self.live.copy()
        self.step_live = step_live
        events = sim.step(self._controls(actions, step_live))
        cars = self.slot_car[step_live]  # the cars that acted, in slot order
        observations = sim.observe(None if self.restart == "car" else cars)  # parked cars are not sensed
        car_terminated = events.crashed[cars] | events.finished[cars]
        clock = sim.car_steps[cars] if self.restart == "car" else sim.race_steps[sim.race[cars]]
        car_truncated = ~car_terminated & ((clock >= self.config.max_steps) | events.stalled[cars])  # stall rule
        rewards = np.zeros(self.num_envs)
        rewards[step_live] = events.reward[cars]
        self._ep_return += rewards
        self._ep_len += step_live
        obs = self._obs
        obs[step_live] = observations
        dones = ~step_live
        infos: list[dict] = [{} if live else {"dead_slot": True} for live in step_live.tolist()]
        car_ended = car_terminated | car_truncated
        if car_ended.any():
            ended_slots = np.flatnonzero(step_live)[car_ended]
            ended_cars = cars[car_ended]
            self._end_cars(ended_slots, ended_cars, car_terminated[car_ended], observations[car_ended], infos)
            dones[ended_slots] = True
            if self.restart == "car":
                self._restart_cars(ended_slots, ended_cars, infos)
                return obs.copy(), rewards.astype(np.float32), dones, infos
            obs[ended_slots] = 0
            self.live[ended_slots] = False
            self.car_running[ended_cars] = False
            races = np.unique(sim.race[ended_cars])
            over = races[~np.logical_or.reduceat(self.car_running, self._race_starts)[races]]
            if over.size:
                self._report(over, ended_slots, ended_cars, infos)
                if self.spare_races:
                    sim.retire_races(over)  # else its truncated cars would coast on
                else:
                    self._restart(over, [np.arange(r * self.n_cars, (r + 1) * self.n_cars) for r in over.tolist()])
            if self.spare_races:
                self.slot_car[ended_slots] = -1
        if self.spare_races:
            self._start_spare_races()
        return obs.copy(), rewards.astype(np.float32), dones, infos

    def _end_cars(self, slots, cars, terminated, last_observations, infos) -> None:
        now = time.perf_counter()
        for slot, car, is_terminal, last, info in zip(slots.tolist(), cars.tolist(), terminated.tolist(),
                                                      last_observations, self.sim.infos(cars.tolist())):
            race, j = divmod(car, self.n_cars)
            episode = {"r": float(self._ep_return[slot]), "l": int(self._ep_len[slot]), "t": now - self._car_t0[car]}
            self._final[race][self.agents[j]] = dict(info, episode=episode, terminated=is_terminal)
            info["episode"] = episode
            info["terminal_observation"] = last.copy()
            info["TimeLimit.truncated"] = not is_terminal
            infos[slot] = info

    def _report(self, races, ended_slots, ended_cars, infos) -> None:
        """``env_episode`` of each race that is over: on the race's first slot (the slot of
        its first car that ended this step, with slot recycling)."""
        for race in races.tolist():
            if self.spare_races:
                slot = int(ended_slots[np.flatnonzero(self.sim.race[ended_cars] == race)[0]])
            else:
                slot = race * self.n_cars
            finals = self._final[race]
            infos[slot]["env_episode"] = {
                "r": float(np.mean([f["episode"]["r"] for f in finals.values()])),
                "l": int(self.sim.race_steps[race]),
                "agent_infos": finals,
            }
            self._final[race] = {}

    def _restart_cars(self, slots: np.ndarray, cars: np.ndarray, infos: list[dict]) -> None:
        """``restart="car"``: report each ended car's episode on its slot, then start the car
        anew there (its new observation replaces the slot's)."""
        for slot, car in zip(slots.tolist(), cars.tolist()):
            race, j = divmod(car, self.n_cars)
            final = self._final[race].pop(self.agents[j])
            infos[slot]["env_episode"] = {"r": final["episode"]["r"], "l": final["episode"]["l"],
                                          "agent_infos": {self.agents[j]: final}}
        sim = self.sim
        sim.reset_cars(cars, self.np_random)
        self._obs[slots] = sim.observe(cars) if self._start_obs is None else self._start_obs[cars % self.n_cars]
        self._ep_return[slots] = 0.0
        self._ep_len[slots] = 0
        self._car_t0[cars] = time.perf_counter()
        for slot, info in zip(slots.tolist(), sim.infos(cars.tolist())):
            self.reset_infos[slot] = info

    def _start_spare_races(self) -> None:
        """Slot recycling: while ``n_cars`` slots are free and a race is idle, it starts in them."""
        free = np.flatnonzero(self.slot_car < 0)
        if len(free) < self.n_cars:
            return
        idle = np.flatnonzero(~np.logical_or.reduceat(self.car_running, self._race_starts))
        count = min(len(free) // self.n_cars, len(idle))
        if count:
            self._restart(idle[:count], np.split(free[: count * self.n_cars], count))

    def _restart(self, races: np.ndarray, slots: list[np.ndarray]) -> None:
        """Start ``races`` anew, race ``races[i]``'s cars in ``slots[i]`` (car order)."""
        sim = self.sim
        sim.reset_races(races, self.np_random)
        k = self.n_cars
        cars = (races[:, None] * k + np.arange(k)).ravel()  # race after race, car order
        new_slots = np.concatenate(slots)
        self.slot_car[new_slots] = cars
        self.car_running[cars] = True
        self._obs[new_slots] = sim.observe(cars)
        self.live[new_slots] = True
        self._ep_return[new_slots] = 0.0
        self._ep_len[new_slots] = 0
        self._car_t0[cars] = time.perf_counter()
        for slot, info in zip(new_slots.tolist(), sim.infos(cars.tolist())):
            self.reset_infos[slot] = info

    # -- the rest of the VecEnv interface ------------------------------------------------

    def close(self) -> None:
        self.closed = True

    def __enter__(self) -> "RaceVecEnv":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """One value per requested slot, read from the race_v0 env that describes every race
        (its ``config``, spaces, ``render_mode``, ...)."""
        return [getattr(self.prototype, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"RaceVecEnv: set_attr({attr_name!r}) is not supported (the races share one simulation)")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(f"RaceVecEnv: env_method({method_name!r}) is not supported (the races share one simulation)")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
