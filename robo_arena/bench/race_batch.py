"""Many races of a race task in one simulation, counted by the harness's monitor.

:meth:`LearningCostMonitor.make_race_batch(n_races, **choices)
<robo_arena.bench.monitor.LearningCostMonitor.make_race_batch>` builds the task's race_v0
(the method's ``choices`` validated as for ``make_env``) and runs ``n_races`` of its races
side by side in one :class:`~robo_arena.envs.race.simulation.RaceSimulation`
(``n_races=...``). A method drives the batch through the simulation's own interface
(``reset``, ``reset_races``, ``retire_races``, ``step``, ``observe`` and the per-car arrays),
as :class:`baselines.ppo.RaceVecEnv` does; every state-changing call goes through the
monitor, which reads its charges from the simulation itself, never from the method:

* a race's first control step after ``reset`` or ``reset_races`` starts an episode (a race
  that is reset and retired before it steps is none);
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

from robo_arena.envs.race.simulation import RaceSimulation

BATCH_COSTS = ("cars_destroyed", "episodes")
BATCH_SUCCESS = ("clean_laps",)


class MonitoredRaceBatch:
    """``n_races`` races of the monitor's race task in one simulation; see the module docstring.

    ``env`` is the task's race_v0 environment with the method's choices (for its ``config``
    and spaces; it is never reset or stepped). Reads (``alive``, ``race``, ``race_steps``,
    ``clean_laps``, ``distance()``, ...) go to the simulation.
    """

    def __init__(self, monitor, n_races: int, choices: dict):
        task = monitor.task
        if not task.env_module.endswith("race_v0"):
            raise ValueError(f"make_race_batch: task {task.id} is not a race task ({task.env_module})")
        if task.evaluation is not None or task.success not in BATCH_SUCCESS or task.cost not in BATCH_COSTS:
            raise ValueError(
                f"make_race_batch: task {task.id} (cost {task.cost!r}, success {task.success!r}) is not supported; "
                f"a batch supports cost in {BATCH_COSTS} and success in {BATCH_SUCCESS}, judged during training"
            )
        self.env = task.make_env(**choices).unwrapped
        self._monitor = monitor
        self._sim = RaceSimulation(self.env.config, n_races=n_races)
        self._destroyed_cost = task.cost == "cars_destroyed"
        self._pending = np.zeros(n_races, bool)  # reset, not yet stepped: its episode starts at its first step

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._sim, name)

    def _call(self, method, *args):
        monitor = self._monitor
        monitor._check_running()
        try:
            return method(*args)
        finally:
            monitor._account_calls()

    def reset(self, rng: np.random.Generator) -> None:
        self._call(self._sim.reset, rng)
        self._pending[:] = True

    def reset_races(self, races, rng: np.random.Generator) -> None:
        self._call(self._sim.reset_races, races, rng)
        self._pending[np.asarray(races, np.intp)] = True

    def retire_races(self, races) -> None:
        self._sim.retire_races(races)  # no physics: the cars stop where they are
        self._pending[np.asarray(races, np.intp)] = False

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
            monitor._count_episodes(started)
        cost = int((events.crashed & acting).sum()) if self._destroyed_cost else 0
        progress = float(sim.clean_laps[acting].max(initial=0))
        monitor._count_steps(int(racing.sum()), int(acting.sum()), cost, progress)
        return events
