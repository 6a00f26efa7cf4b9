"""Versioned, citable task definitions: environment + configuration + success + cost + budget.

A task id carries its version (``race-clean-laps-v0``): change the environment
configuration, the success criterion, the cost counter or the default budget and the
version must be bumped, so that published numbers stay comparable.

Each task says which environment arguments a method may choose itself (``tunable``, e.g.
how many cars it runs at once) and fixes all the others.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from robo_arena.errors import UserError


@dataclass(frozen=True)
class Task:
    """One benchmark task.

    * ``env_module`` / ``env_kwargs``: the environment every training episode uses
      (``importlib.import_module(env_module).parallel_env(**env_kwargs, **choices)``).
    * ``tunable``: environment arguments a method may set, with the allowed values.
    * ``cost``: what the monitor counts as learning cost (a key of
      :data:`robo_arena.bench.monitor.COST_COUNTERS`).
    * ``success``: the success criterion (a key of
      :data:`robo_arena.bench.monitor.SUCCESS_CRITERIA`) and ``target`` its threshold.
    * ``budget``: the default training budget in agent-steps (environment steps summed over
      agents); training stops when it is spent or on success.
    * ``cost_rule``: ``"v0"`` (every task published so far): ``cost`` is charged as the task
      defines it, and every agent's steps count as agent-steps; ``"attempts"``: the cost is
      the attempts rule (:mod:`robo_arena.bench.attempts`, ``docs/tasks/cost.md``) and only the
      learner's agent-steps count. Every run records both figures either way.
    """

    id: str
    description: str
    source: str
    env_module: str
    env_kwargs: Mapping[str, Any]
    tunable: Mapping[str, tuple]
    cost: str
    success: str
    target: float
    budget: int
    doc: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)
    evaluation: Mapping[str, Any] | None = None
    """For success judged by evaluation: ``every`` (training episodes between evaluations),
    ``epochs`` (evaluation episodes), ``seed`` (first evaluation seed: the validation seeds
    that judge success during training), ``test_seed`` (first of the held-out test seeds,
    ``test_epochs`` of them, default ``epochs``: played once, by the controller that reached the
    target on the validation seeds; no training episode may use them) and ``function``
    (``"module:function"`` taking ``(task, controller, epochs, seed)`` and returning the score
    compared with ``target``). Evaluation episodes are not charged."""
    cost_rule: str = "v0"

    @property
    def env_name(self) -> str:
        """The environment's name as the environment declares it (``raw_env.metadata["name"]``
        of ``env_module``, e.g. ``"race_v0"``): what code that depends on the environment keys on."""
        return importlib.import_module(self.env_module).raw_env.metadata["name"]

    @property
    def batched(self) -> bool:
        """Whether the environment offers many episodes side by side (``batch_env`` in its
        module, as race_v0's :func:`~robo_arena.race_v0.batch_env`): see :meth:`make_batch`."""
        return hasattr(importlib.import_module(self.env_module), "batch_env")

    def make_batch(self, n_races: int, **choices):
        """``n_races`` episodes of the task's environment side by side (the module's
        ``batch_env``), with a method's choices validated as for :meth:`make_env`."""
        module = importlib.import_module(self.env_module)
        if not hasattr(module, "batch_env"):
            raise ValueError(f"task {self.id}: {self.env_module} has no batch_env (no batched episodes)")
        self._check_choices(choices)
        return module.batch_env(n_races, **{**self.env_kwargs, **choices})

    def make_env(self, **choices):
        """The task's environment with a method's (validated) choices of tunable arguments
        (naming a fixed argument with the task's own value is allowed)."""
        self._check_choices(choices)
        module = importlib.import_module(self.env_module)
        return module.parallel_env(**{**self.env_kwargs, **choices})

    def _check_choices(self, choices: dict) -> None:
        for name, value in choices.items():
            if name in self.env_kwargs and name not in self.tunable and value == self.env_kwargs[name]:
                continue
            if name not in self.tunable:
                fixed = ", ".join(sorted(self.env_kwargs))
                raise ValueError(
                    f"task {self.id}: argument {name!r} is not tunable; tunable: "
                    f"{', '.join(sorted(self.tunable)) or 'none'} (fixed by the task: {fixed})"
                )
            if value not in self.tunable[name]:
                raise ValueError(
                    f"task {self.id}: {name}={value!r} is not allowed; allowed: {list(self.tunable[name])}"
                )


COST_RULES = ("v0", "attempts")


def _frozen(mapping: dict) -> Mapping:
    return MappingProxyType(dict(mapping))


RACE_CLEAN_LAPS_V0 = Task(
    id="race-clean-laps-v0",
    description=(
        "Drive 100 laps of `circuit` without touching a wall, during training; every car "
        "destroyed while learning is charged."
    ),
    source="seed 003 (KTH thesis: GA vs RL for autonomous driving), §3.1 and §4",
    env_module="robo_arena.race_v0",
    env_kwargs=_frozen(
        dict(
            track="circuit",
            crash="destroy",
            car_collisions=False,  # ghost cars: how many run at once is the method's choice
            sensors="lasers7",
            max_laps=100,
            max_steps=100 * 1200,  # 100 laps at a very slow 60 s per lap
        )
    ),
    tunable=_frozen(
        dict(
            n_cars=tuple(range(1, 17)),
            sensors=("lasers7", "torcs"),
            action_type=("continuous", "discrete"),
            reward=("progress", "kth"),
            gearbox=("automatic", "manual"),
        )
    ),
    cost="cars_destroyed",
    success="clean_laps",
    target=100,
    budget=20_000_000,
    doc="docs/tasks/race-clean-laps-v0.md",
    extra=_frozen(dict(reference="seed 003: RL mean 3763 cars (10 runs), GA 3005 (10 cars/gen), 10851 (5 cars/gen)")),
)

RACE_CARS_PER_RACE_V0 = Task(
    id="race-cars-per-race-v0",
    description=(
        "Finish one lap of `oval` among k cars that collide and take damage (seed 000 Table 4); "
        "every race run while learning is charged; the run records finishers, and the best car's "
        "time, distance left and damage."
    ),
    source="seed 000 (simultaneous evolution of neuro-controllers for multiple car-like robots), §5 Table 4",
    env_module="robo_arena.race_v0",
    env_kwargs=_frozen(
        dict(
            track="oval",  # seed 000's A-Speedway: a 1.9 km oval
            crash="damage",
            car_collisions=True,  # the k cars of a race are obstacles to each other
            sensors="torcs",
            max_laps=1,
            max_steps=3600,  # 180 s at 20 Hz: the race's time limit (the BBR needs 66 s)
        )
    ),
    tunable=_frozen(
        dict(
            n_cars=(1, 2, 4, 8, 16),
            action_type=("continuous", "discrete"),
            gearbox=("manual", "automatic"),
            reward=("progress", "kth"),
        )
    ),
    cost="episodes",
    success="finished",
    target=1,
    budget=10_000_000,
    doc="docs/tasks/race-cars-per-race-v0.md",
    extra=_frozen(
        dict(reference="seed 000 Table 4 (TORCS): 1, 2, 4 cars per race finish (8, 10, 4 solutions); 8 and 16 do not")
    ),
)

HUNT_V0 = Task(
    id="hunt-v0",
    description=(
        "Learn a predator that catches the BBR prey in >= 80 % of 40 evaluation epochs in the "
        "obstacle arena; every training epoch is charged."
    ),
    source="seed 004 (hunting in an environment containing obstacles), §4-5",
    env_module="robo_arena.predator_prey_v0",
    env_kwargs=_frozen(dict(arena="obstacles", n_predators=1, n_prey=1, max_cycles=200)),
    tunable=_frozen(
        dict(
            reward=("fitness", "avoidance", "shaped"),
            shaping_scale=(0.5, 1.0, 2.0, 5.0),
            light_sensors=(False, True),
        )
    ),
    cost="epochs",
    success="evaluation",
    target=0.8,
    budget=4_000_000,
    doc="docs/tasks/hunt-v0.md",
    evaluation=_frozen(dict(every=20, epochs=40, seed=10_000, test_seed=110_000,
                            function="robo_arena.bench.evaluation:hunt_capture_rate")),
    extra=_frozen(dict(role="predator", reference="BBR predator vs BBR prey: capture rate 0.75 on the evaluation epochs")),
)

EVADE_V0 = Task(
    id="evade-v0",
    description=(
        "hunt-v0's mirror: learn a prey that escapes the BBR predator in >= 80 % of 40 evaluation "
        "epochs in the obstacle arena; every training epoch is charged."
    ),
    source="seed 004 (hunting in an environment containing obstacles), §4-5",
    env_module="robo_arena.predator_prey_v0",
    env_kwargs=HUNT_V0.env_kwargs,
    tunable=HUNT_V0.tunable,
    cost="epochs",
    success="evaluation",
    target=0.8,
    budget=4_000_000,
    doc="docs/tasks/evade-v0.md",
    evaluation=_frozen(dict(every=20, epochs=40, seed=10_000, test_seed=110_000,
                            function="robo_arena.bench.evaluation:evade_escape_rate")),
    extra=_frozen(dict(role="prey", reference="BBR prey vs BBR predator: escape rate 0.25 on the evaluation epochs")),
)

ROVER_ROUTE_V0 = Task(
    id="rover-route-v0",
    description=(
        "Reach the reward zone by the route the beacon names (A lit, B unlit), in both beacon "
        "states, 5 of 5 evaluation episodes each, without a collision; every training episode "
        "and every collision is charged."
    ),
    source="seed 002 (Mars rover: behaviour-based vs evolutionary e-puck), §II-III",
    env_module="robo_arena.rover_v0",
    env_kwargs=_frozen(dict(n_rovers=1, boxes="default", max_seconds=60.0)),
    # control_step 0.3: seed 002's "Action Duration 300 ms" (Table II), for ga-seed002-paper
    tunable=_frozen(dict(sensors=("all8", "front6"), reward=("fitness", "progress"), control_step=(0.064, 0.3))),
    cost="collisions_and_episodes",
    success="evaluation",
    target=1.0,
    budget=15_000_000,  # seed 002's GA: 80 genomes x 100 generations x 2 beacon states x <= 940 steps
    doc="docs/tasks/rover-route-v0.md",
    evaluation=_frozen(
        dict(every=160, epochs=10, seed=30_000, test_seed=130_000,
             function="robo_arena.bench.evaluation:rover_route_success")
    ),
    extra=_frozen(dict(reference="seed 002 (Webots): the BBR took 3:12 (lit) and 3:27 (unlit) to the goal")),
)

PHOTOTAXIS_V0 = Task(
    id="phototaxis-v0",
    description=(
        "Reach the light in >= 90 % of 20 new random layouts (10 obstacles, 200 steps); every "
        "training episode is charged."
    ),
    source="seed 001 (evolutionary reactive behaviours for mobile robot navigation), §2-3",
    env_module="robo_arena.phototaxis_v0",
    env_kwargs=_frozen(dict(n_robots=1, n_obstacles=10, max_steps=200)),
    tunable=_frozen(dict(action_type=("angle", "wheels"), reward=("fitness", "progress"))),
    cost="episodes",
    success="evaluation",
    target=0.9,
    budget=1_200_000,  # seed 001's GA: 30 genotypes x 200 generations x 200 steps
    doc="docs/tasks/phototaxis-v0.md",
    evaluation=_frozen(
        dict(every=30, epochs=20, seed=20_000, test_seed=120_000,
             function="robo_arena.bench.evaluation:phototaxis_reach_rate")
    ),
)

HUNT_V1 = Task(
    id="hunt-v1",
    description=(
        "Learn a predator whose seed 004 fitness 1 - Tc/T (Eq. 4), averaged over blocks of 4 epochs "
        "with switched starts against a fixed, versioned prey pool (the BBR prey and frozen evolved prey, "
        "pool v1), reaches the target on 24 validation epochs and on 24 held-out test epochs; every "
        "training epoch of the predator before success is charged (attempts rule)."
    ),
    source="seed 004 (hunting in an environment containing obstacles), §4.1, §5.1 and §6 Eq. 4",
    env_module="robo_arena.predator_prey_v0",
    env_kwargs=HUNT_V0.env_kwargs,
    tunable=HUNT_V0.tunable,
    cost="epochs",
    success="evaluation",
    target=0.38,  # what the BBR predator reaches (validation 0.381, test 0.458): results/reference/hunt-v1
    budget=40_000_000,  # seed 004: 500 generations x 100 genomes x 4 epochs x 200 cycles of the learner
    doc="docs/tasks/hunt-v1.md",
    evaluation=_frozen(dict(every=50, epochs=24, seed=40_000, test_seed=140_000, pool="v1",
                            function="robo_arena.bench.evaluation:hunt_pool_fitness")),
    extra=_frozen(dict(role="predator", reference="BBR predator vs prey pool v1: 0.381 validation, 0.458 test "
                                                  "(results/reference/hunt-v1)")),
    cost_rule="attempts",
)

EVADE_V1 = Task(
    id="evade-v1",
    description=(
        "Learn a prey whose seed 004 fitness of definition 2 (Eq. 5: forward, collision-free motion "
        "until the contact), averaged over blocks of 4 epochs with switched starts against a fixed, "
        "versioned predator pool (the BBR predator and frozen evolved predators, pool v1), reaches the "
        "target on 24 validation epochs and on 24 held-out test epochs; every training epoch of the prey "
        "before success is charged (attempts rule)."
    ),
    source="seed 004 (hunting in an environment containing obstacles), §4.1, §5.1 and §6 Eq. 4-5",
    env_module="robo_arena.predator_prey_v0",
    env_kwargs=HUNT_V0.env_kwargs,
    tunable=HUNT_V0.tunable,
    cost="epochs",
    success="evaluation",
    target=0.62,  # what the BBR prey reaches (validation 0.622, test 0.665): results/reference/evade-v1
    budget=40_000_000,  # as hunt-v1, for the prey population
    doc="docs/tasks/evade-v1.md",
    evaluation=_frozen(dict(every=50, epochs=24, seed=40_000, test_seed=140_000, pool="v1",
                            function="robo_arena.bench.evaluation:evade_pool_avoidance")),
    extra=_frozen(dict(role="prey", reference="BBR prey vs predator pool v1: 0.622 validation, 0.665 test "
                                              "(results/reference/evade-v1)")),
    cost_rule="attempts",
)

SEED000_GENERATIONS = 40  # seed 000 Table 3: generations ...
SEED000_POPULATION = 80  # ... of this many genomes
# Table 3's "No. of simulations 6400" = 40 generations x 2 x 80: RankGA evaluates its population
# twice a generation (the recombined, then the mutated individuals), after the first 80.
SEED000_EVALUATIONS = SEED000_POPULATION * (1 + 2 * SEED000_GENERATIONS)  # 6,480: race-cars-per-race-v2
SEED000_RACE_STEPS = 3600  # 180 s at 20 Hz: the race's time limit (seed 000 names one, not its length)

RACE_CARS_PER_RACE_V1 = Task(
    id="race-cars-per-race-v1",
    description=(
        "Seed 000's protocol as Table 4 measures it, with 3,200 car evaluations (40 x 80; RankGA's "
        "first 19.5 generations: race-cars-per-race-v2 has its 40) racing k at a time on "
        "`a_speedway` under TORCS's damage rules; the record is the final population's finishers "
        "and its best car's time, distance left and damage."
    ),
    source="seed 000 (simultaneous evolution of neuro-controllers for multiple car-like robots), §4-5, Tables 3-4",
    env_module="robo_arena.race_v0",
    env_kwargs=_frozen(
        dict(
            track="a_speedway",  # seed 000's A-Speedway, reconstructed
            crash="damage",
            damage_model="torcs",  # TORCS simuv2's rules: a hit costs by its approach speed
            car_collisions=True,  # the k cars of a race are obstacles to each other
            sensors="torcs",
            max_laps=1,
            max_steps=SEED000_RACE_STEPS,
        )
    ),
    tunable=_frozen(
        dict(
            n_cars=(1, 2, 4, 8, 10, 16),  # Table 4's rows
            action_type=("continuous", "discrete"),
            gearbox=("manual", "automatic"),
            reward=("progress", "kth"),
        )
    ),
    cost="episodes",
    success="final_population",
    target=1,
    budget=SEED000_GENERATIONS * SEED000_POPULATION * SEED000_RACE_STEPS,  # 11,520,000 agent-steps
    doc="docs/tasks/race-cars-per-race-v1.md",
    extra=_frozen(
        dict(
            evaluations=SEED000_GENERATIONS * SEED000_POPULATION,
            population=SEED000_POPULATION,
            reference=("seed 000 Table 4 (TORCS), final population: k = 1, 2, 4, 10 finish (8, 10, 4, 1 "
                       "solutions; damage 764, 796, 19, 6924); k = 8, 16 do not (1.465 km, 1.612 km left)"),
        )
    ),
    cost_rule="attempts",
)

# Seed 003's stall rule and time limit on race-clean-laps-v1 (docs/tasks/race-clean-laps-v1.md):
# a car must hold 5 m/s, the mean pace that 100 laps of kth_circuit in the time limit need.
KTH_STALL_SECONDS = 2.0  # s, the stall check's window
KTH_STALL_DISTANCE = 10.0  # m along the centreline per window: 5 m/s
KTH_LAP_STEPS = 1300  # control steps per lap of the time limit: 65 s (322.3 m at 4.96 m/s)
KTH_CARS_A_GENERATION = 10  # seed 003's faster GA configuration (Table 4.2)
KTH_GENERATIONS = 2_000  # the budget in seed 003's units: 2,000 generations x 10 cars = 20,000 cars
KTH_STEPS_PER_CAR = 2_000  # agent-steps a car episode is budgeted (100 s; docs/tasks/race-clean-laps-v1.md)

RACE_CLEAN_LAPS_V1 = Task(
    id="race-clean-laps-v1",
    description=(
        "Seed 003's task as the paper sets it: the kinematic car on `kth_circuit` with 7 raw 8 m "
        "lasers must drive 100 laps without touching a wall, during training; every car episode "
        "that ends without them (crash, stall, time limit) is charged (the attempts rule)."
    ),
    source="seed 003 (KTH thesis: GA vs RL for autonomous driving), §3.1-3.5 and §4",
    env_module="robo_arena.race_v0",
    env_kwargs=_frozen(
        dict(
            dynamics="kinematic",
            track="kth_circuit",
            sensors="lasers7_raw",
            laser_range=8.0,
            crash="destroy",
            car_collisions=False,  # "simultaneously sent along the track" (§3.3): cars do not meet
            max_laps=100,
            max_steps=100 * KTH_LAP_STEPS,
            stall_distance=KTH_STALL_DISTANCE,
            stall_seconds=KTH_STALL_SECONDS,
            n_cars=KTH_CARS_A_GENERATION,
            action_type="thresholds",
        )
    ),
    tunable=_frozen(
        dict(
            n_cars=tuple(range(1, 17)),
            action_type=("thresholds", "discrete"),  # seed 003's GA set (§3.5), its RL set (§3.4)
            reward=("kth", "progress"),
        )
    ),
    cost="cars_destroyed",
    success="clean_laps",
    target=100,
    budget=KTH_GENERATIONS * KTH_CARS_A_GENERATION * KTH_STEPS_PER_CAR,
    doc="docs/tasks/race-clean-laps-v1.md",
    extra=_frozen(
        dict(
            reference=("seed 003 Table 4.2 (GA, 10 cars a generation): 819-6,559 cars, mean 3,005; "
                       "Table 4.1 (PPO): mean 3,763 [2,934-7,054]"),
            lap_steps=KTH_LAP_STEPS,
            generations=KTH_GENERATIONS,  # the budget in the paper's units: a GA stops after them
        )
    ),
    cost_rule="attempts",
)

RACE_CARS_PER_RACE_V2 = replace(
    RACE_CARS_PER_RACE_V1,
    id="race-cars-per-race-v2",
    description=(
        "race-cars-per-race-v1 with Table 3's budget: RankGA's 40 generations of 80 genomes, which "
        "evaluate the population twice a generation after the first 80 (6,480 car evaluations; "
        "v1's 3,200 end in RankGA's 20th generation); the record is the final population's "
        "finishers and its best car's time, distance left and damage."
    ),
    budget=SEED000_EVALUATIONS * SEED000_RACE_STEPS,  # 23,328,000 agent-steps
    doc="docs/tasks/race-cars-per-race-v2.md",
    extra=_frozen(
        dict(
            evaluations=SEED000_EVALUATIONS,
            population=SEED000_POPULATION,
            reference=RACE_CARS_PER_RACE_V1.extra["reference"],
        )
    ),
)

TASKS: Mapping[str, Task] = _frozen(
    {
        task.id: task
        for task in (RACE_CLEAN_LAPS_V0, RACE_CARS_PER_RACE_V0, HUNT_V0, EVADE_V0, ROVER_ROUTE_V0, PHOTOTAXIS_V0,
                     HUNT_V1, EVADE_V1, RACE_CARS_PER_RACE_V1, RACE_CLEAN_LAPS_V1, RACE_CARS_PER_RACE_V2)
    }
)


# success criterion -> (what its target counts, the targets allowed)
_TARGETS = {
    "clean_laps": ("clean laps in a row", "a whole number >= 1"),
    "finished": ("cars that finish", "a whole number >= 1"),
    "final_population": ("cars of the final population that finish", "a whole number >= 1"),
    "evaluation": ("the evaluation score", "a number from 0 to 1"),
}


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _is_whole_and_positive(value) -> bool:
    """A number (int or integral float, not bool) >= 1: a count of laps, cars or agent-steps."""
    return _is_number(value) and value >= 1 and float(value).is_integer()


def _check_target(task: Task, target) -> None:
    counts, allowed = _TARGETS[task.success]
    if task.success == "evaluation":
        valid = _is_number(target) and 0.0 <= target <= 1.0
    else:
        valid = _is_whole_and_positive(target)
    if not valid:
        raise UserError(f"target={target!r} is not allowed for {task.id} (the target is {counts}); "
                         f"allowed: {allowed}")


def check_budget(budget) -> int:
    """``budget`` as an int: a positive whole number of agent-steps, else ValueError."""
    if not _is_whole_and_positive(budget):
        raise UserError(f"budget={budget!r} is not allowed; allowed: a whole number of agent-steps >= 1")
    return int(budget)


def check_cost_budget(cost_budget, task: Task) -> int:
    """``cost_budget`` as an int: a positive whole number in ``task``'s cost units, for a task
    whose success is judged while it trains; else UserError naming what is allowed."""
    if not _is_whole_and_positive(cost_budget):
        raise UserError(f"cost_budget={cost_budget!r} is not allowed; allowed: a whole number >= 1 of the "
                        f"task's cost ({'attempts' if task.cost_rule == 'attempts' else task.cost})")
    if task.success == "final_population":
        raise UserError(f"cost_budget is not allowed on task {task.id}: it judges its final population after "
                        "a fixed number of evaluations (its budget); allowed: tasks judged while they train")
    return int(cost_budget)


def get_task(task_id: str, **overrides) -> Task:
    """A registered task; ``overrides`` (e.g. ``target=3, budget=...``) give a variant whose id
    says so (``race-clean-laps-v0[target=3]``), for quick runs that must not be mistaken
    for the real task."""
    if task_id not in TASKS:
        raise UserError(f"unknown task {task_id!r}; known tasks: {', '.join(TASKS)}")
    task = TASKS[task_id]
    if not overrides:
        return task
    allowed = {"target", "budget"}
    bad = set(overrides) - allowed
    if bad:
        raise UserError(f"task overrides {sorted(bad)} not allowed; allowed: {sorted(allowed)}")
    if "target" in overrides:
        _check_target(task, overrides["target"])
    if "budget" in overrides:
        check_budget(overrides["budget"])
    env_kwargs = dict(task.env_kwargs)
    if "target" in overrides and task.success == "clean_laps":  # episodes long enough for the laps
        env_kwargs["max_laps"] = int(overrides["target"])
        env_kwargs["max_steps"] = int(overrides["target"]) * task.extra.get("lap_steps", 1200)
    suffix = ",".join(f"{k}={v:g}" for k, v in sorted(overrides.items()))
    return replace(task, id=f"{task.id}[{suffix}]", env_kwargs=_frozen(env_kwargs), **overrides)
