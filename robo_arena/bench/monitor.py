"""The learning-cost monitor: the harness's own count of what training cost.

A method gets its environments only from :meth:`LearningCostMonitor.make_env`. Every step
of every such environment passes through :class:`MonitoredEnv`, which counts, from what the
environment itself returns (terminations and infos), the task's cost (e.g. cars destroyed),
environment steps, agent-steps and episodes, and checks the task's success criterion. What
the method says about itself is never read, so a method that under-reports is still charged.

Race tasks can also be trained on many races in one simulation
(:meth:`LearningCostMonitor.make_race_batch`,
:class:`~robo_arena.bench.race_batch.MonitoredRaceBatch`): the monitor then counts every race's
steps, agent-steps, crashes and laps from the simulation's own arrays, with the same figures
a :class:`MonitoredEnv` per race would give.

Success is judged either during training from what the environment reports (e.g. a car's
clean laps) or, for tasks with an ``evaluation``, by evaluating the method's current
controller (offered through :meth:`LearningCostMonitor.register_controller`) every N
training episodes on fixed evaluation episodes in environments of the harness's own, which
are reported but not charged.

Training ends when the task is solved or the budget (in agent-steps) is spent: the step
(or, for evaluations, the reset) that solves it or spends the budget raises
:class:`TrainingStopped` after it has been counted, and so does every later call on any of
the monitor's environments. The figures at the moment of success (``cost_at_success`` ...)
are frozen then.

A method cannot step an environment behind the monitor's back: every robo_arena environment
counts the resets and steps it accepts (:func:`robo_arena.sim.parallel_env.simulation_calls`),
and the monitor checks before each of its own calls, and in :meth:`LearningCostMonitor.summary`,
that no call happened in the process that it neither made itself nor made for an evaluation
(``env.unwrapped.step(...)``, an environment the method built itself). A run that did is
stopped with reason ``"bypassed"`` and can never count as solved.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

from pettingzoo.utils import BaseParallelWrapper

from robo_arena.bench.tasks import Task, check_budget
from robo_arena.sim.parallel_env import simulation_calls

if TYPE_CHECKING:
    from robo_arena.bench.race_batch import MonitoredRaceBatch


class TrainingStopped(Exception):
    """Raised by a monitored environment when training must end (``reason``: solved/budget)."""

    def __init__(self, reason: str):
        super().__init__(f"training stopped: {reason}")
        self.reason = reason


def _cars_destroyed(terminations: dict, infos: dict, new_collisions: int) -> int:
    return sum(1 for agent, ended in terminations.items() if ended and infos.get(agent, {}).get("crashed"))


def _per_reset(terminations: dict, infos: dict, new_collisions: int) -> int:
    return 0  # counted at reset


def _collisions(terminations: dict, infos: dict, new_collisions: int) -> int:
    return new_collisions  # and one per episode, counted at reset


# cost name -> function(terminations, infos, new_collisions) giving the cost of one step
# (``new_collisions``: collision events the agents' ``info["collisions"]`` counters gained in
# the step); the costs in PER_RESET_COSTS also charge one at every reset of a monitored env.
COST_COUNTERS = {
    "cars_destroyed": _cars_destroyed,
    "episodes": _per_reset,
    "epochs": _per_reset,  # seed 004's word for an episode
    "collisions_and_episodes": _collisions,
}
PER_RESET_COSTS = ("episodes", "epochs", "collisions_and_episodes")


def _clean_laps(infos: dict) -> float:
    return max((info.get("clean_laps", 0) for info in infos.values()), default=0)


def _finishers(infos: dict) -> float:
    return sum(1 for info in infos.values() if info.get("finished"))


def _judged_by_evaluation(infos: dict) -> float:
    return 0.0  # progress comes from the evaluations, not from training steps


# success name -> function(infos) giving the progress measure compared with the task's target
SUCCESS_CRITERIA = {"clean_laps": _clean_laps, "finished": _finishers, "evaluation": _judged_by_evaluation}


@dataclass
class CostRecord:
    """The monitor's figures (plain data, JSON-able)."""

    cost: int = 0
    env_steps: int = 0
    agent_steps: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    best_progress: float = 0.0  # best value of the success measure seen (e.g. clean laps)
    solved: bool = False
    stop_reason: str | None = None
    cost_at_success: int | None = None
    env_steps_at_success: int | None = None
    agent_steps_at_success: int | None = None
    wall_time_at_success: float | None = None
    curve: list = field(default_factory=list)  # (agent_steps, cost, best_progress) samples
    evaluations: list = field(default_factory=list)  # (episodes, agent_steps, cost, score), not charged
    race: dict | None = None  # race tasks with success "finished": seed 000 Table 4's figures (RaceOutcomes)
    bypassed: bool = False  # some environment was reset or stepped behind the monitor's back


