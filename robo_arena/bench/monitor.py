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

Training ends when the task is solved or the budget (in agent-steps) is spent, or, with a
cost budget (``cost_budget``, in the task's cost units), once the run's cost can no longer come
out below it (reason ``"cost_budget"``: under the attempts rule
:meth:`~robo_arena.bench.attempts.AttemptLedger.cost_budget_spent`, under ``"v0"`` a cost that has reached
it); the record is then censored at a cost of at least the cost budget. The step
(or, for evaluations, the reset) that solves it or spends a budget raises
:class:`TrainingStopped` after it has been counted, and so does every later call on any of
the monitor's environments. The figures at the moment of success (``cost_at_success`` ...)
are frozen then.

A method cannot step an environment behind the monitor's back: every robo_arena environment
counts the resets and steps it accepts (:func:`robo_arena.sim.parallel_env.simulation_calls`),
and the monitor checks before each of its own calls, and in :meth:`LearningCostMonitor.summary`,
that no call happened in the process that it neither made itself nor made for an evaluation
(``env.unwrapped.step(...)``, an environment the method built itself). A run that did is
stopped with reason ``"bypassed"`` and can never count as solved.

A task whose ``extra`` names ``evaluations`` has a budget in the paper's units too: the reset
that would start more learner episodes than that stops the run (reason ``"budget"``), after
the cars of the race it ends are recorded. Its success ``"final_population"`` is judged once,
when training stops: solved when the last ``extra["population"]`` cars that ended a race hold
``target`` finishers (a GA's final generation, seed 000 Table 4's measure); a finisher during
training does not stop the run.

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

import collections
import dataclasses
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pettingzoo.utils import BaseParallelWrapper

from robo_arena.bench.attempts import AttemptLedger
from robo_arena.bench.tasks import COST_RULES, Task, check_budget, check_cost_budget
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


def _judged_at_the_end(infos: dict) -> float:
    return 0.0  # "final_population": judged once, when training stops, on the last cars raced


# success name -> function(infos) giving the progress measure compared with the task's target
SUCCESS_CRITERIA = {"clean_laps": _clean_laps, "finished": _finishers, "evaluation": _judged_by_evaluation,
                    "final_population": _judged_at_the_end}

# success name -> function(info, target): True when this one agent's episode is a success
# (the attempts rule's winner); a task judged by evaluation has no successful training episode
AGENT_SUCCEEDED = {
    "clean_laps": lambda info, target: info.get("clean_laps", 0) >= target,
    "finished": lambda info, target: bool(info.get("finished")),
    "evaluation": lambda info, target: False,
    "final_population": lambda info, target: bool(info.get("finished")),
}
RACE_SUCCESS = ("finished", "final_population")  # the success criteria whose runs keep a race record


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
    race: dict | None = None  # race tasks (RACE_SUCCESS): seed 000 Table 4's figures (RaceOutcomes)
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
    then time) with its time, distance left and damage.

    With ``population=N`` (a task's ``extra["population"]``) the same figures are also kept
    for the last N cars that ended, the final population of a GA that races its generations
    one after the other; :meth:`as_dict` then gives those as the record (Table 4 measures the
    final population) and the whole run's under ``"run"``.
    """

    def __init__(self, population: int | None = None):
        self.cars = 0
        self.finishers = 0
        self.best: tuple | None = None  # (distance_left_m, time_s, damage)
        self.population = population
        self.recent = collections.deque(maxlen=population) if population else None  # (entry, finished)

    def car_ended(self, info: dict, race_length: float, elapsed: float) -> None:
        self.cars += 1
        finished = bool(info.get("finished"))
        self.finishers += finished
        time_s = sum(info["lap_times"]) if finished else elapsed
        # from the start line (race_distance), so a car from the grid's back rows is not
        # credited with the metres it drove to reach the line
        entry = (max(0.0, race_length - float(info["race_distance"])), float(time_s), float(info["damage"]))
        if self.best is None or entry[:2] < self.best[:2]:
            self.best = entry
        if self.recent is not None:
            self.recent.append((entry, finished))

    def final_finishers(self) -> int:
        """Finishers among the last ``population`` cars that ended."""
        return sum(finished for _, finished in self.recent or ())

    @staticmethod
    def _figures(cars: int, finishers: int, best: tuple | None) -> dict:
        best = best or (None, None, None)
        return {"cars": cars, "finishers": finishers, "best_distance_left_m": best[0],
                "best_time_s": best[1] if finishers else None, "best_damage": best[2]}

    def as_dict(self) -> dict:
        run = self._figures(self.cars, self.finishers, self.best)
        if self.recent is None:
            return run
        entries = [entry for entry, _ in self.recent]
        best = min(entries, key=lambda entry: entry[:2]) if entries else None
        final = self._figures(len(entries), self.final_finishers(), best)
        left = final["best_distance_left_m"]
        return {**final, "population": self.population,
                "best_distance_left_km": None if left is None else left / 1000.0,
                "finishers_damage": sorted(entry[2] for entry, finished in self.recent if finished),
                "run": run}


class LearningCostMonitor:
    """Counts the learning cost of one training run on one task."""

    def __init__(self, task: Task, budget: int | None = None, curve_every: int = 2_000,
                 cost_budget: int | None = None):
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
        self.agent_succeeded = AGENT_SUCCEEDED[task.success]
        self.charges_attempts = task.cost_rule == "attempts"
        role = task.extra.get("role")
        self.learner_prefix = f"{role}_" if role else ""  # the learner's agents' names start with it
        self.cost_budget = None if cost_budget is None else check_cost_budget(cost_budget, task)
        self.ledger = AttemptLedger(self.cost_budget if self.charges_attempts else None)
        self._winner: int | None = None  # number of the episode that succeeded
        self._settled = False  # the attempts figure is final (training stopped)
        self.record = CostRecord(cost_rule=task.cost_rule)
        self._started = time.perf_counter()
        self._cpu_started = time.process_time()
        self._curve_every = curve_every
        self._next_sample = 0
        self._watchers: list = []
        self._controller_source = None
        self._controller_key = None
        self._evaluated = None
        self._calls_seen = simulation_calls()  # every env call up to here is accounted for
        self.env_choices: dict = {}  # the tunable arguments of the method's latest environment
        self.race_outcomes = RaceOutcomes(task.extra.get("population")) if task.success in RACE_SUCCESS else None
        # a budget in the paper's units: learner episodes (evaluations) the run may start
        self.evaluations = task.extra.get("evaluations")
        self._judged = False  # "final_population": the run's success has been judged
        evaluation = task.evaluation or {}
        self.test_seeds = range(0) if "test_seed" not in evaluation else range(
            evaluation["test_seed"], evaluation["test_seed"] + evaluation.get("test_epochs", evaluation["epochs"]))

    # ------------------------------------------------------------ for methods
    def make_env(self, **choices) -> "MonitoredEnv":
        """A monitored environment of the task (``choices``: the task's tunable arguments)."""
        self.check_running()
        env = MonitoredEnv(self.task.make_env(**choices), self)
        self.env_choices = dict(choices)  # evaluations play the environment the method chose
        return env

    def make_race_batch(self, n_races: int, **choices) -> "MonitoredRaceBatch":
        """``n_races`` races of the task's race_v0 (with ``choices``) side by side in one
        simulation, every reset and step counted by the monitor
        (:class:`~robo_arena.bench.race_batch.MonitoredRaceBatch`; race tasks judged during
        training only)."""
        from robo_arena.bench.race_batch import MonitoredRaceBatch

        self.check_running()
        if self.evaluations is not None:
            raise UserError(f"task {self.task.id} counts its budget in evaluations ({self.evaluations} car "
                            "episodes) and judges its final population; train it with make_env, one race at a time")
        batch = MonitoredRaceBatch(self, n_races, choices)
        self.env_choices = dict(choices)
        return batch

    def count_episodes(self, n: int) -> None:
        """``n`` episodes started (a reset, or the first steps of a batch's races)."""
        self.record.episodes += n
        if self.task.cost in PER_RESET_COSTS and not self.charges_attempts:
            self.record.cost += n

    def is_learner(self, agent: str) -> bool:
        """Whether ``agent`` is one of the learner's agents (its steps and episodes are charged)."""
        return agent.startswith(self.learner_prefix)

    def start_agent_episodes(self, n: int) -> range:
        """``n`` learner agent episodes start now, in slot order: their numbers."""
        self.record.agent_episodes += n
        return self.ledger.start(n)

    def end_agent_episodes(self, failed, winners=()) -> None:
        """The learner episodes numbered ``failed`` ended without success; ``winners``: the
        numbers of episodes that succeeded in this step (the lowest is the run's winner)."""
        if failed:
            self.ledger.fail(failed)
            self.record.attempts = self.ledger.failed
        if winners and self._winner is None:
            self._winner = min(winners)

    def register_controller(self, source, key=None) -> None:
        """For tasks judged by evaluation: ``source()`` returns the method's current controller,
        which the monitor evaluates every ``task.evaluation["every"]`` training episodes.
        A method that registers none can never be judged successful.

        ``key`` (optional, a zero-argument callable): a value, compared with ``==`` (bytes, say
        the genome's), that is equal at two evaluations only if ``source()`` gives controllers
        that act alike. The evaluation's epochs are fixed by the task, so while the key (and the
        method's environment choices) stay the same the score would be the same: the monitor
        records the previous evaluation's score again rather than replaying its epochs. The
        record is the one a run without ``key`` writes; only its CPU time is smaller."""
        if not callable(source):
            raise TypeError(f"register_controller takes a zero-argument callable, got {source!r}")
        if key is not None and not callable(key):
            raise TypeError(f"register_controller's key must be a zero-argument callable or None, got {key!r}")
        self._controller_source = source
        self._controller_key = key
        self._evaluated = None  # (key, environment choices, score) of the latest evaluation played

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

    # ------------------------------------------------------------ charging API
    # What the harness's monitored environments (MonitoredEnv here, MonitoredRaceBatch in
    # robo_arena.bench.race_batch) call to charge what they see: every call of the simulation
    # goes through counted_call, and what it did is charged with count_reset / count_episodes,
    # count_env_step / count_steps and the agent-episode pair of the attempts rule
    # (start_agent_episodes, end_agent_episodes). A method never calls these: it gets its
    # environments from make_env or make_race_batch, which charge for it.
    def check_running(self) -> None:
        """Raise :class:`TrainingStopped` once training has ended, and stop a run (reason
        ``"bypassed"``) when some simulation call happened that the monitor did not make."""
        if self.stopped:
            raise TrainingStopped(self.record.stop_reason)
        self._check_not_bypassed()

    def _check_not_bypassed(self) -> None:
        """Stop the run if an environment was reset or stepped since the monitor last looked."""
        if simulation_calls() != self._calls_seen and not self.record.bypassed:
            self.record.bypassed = True
            self.record.solved = False
            self.stop("bypassed")

    def _account_calls(self) -> None:
        """The calls made so far (by a monitored env or an evaluation) are the monitor's own."""
        self._calls_seen = simulation_calls()

    @contextmanager
    def counted_call(self):
        """Around one reset or step of a monitored simulation: :meth:`check_running` first, and
        afterwards (even if the call raised) the simulation calls it made are the monitor's own.
        What the call did is charged separately (:meth:`count_steps`, :meth:`count_episodes`)."""
        self.check_running()
        try:
            yield
        finally:
            self._account_calls()

    def check_seed(self, seed) -> None:
        """Refuse a training episode on one of the task's held-out test seeds."""
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and int(seed) in self.test_seeds:
            raise UserError(
                f"seed={seed!r} is one of task {self.task.id}'s held-out test seeds "
                f"({self.test_seeds.start} to {self.test_seeds.stop - 1}); a method never plays them: "
                "train on any other seed"
            )

    def count_reset(self) -> None:
        """A monitored environment is about to reset: a due evaluation runs first (it may stop
        training), then one episode is counted."""
        self.check_running()
        evaluation = self.task.evaluation
        record = self.record
        if evaluation and record.episodes and record.episodes % evaluation["every"] == 0:
            self._evaluate()  # before the next episode starts; may stop training
        self.count_episodes(1)

    def _evaluate(self) -> None:
        if self._controller_source is None:
            return
        from robo_arena.bench.evaluation import evaluator

        record, spec = self.record, self.task.evaluation
        # the evaluation episodes use the method's choices of the tunable arguments (its sensors,
        # its action type), everything else as the task fixes it
        task = dataclasses.replace(self.task, env_kwargs={**self.task.env_kwargs, **self.env_choices})
        controller = self._controller_source()
        key = None if self._controller_key is None else self._controller_key()
        if key is not None and self._evaluated is not None and self._evaluated[:2] == (key, self.env_choices):
            score = self._evaluated[2]  # the same controller on the same epochs: the same score
        else:
            try:
                score = float(evaluator(task)(task, controller, spec["epochs"], spec["seed"]))
            finally:
                self._account_calls()
            self._evaluated = None if key is None else (key, dict(self.env_choices), score)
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
            self.stop("test_failed")
        self._succeed()

    def _succeed(self) -> None:
        record = self.record
        if self.cost_budget is not None and self._cost_of_success() >= self.cost_budget:
            self.stop("cost_budget")  # a winner numbered at or above the budget: run one at a time, never reached
        record.solved = True
        self._settle_attempts()
        record.cost_at_success = record.cost
        record.env_steps_at_success = record.env_steps
        record.agent_steps_at_success = record.agent_steps
        record.wall_time_at_success = record.wall_time
        record.attempts_at_success = record.attempts
        record.cpu_time_at_success = record.cpu_time
        self.stop("solved")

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

    def count_env_step(self, actions, terminations: dict, infos: dict, new_collisions: int = 0) -> None:
        """Charge one step of a monitored environment from what it returned (``actions``: the
        agents that acted; ``new_collisions``: collision events its infos' counters gained)."""
        learner_steps = sum(1 for agent in actions if self.is_learner(agent))
        destroyed = _cars_destroyed(terminations, infos, new_collisions)
        self.count_steps(1, len(actions), self._count_cost(terminations, infos, new_collisions),
                          float(self._progress(infos)), learner_steps, destroyed)

    def count_steps(self, env_steps: int, agent_steps: int, cost: int, progress: float,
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
            self.stop("budget")
        elif self._cost_budget_spent():
            self.stop("cost_budget")

    def _cost_of_success(self) -> int:
        """The cost the run would be charged if it succeeded now."""
        return self.ledger.charged(self._winner) if self.charges_attempts else self.record.cost

    def _cost_budget_spent(self) -> bool:
        """Whether the run's cost can no longer come out below the cost budget (module docstring)."""
        if self.cost_budget is None or self.record.solved:
            return False
        if self.charges_attempts:
            return self.ledger.cost_budget_spent(self._winner, judged_by_evaluation=self.task.evaluation is not None)
        return self.record.cost >= self.cost_budget

    def evaluations_spent(self, n: int) -> bool:
        """Whether starting ``n`` more learner episodes would pass the task's evaluations."""
        return self.evaluations is not None and self.ledger.started + n > self.evaluations

    def _judge_final_population(self) -> None:
        """``"final_population"``: solved when the last ``population`` cars raced hold ``target``
        finishers; the run's figures at success are its final ones (the protocol spends its
        whole budget before it is judged)."""
        if self._judged or self.task.success != "final_population":
            return
        self._judged = True
        record = self.record
        record.best_progress = float(self.race_outcomes.final_finishers())
        if record.bypassed or record.best_progress < self.task.target:
            return
        record.solved = True
        self._settle_attempts()
        for name in ("cost", "env_steps", "agent_steps", "wall_time", "attempts", "cpu_time"):
            setattr(record, f"{name}_at_success", getattr(record, name))

    def stop(self, reason: str) -> None:
        """End training now, for ``reason`` (e.g. ``"budget"``): the run is judged and settled."""
        record = self.record
        self._judge_final_population()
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
        self._judge_final_population()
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
        monitor.check_running()
        if monitor.evaluations_spent(sum(map(monitor.is_learner, self.env.possible_agents))):
            self._abandon_race()  # the last race's cars still on track end here
            monitor.end_agent_episodes(self._numbers.values())
            self._numbers = {}
            monitor.stop("budget")
        monitor.count_reset()
        self._abandon_race()
        monitor.end_agent_episodes(self._numbers.values())  # reset before their end: failed
        self._numbers = {}
        with monitor.counted_call():
            result = self.env.reset(seed=seed, options=options)
        self._collisions = {}
        self._race_steps = 0
        learners = [agent for agent in self.env.agents if monitor.is_learner(agent)]
        self._numbers = dict(zip(learners, monitor.start_agent_episodes(len(learners))))
        return result

    def step(self, actions):
        with self._monitor.counted_call():
            observations, rewards, terminations, truncations, infos = self.env.step(actions)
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
        monitor.count_env_step(actions, terminations, infos, new_collisions)
        return observations, rewards, terminations, truncations, infos

    def _count_agent_episodes(self, terminations, truncations, infos) -> None:
        """The attempts rule: learner episodes that succeeded in this step, and those that ended
        without success."""
        monitor, target = self._monitor, self._monitor.task.target
        winners, failed = [], []
        for agent, number in list(self._numbers.items()):
            info = infos.get(agent, {})
            if monitor.agent_succeeded(info, target):
                winners.append(number)
            elif terminations.get(agent) or truncations.get(agent):
                failed.append(number)
            if terminations.get(agent) or truncations.get(agent):
                del self._numbers[agent]
        monitor.end_agent_episodes(failed, winners)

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
        return unwrapped.race_length, self._race_steps / unwrapped.config.control_hz

    @property
    def monitor_record(self) -> CostRecord:
        """Read-only view for progress displays (a copy)."""
        return CostRecord(**asdict(self._monitor.record))
