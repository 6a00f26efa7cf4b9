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

Validation and test seeds: the evaluation seeds (``evaluation["seed"]`` on) are validation
seeds, which judge success during training. Once a validation score reaches the target, the
same controller is played once on the task's held-out test seeds (``evaluation["test_seed"]``
on, ``test_epochs`` of them), which no method may ever reset a training environment with
(:class:`MonitoredEnv` raises :class:`~robo_arena.errors.UserError`); both scores are recorded.
A task with cost_rule ``"attempts"`` reports the test score as the run's ``score`` and is
solved only if it reaches the target too (else it stops with reason ``"test_failed"``); a
``"v0"`` task is solved by its validation score as it always was, and records the test score
beside it.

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

Every run records every axis, whatever its task charges: ``attempts`` (the attempts rule of
:mod:`robo_arena.bench.attempts`: failed learner episodes numbered below the one that
succeeded), ``cars_destroyed``, ``learner_agent_steps`` (agent-steps of the learner's agents
only: a task with ``extra["role"]`` learns the agents named ``{role}_*``, and a scripted
opponent's steps are not the learner's), ``env_steps``, ``wall_time`` and ``cpu_time``
(``time.process_time``). A task's ``cost_rule`` says which is its ``cost``: ``"v0"`` (every
task published so far) charges ``task.cost`` as it always did and counts every agent's steps
as ``agent_steps``; ``"attempts"`` charges ``attempts`` and counts the learner's agent-steps
as ``agent_steps`` (and its budget).

Watchers (:meth:`LearningCostMonitor.watch`) see the record as training goes: at each curve
sample, after each evaluation and when training stops (:mod:`robo_arena.bench.watchers`: a
progress bar and TensorBoard scalars). They only read it; what they do never changes a run.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pettingzoo.utils import BaseParallelWrapper

from robo_arena.bench.attempts import AttemptLedger
from robo_arena.bench.tasks import COST_RULES, Task, check_budget
from robo_arena.errors import UserError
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