class RaceOutcomes:
    """Seed 000 Table 4's figures over every car that ended a race during training: how many
    finished, and the best car by the seed's lexicographic order (distance left to the finish,
    then time) with its time, distance left and damage."""

    def __init__(self):
        self.cars = 0
        self.finishers = 0
        self.best: tuple | None = None  # (distance_left_m, time_s, damage)

    def car_ended(self, info: dict, race_length: float, elapsed: float) -> None:
        self.cars += 1
        self.finishers += bool(info.get("finished"))
        time_s = sum(info["lap_times"]) if info.get("finished") else elapsed
        # from the start line (race_distance), so a car from the grid's back rows is not
        # credited with the metres it drove to reach the line
        entry = (max(0.0, race_length - float(info["race_distance"])), float(time_s), float(info["damage"]))
        if self.best is None or entry[:2] < self.best[:2]:
            self.best = entry

    def as_dict(self) -> dict:
        best = self.best or (None, None, None)
        return {"cars": self.cars, "finishers": self.finishers, "best_distance_left_m": best[0],
                "best_time_s": best[1] if self.finishers else None, "best_damage": best[2]}


class LearningCostMonitor:
    """Counts the learning cost of one training run on one task."""

    def __init__(self, task: Task, budget: int | None = None, curve_every: int = 2_000):
        if task.cost not in COST_COUNTERS:
            raise ValueError(f"task {task.id}: unknown cost {task.cost!r}; known: {sorted(COST_COUNTERS)}")
        if task.success not in SUCCESS_CRITERIA:
            raise ValueError(f"task {task.id}: unknown success {task.success!r}; known: {sorted(SUCCESS_CRITERIA)}")
        self.task = task
        self.budget = check_budget(task.budget if budget is None else budget)
        self._count_cost = COST_COUNTERS[task.cost]
        self._progress = SUCCESS_CRITERIA[task.success]
        self.record = CostRecord()
        self._started = time.perf_counter()
        self._curve_every = curve_every
        self._next_sample = 0
        self._controller_source = None
        self._calls_seen = simulation_calls()  # every env call up to here is accounted for
        self.env_choices: dict = {}  # the tunable arguments of the method's latest environment
        self.race_outcomes = RaceOutcomes() if task.success == "finished" else None

    # ------------------------------------------------------------ for methods
    def make_env(self, **choices) -> "MonitoredEnv":
        """A monitored environment of the task (``choices``: the task's tunable arguments)."""
        self._check_running()
        env = MonitoredEnv(self.task.make_env(**choices), self)
        self.env_choices = dict(choices)  # evaluations play the environment the method chose
        return env

    def make_race_batch(self, n_races: int, **choices) -> "MonitoredRaceBatch":
        """``n_races`` races of the task's race_v0 (with ``choices``) side by side in one
        simulation, every reset and step counted by the monitor
        (:class:`~robo_arena.bench.race_batch.MonitoredRaceBatch`; race tasks judged during
        training only)."""
        from robo_arena.bench.race_batch import MonitoredRaceBatch

        self._check_running()
        batch = MonitoredRaceBatch(self, n_races, choices)
        self.env_choices = dict(choices)
        return batch

    def _count_episodes(self, n: int) -> None:
        """``n`` episodes started (a reset, or the first steps of a batch's races)."""
        self.record.episodes += n
        if self.task.cost in PER_RESET_COSTS:
            self.record.cost += n

    def register_controller(self, source) -> None:
        """For tasks judged by evaluation: ``source()`` returns the method's current controller,
        which the monitor evaluates every ``task.evaluation["every"]`` training episodes.
        A method that registers none can never be judged successful."""
        if not callable(source):
            raise TypeError(f"register_controller takes a zero-argument callable, got {source!r}")
        self._controller_source = source

    @property
    def stopped(self) -> bool:
        return self.record.stop_reason is not None

    # ------------------------------------------------------------ book-keeping
    def _check_running(self) -> None:
        if self.stopped:
            raise TrainingStopped(self.record.stop_reason)
        self._check_not_bypassed()

    def _check_not_bypassed(self) -> None:
        """Stop the run if an environment was reset or stepped since the monitor last looked."""
        if simulation_calls() != self._calls_seen and not self.record.bypassed:
            self.record.bypassed = True
            self.record.solved = False
            self._stop("bypassed")

    def _account_calls(self) -> None:
        """The calls made so far (by a monitored env or an evaluation) are the monitor's own."""
        self._calls_seen = simulation_calls()

    def _on_reset(self) -> None:
        self._check_running()
        evaluation = self.task.evaluation
        record = self.record
        if evaluation and record.episodes and record.episodes % evaluation["every"] == 0:
            self._evaluate()  # before the next episode starts; may stop training
        self._count_episodes(1)

    def _evaluate(self) -> None:
        if self._controller_source is None:
            return
        from robo_arena.bench.evaluation import evaluator

        record, spec = self.record, self.task.evaluation
        # the evaluation episodes use the method's choices of the tunable arguments (its sensors,
        # its action type), everything else as the task fixes it
        task = dataclasses.replace(self.task, env_kwargs={**self.task.env_kwargs, **self.env_choices})
        try:
            score = float(evaluator(task)(task, self._controller_source(), spec["epochs"], spec["seed"]))
        finally:
            self._account_calls()
        record.evaluations.append((record.episodes, record.agent_steps, record.cost, score))
        record.best_progress = max(record.best_progress, score)
        record.wall_time = time.perf_counter() - self._started
        if score >= self.task.target:
            self._succeed()

    def _succeed(self) -> None:
        record = self.record
        record.solved = True
        record.cost_at_success = record.cost
        record.env_steps_at_success = record.env_steps
        record.agent_steps_at_success = record.agent_steps
        record.wall_time_at_success = record.wall_time
        self._stop("solved")

    def _on_step(self, n_actions: int, terminations: dict, infos: dict, new_collisions: int = 0) -> None:
        self._count_steps(1, n_actions, self._count_cost(terminations, infos, new_collisions),
                          float(self._progress(infos)))

    def _count_steps(self, env_steps: int, agent_steps: int, cost: int, progress: float) -> None:
        """Charge ``env_steps`` environment steps (one control step of one race each) holding
        ``agent_steps`` agent-steps and ``cost``; ``progress`` is the success measure seen.
        Raises TrainingStopped (after counting) on success or when the budget is spent."""
        record = self.record
        record.env_steps += env_steps
        record.agent_steps += agent_steps
        record.cost += cost
        record.best_progress = max(record.best_progress, progress)
        record.wall_time = time.perf_counter() - self._started
        if record.agent_steps >= self._next_sample:
            record.curve.append((record.agent_steps, record.cost, record.best_progress))
            self._next_sample = record.agent_steps + self._curve_every
        if self.task.evaluation is None and record.best_progress >= self.task.target:
            self._succeed()
        elif record.agent_steps >= self.budget:
            self._stop("budget")

    def _stop(self, reason: str) -> None:
        record = self.record
        record.stop_reason = reason
        record.curve.append((record.agent_steps, record.cost, record.best_progress))
        raise TrainingStopped(reason)

    def summary(self) -> dict:
        """The record as a JSON-able dict (``wall_time`` refreshed)."""
        if simulation_calls() != self._calls_seen:  # a bypass after the monitor's last call
            self.record.bypassed = True
            self.record.solved = False
            self.record.stop_reason = "bypassed"
        if not self.stopped:
            self.record.wall_time = time.perf_counter() - self._started
        if self.race_outcomes is not None:
            self.record.race = self.race_outcomes.as_dict()
        return asdict(self.record)


