"""Many races of a race task in one simulation, counted by the harness's monitor.

:meth:`LearningCostMonitor.make_race_batch(n_races, **choices)
<robo_arena.bench.monitor.LearningCostMonitor.make_race_batch>` builds the task's race_v0
(the method's ``choices`` validated as for ``make_env``) and runs ``n_races`` of its races
side by side in one :class:`~robo_arena.envs.race.batch.RaceBatch` (race_v0's public batch
API). A method drives it through the batch's own interface (``reset``, ``reset_races``,
``reset_cars``, ``retire_races``, ``step``, ``observe``, ``infos`` and the per-car arrays), as
:class:`baselines.ppo.RaceVecEnv` does; every state-changing call goes through the monitor's
charging API, which reads its charges from the batch itself, never from the method:

* a race's first control step after ``reset`` or ``reset_races`` starts an episode (a race
  that is reset and retired before it steps is none);
* for the attempts rule (:mod:`robo_arena.bench.attempts`), a car's episode starts at its first
  control step after a reset of its race or of the car (``reset_cars``), numbered in car order
  among the cars starting in that step; it ends without success when the car crashes or
  stalls (the race's ``stall_distance`` rule), or when it is reset or retired while still
  racing (a truncation);
* each step charges one environment step per race with a car that acted, one agent-step per
  car that acted, and the task's cost (``cars_destroyed``: the cars destroyed in the step);
* the success measure (``clean_laps``) is the most clean laps of any car that acted.

These are the figures a :class:`~robo_arena.bench.monitor.MonitoredEnv` per race gives, so
the cost of a batched method compares with the others'. Supported: race tasks with cost
``cars_destroyed`` or ``episodes`` and success ``clean_laps`` (judged during training); the
others raise ValueError. A race of a batch is not bit-identical to the same race alone (the
batch shares its physics sub-step count; see the simulation's docstring).
"""

from __future__ import annotations

import numpy as np

from robo_arena.envs.race.batch import RaceBatch

BATCH_COSTS = ("cars_destroyed", "episodes")
BATCH_SUCCESS = ("clean_laps",)


class MonitoredRaceBatch:
    """``n_races`` races of the monitor's race task in one simulation; see the module docstring.

    ``env`` is the task's race_v0 environment with the method's choices (for its ``config``
    and spaces; it is never reset or stepped). Reads (``alive``, ``race``, ``race_steps``,
    ``clean_laps``, ``distance()``, ``infos(rows)``, ...) go to the
    :class:`~robo_arena.envs.race.batch.RaceBatch`.
    """

    def __init__(self, monitor, n_races: int, choices: dict):
        task = monitor.task
        if not task.batched:
            raise ValueError(f"make_race_batch: task {task.id} is not a race task "
                             f"({task.env_module} has no batch_env)")
        if task.evaluation is not None or task.success not in BATCH_SUCCESS or task.cost not in BATCH_COSTS:
            raise ValueError(
                f"make_race_batch: task {task.id} (cost {task.cost!r}, success {task.success!r}) is not supported; "
                f"a batch supports cost in {BATCH_COSTS} and success in {BATCH_SUCCESS}, judged during training"
            )
        self._sim: RaceBatch = task.make_batch(n_races, **choices)
        self.env = self._sim.env
        self._monitor = monitor
        self._destroyed_cost = task.cost == "cars_destroyed"
        self._pending = np.zeros(n_races, bool)  # reset, not yet stepped: its episode starts at its first step
        n = n_races * self.env.config.n_cars
        self._car_pending = np.zeros(n, bool)  # car reset, not yet stepped
        self._number = np.full(n, -1, np.int64)  # number of each car's running episode, -1: none

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._sim, name)

    def _call(self, method, *args):
        with self._monitor.counted_call():
            return method(*args)

    def _abandon(self, cars: np.ndarray) -> None:
        """``cars`` (a mask) leave their episodes before these ended: each running one failed."""
        running = cars & (self._number >= 0)
        self._monitor.end_agent_episodes(self._number[running].tolist())
        self._number[running] = -1

    def _race_cars(self, races) -> np.ndarray:
        return np.isin(self._sim.race, np.asarray(races, np.intp))

    def reset(self, rng: np.random.Generator) -> None:
        self._call(self._sim.reset, rng)
        self._abandon(np.ones(self._sim.n, bool))
        self._pending[:] = True
        self._car_pending[:] = True

    def reset_races(self, races, rng: np.random.Generator) -> None:
        self._call(self._sim.reset_races, races, rng)
        cars = self._race_cars(races)
        self._abandon(cars)
        self._pending[np.asarray(races, np.intp)] = True
        self._car_pending[cars] = True

    def reset_cars(self, cars, rng: np.random.Generator) -> None:
        """Restart single cars (ghost cars only, see :meth:`RaceBatch.reset_cars`); a car's
        new episode starts at its next control step."""
        self._call(self._sim.reset_cars, cars, rng)
        mask = np.zeros(self._sim.n, bool)
        mask[np.asarray(cars, np.intp)] = True
        self._abandon(mask)
        self._car_pending[mask] = True

    def retire_races(self, races) -> None:
        self._sim.retire_races(races)  # no physics: the cars stop where they are
        cars = self._race_cars(races)
        self._abandon(cars)
        self._pending[np.asarray(races, np.intp)] = False
        self._car_pending[cars] = False

    def step(self, controls: np.ndarray):
        sim = self._sim
        acting = sim.alive.copy()
        events = self._call(sim.step, controls)
        racing = np.zeros(sim.n_races, bool)
        racing[sim.race[acting]] = True
        started = int((racing & self._pending).sum())
        self._pending &= ~racing
        monitor = self._monitor
        if started:
            monitor.count_episodes(started)
        destroyed = int((events.crashed & acting).sum())
        self._count_car_episodes(acting, events)
        cost = destroyed if self._destroyed_cost else 0
        progress = float(sim.clean_laps[acting].max(initial=0))
        n_acting = int(acting.sum())
        monitor.count_steps(int(racing.sum()), n_acting, cost, progress, n_acting, destroyed)
        return events

    def _count_car_episodes(self, acting: np.ndarray, events) -> None:
        """The attempts rule: number the cars whose episode starts in this step (car order),
        then the ones that succeeded and the ones that crashed."""
        monitor, sim = self._monitor, self._sim
        starting = np.flatnonzero(acting & self._car_pending)
        self._car_pending[starting] = False
        if starting.size:
            self._number[starting] = np.asarray(monitor.start_agent_episodes(int(starting.size)))
        running = acting & (self._number >= 0)
        won = running & (sim.clean_laps >= monitor.task.target)
        ended = running & (events.crashed | events.finished | events.stalled)
        failed = ended & ~won
        monitor.end_agent_episodes(self._number[failed].tolist(), self._number[won].tolist())
        self._number[ended] = -1