# success name -> function(info, target): True when this one agent's episode is a success
# (the attempts rule's winner); a task judged by evaluation has no successful training episode
AGENT_SUCCEEDED = {
    "clean_laps": lambda info, target: info.get("clean_laps", 0) >= target,
    "finished": lambda info, target: bool(info.get("finished")),
    "evaluation": lambda info, target: False,
}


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
    # every axis, whatever the task charges (see the module docstring)
    cost_rule: str = "v0"
    attempts: int = 0  # while training: failed episodes so far; once stopped: the attempts rule's figure
    agent_episodes: int = 0  # learner agent episodes started (the attempts rule's numbering)
    cars_destroyed: int = 0
    learner_agent_steps: int = 0
    cpu_time: float = 0.0  # time.process_time of this process since the monitor was built
    attempts_at_success: int | None = None
    cpu_time_at_success: float | None = None
    validation_score: float | None = None  # tasks judged by evaluation: the score that reached the target
    test_score: float | None = None  # the same controller once on the held-out test seeds
    score: float | None = None  # the run's reported score: the test score (cost_rule "attempts") or best_progress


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
        if task.cost_rule not in COST_RULES:
            raise ValueError(f"task {task.id}: unknown cost_rule {task.cost_rule!r}; known: {list(COST_RULES)}")
        self.task = task
        self.budget = check_budget(task.budget if budget is None else budget)
        self._count_cost = COST_COUNTERS[task.cost]
        self._progress = SUCCESS_CRITERIA[task.success]
        self._agent_succeeded = AGENT_SUCCEEDED[task.success]
        self.charges_attempts = task.cost_rule == "attempts"
        role = task.extra.get("role")
        self.learner_prefix = f"{role}_" if role else ""  # the learner's agents' names start with it
        self.ledger = AttemptLedger()
        self._winner: int | None = None  # number of the episode that succeeded
        self._settled = False  # the attempts figure is final (training stopped)
        self.record = CostRecord(cost_rule=task.cost_rule)
        self._started = time.perf_counter()
        self._cpu_started = time.process_time()
        self._curve_every = curve_every
        self._next_sample = 0
        self._watchers: list = []
        self._controller_source = None
        self._calls_seen = simulation_calls()  # every env call up to here is accounted for
        self.env_choices: dict = {}  # the tunable arguments of the method's latest environment
        self.race_outcomes = RaceOutcomes() if task.success == "finished" else None
        evaluation = task.evaluation or {}
        self.test_seeds = range(0) if "test_seed" not in evaluation else range(
            evaluation["test_seed"], evaluation["test_seed"] + evaluation.get("test_epochs", evaluation["epochs"]))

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
        if self.task.cost in PER_RESET_COSTS and not self.charges_attempts:
            self.record.cost += n

    def is_learner(self, agent: str) -> bool:
        """Whether ``agent`` is one of the learner's agents (its steps and episodes are charged)."""
        return agent.startswith(self.learner_prefix)

    def _start_agent_episodes(self, n: int) -> range:
        """``n`` learner agent episodes start now, in slot order: their numbers."""
        self.record.agent_episodes += n
        return self.ledger.start(n)

    def _end_agent_episodes(self, failed: int, winners=()) -> None:
        """``failed`` learner episodes ended without success; ``winners``: the numbers of
        episodes that succeeded in this step (the lowest is the run's winner)."""
        if failed:
            self.ledger.fail(failed)
            self.record.attempts = self.ledger.failed
        if winners and self._winner is None:
            self._winner = min(winners)

    def register_controller(self, source) -> None:
        """For tasks judged by evaluation: ``source()`` returns the method's current controller,
        which the monitor evaluates every ``task.evaluation["every"]`` training episodes.
        A method that registers none can never be judged successful."""
        if not callable(source):
            raise TypeError(f"register_controller takes a zero-argument callable, got {source!r}")
        self._controller_source = source

    def watch(self, watcher) -> None:
        """Call ``watcher(record)`` (the :class:`CostRecord`, to read only) at each curve sample,
        after each evaluation and once when training stops."""
        if not callable(watcher):
            raise TypeError(f"watch takes a callable of the record, got {watcher!r}")
        self._watchers.append(watcher)

    def _notify(self) -> None:
        for watcher in self._watchers:
            watcher(self.record)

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

    def check_seed(self, seed) -> None:
        """Refuse a training episode on one of the task's held-out test seeds."""
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and int(seed) in self.test_seeds:
            raise UserError(
                f"seed={seed!r} is one of task {self.task.id}'s held-out test seeds "
                f"({self.test_seeds.start} to {self.test_seeds.stop - 1}); a method never plays them: "
                "train on any other seed"
            )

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
        controller = self._controller_source()
        try:
            score = float(evaluator(task)(task, controller, spec["epochs"], spec["seed"]))
        finally:
            self._account_calls()
        record.evaluations.append((record.episodes, record.agent_steps, record.cost, score))
        record.best_progress = max(record.best_progress, score)
        record.wall_time = time.perf_counter() - self._started
        self._notify()
        if score < self.task.target:
            return
        record.validation_score = score
        if self.test_seeds:
            try:  # once, on the held-out test seeds
                record.test_score = float(evaluator(task)(task, controller, len(self.test_seeds), self.test_seeds.start))
            finally:
                self._account_calls()
        if self.charges_attempts and (record.test_score is None or record.test_score < self.task.target):
            self._stop("test_failed")
        self._succeed()

    def _succeed(self) -> None:
        record = self.record
        record.solved = True
        self._settle_attempts()
        record.cost_at_success = record.cost
        record.env_steps_at_success = record.env_steps
        record.agent_steps_at_success = record.agent_steps
        record.wall_time_at_success = record.wall_time
        record.attempts_at_success = record.attempts
        record.cpu_time_at_success = record.cpu_time
        self._stop("solved")

    def _settle_attempts(self) -> None:
        """The attempts rule's figure, now that training stops (every episode still running is
        truncated by the stop)."""
        record = self.record
        self._settled = True
        record.attempts = self.ledger.charged(self._winner if record.solved else None)
        record.cpu_time = time.process_time() - self._cpu_started
        if self.charges_attempts:
            record.cost = record.attempts
            record.score = record.test_score if self.task.evaluation else record.best_progress
        else:
            record.score = record.best_progress

    def _on_step(self, actions, terminations: dict, infos: dict, new_collisions: int = 0) -> None:
        learner_steps = sum(1 for agent in actions if self.is_learner(agent))
        destroyed = _cars_destroyed(terminations, infos, new_collisions)
        self._count_steps(1, len(actions), self._count_cost(terminations, infos, new_collisions),
                          float(self._progress(infos)), learner_steps, destroyed)

    def _count_steps(self, env_steps: int, agent_steps: int, cost: int, progress: float,
                     learner_agent_steps: int, cars_destroyed: int) -> None:
        """Charge ``env_steps`` environment steps (one control step of one race each) holding
        ``agent_steps`` agent-steps (``learner_agent_steps`` of them the learner's), ``cost``
        (the task's v0 cost counter) and ``cars_destroyed``; ``progress`` is the success measure
        seen. Raises TrainingStopped (after counting) on success or when the budget is spent."""
        record = self.record
        record.env_steps += env_steps
        record.learner_agent_steps += learner_agent_steps
        record.agent_steps += learner_agent_steps if self.charges_attempts else agent_steps
        record.cars_destroyed += cars_destroyed
        record.cost = record.attempts if self.charges_attempts else record.cost + cost
        record.best_progress = max(record.best_progress, progress)
        record.wall_time = time.perf_counter() - self._started
        if record.agent_steps >= self._next_sample:
            record.curve.append((record.agent_steps, record.cost, record.best_progress))
            self._next_sample = record.agent_steps + self._curve_every
            self._notify()
        if self.task.evaluation is None and record.best_progress >= self.task.target:
            self._succeed()
        elif record.agent_steps >= self.budget:
            self._stop("budget")

    def _stop(self, reason: str) -> None:
        record = self.record
        if not record.solved:
            self._settle_attempts()
        record.stop_reason = reason
        record.curve.append((record.agent_steps, record.cost, record.best_progress))
        self._notify()
        raise TrainingStopped(reason)

    def summary(self) -> dict:
        """The record as a JSON-able dict (``wall_time`` refreshed)."""
        if simulation_calls() != self._calls_seen:  # a bypass after the monitor's last call
            self.record.bypassed = True
            self.record.solved = False
            self.record.stop_reason = "bypassed"
        if not self.stopped:
            self.record.wall_time = time.perf_counter() - self._started
        if not self._settled:  # the method returned by itself: its running episodes end here
            self._settle_attempts()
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
        self._numbers: dict = {}  # learner agent -> number of its running episode (attempts rule)

    def reset(self, seed=None, options=None):
        monitor = self._monitor
        monitor.check_seed(seed)
        monitor._on_reset()
        self._abandon_race()
        monitor._end_agent_episodes(len(self._numbers))  # reset before their end: failed
        self._numbers = {}
        try:
            result = self.env.reset(seed=seed, options=options)
        finally:
            monitor._account_calls()
        self._collisions = {}
        self._race_steps = 0
        learners = [agent for agent in self.env.agents if monitor.is_learner(agent)]
        self._numbers = dict(zip(learners, monitor._start_agent_episodes(len(learners))))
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
        monitor = self._monitor
        outcomes = monitor.race_outcomes
        if outcomes is not None:
            self._record_race_ends(outcomes, terminations, truncations, infos)
        self._count_agent_episodes(terminations, truncations, infos)
        monitor._on_step(actions, terminations, infos, new_collisions)
        return observations, rewards, terminations, truncations, infos

    def _count_agent_episodes(self, terminations, truncations, infos) -> None:
        """The attempts rule: learner episodes that succeeded in this step, and those that ended
        without success."""
        monitor, target = self._monitor, self._monitor.task.target
        winners, failed = [], 0
        for agent, number in list(self._numbers.items()):
            info = infos.get(agent, {})
            if monitor._agent_succeeded(info, target):
                winners.append(number)
            elif terminations.get(agent) or truncations.get(agent):
                failed += 1
            if terminations.get(agent) or truncations.get(agent):
                del self._numbers[agent]
        monitor._end_agent_episodes(failed, winners)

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