class MonitoredEnv(BaseParallelWrapper):
    """A task environment whose every reset and step the monitor counts."""

    def __init__(self, env, monitor: LearningCostMonitor):
        super().__init__(env)
        self._monitor = monitor
        self._collisions: dict = {}  # agent -> info["collisions"] seen last in this episode
        self._race_steps = 0
        self._racing: dict = {}  # agent -> last info, cars still racing (race tasks)

    def reset(self, seed=None, options=None):
        self._monitor._on_reset()
        self._abandon_race()
        try:
            result = self.env.reset(seed=seed, options=options)
        finally:
            self._monitor._account_calls()
        self._collisions = {}
        self._race_steps = 0
        return result

    def step(self, actions):
        self._monitor._check_running()
        try:
            observations, rewards, terminations, truncations, infos = self.env.step(actions)
        finally:
            self._monitor._account_calls()
        new_collisions = 0
        for agent, info in infos.items():
            if "collisions" in info:
                count = int(info["collisions"])
                new_collisions += max(0, count - self._collisions.get(agent, 0))
                self._collisions[agent] = count
        outcomes = self._monitor.race_outcomes
        if outcomes is not None:
            self._record_race_ends(outcomes, terminations, truncations, infos)
        self._monitor._on_step(len(actions), terminations, infos, new_collisions)
        return observations, rewards, terminations, truncations, infos

    def _record_race_ends(self, outcomes: RaceOutcomes, terminations, truncations, infos) -> None:
        self._race_steps += 1
        for agent, info in infos.items():
            if terminations.get(agent) or truncations.get(agent):
                self._racing.pop(agent, None)
                outcomes.car_ended(info, *self._race_figures())
            else:
                self._racing[agent] = info

    def _abandon_race(self) -> None:
        """A race reset before its end (e.g. a method's stall rule): its cars did not finish."""
        outcomes = self._monitor.race_outcomes
        if outcomes is not None and self._racing:
            for info in self._racing.values():
                outcomes.car_ended(info, *self._race_figures())
        self._racing = {}

    def _race_figures(self) -> tuple[float, float]:
        """(race length in metres, seconds raced so far)"""
        unwrapped = self.env.unwrapped
        return unwrapped.config.max_laps * unwrapped.sim.track.length, self._race_steps / unwrapped.config.control_hz

    @property
    def monitor_record(self) -> CostRecord:
        """Read-only view for progress displays (a copy)."""
        return CostRecord(**asdict(self._monitor.record))
