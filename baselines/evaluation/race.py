"""Population evaluation on race_v0: simultaneous races of k genomes (seed 000 §5).

Seed 000: "in a race with four cars, the first four best individuals are enrolled in a race
[...] the following four solutions are taken from the population, and so on, until the entire
generation is evaluated". :meth:`RaceEvaluator.evaluate` does exactly that: genomes are raced
in groups of ``k`` in the order given (pass them best-ranked first, as every ask() of
:mod:`baselines.evolution` does), each car an obstacle to the others when
``car_collisions=True``. The last group may be smaller (N = 6, k = 4: races of 4 and 2).

Fitness (maximised):

* ``fitness`` (N,): the car's race distance (metres along the centreline from the start
  line, :meth:`~robo_arena.envs.race.batch.RaceBatch.race_distance`), capped at the race
  length (``max_laps`` laps, :attr:`~robo_arena.envs.race.batch.RaceBatch.race_length`); the
  scalar the GA presets and the learning curve use. Not the distance each car covered: on a grid start a car in the last row covers up to 28 m more
  than the pole car before reaching the same spot, so that figure ranks grid slots, not
  drivers (a genome's fitness changed by that much when it moved up the grid).
* ``criteria`` (N, 2): seed 000's lexicographic ranking, (-distance left, -time), for
  RankGA; distance left is the race length minus the race distance. ``time`` is the
  finishing time for a car that completed ``max_laps`` laps, else the race's full duration
  (``max_steps`` / control_hz), so the second criterion only separates cars that finished.

A race is a :class:`~robo_arena.envs.race.batch.RaceBatch` (``race_v0.batch_env``) stepped
directly (no PettingZoo dicts). :func:`race_group` is the single-race path a harness can wrap;
:meth:`RaceEvaluator.evaluate` with ``batched=True`` (default) steps every race of a call
side by side and runs the controller once per step for all cars of all races. Both give
bit-identical results: each race's generator comes only from ``(seed, group index)`` and each
genome's network output depends only on its own row.

``RaceEvaluator(shared_space=True)`` (opt-in) also puts the physics of those races into one
``race_v0.batch_env(n_races=...)`` (the races of k cars; a smaller last race runs on its own):
about 3x the genomes per second of the race-by-race path at k = 8
(``benchmarks/evolution_speed.py``). Its results equal the other paths' as long as every race
of a step needs the same physics sub-step count (no car above about 39 m/s), and as long as
the races draw nothing at reset (grid start, no sensor noise): the shared simulation has one
generator, seeded from its first race's ``(seed, group index)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from baselines.controllers import (
    FeedForward,
    race_continuous_actions,
    race_discrete_actions,
    race_torcs_actions,
)
from baselines.race_inputs import RACE_INPUTS, race_inputs
from robo_arena import race_v0
from robo_arena.envs.race.batch import RaceBatch, observe_batches
from robo_arena.envs.race.config import MAX_CARS
from robo_arena.envs.race.env import action_controls
from robo_arena.envs.race.sensors import OBSERVATION_SIZE
from robo_arena.sim.validation import check_int

# actions -> (network outputs, gearbox, action_type of race_v0)
ACTIONS = {
    "torcs": (5, "manual", "continuous"),  # seed 000: accel, brake, clutch, steer, gear
    "continuous": (3, "automatic", "continuous"),  # steer, accel, brake
    "discrete": (2, "automatic", "discrete"),  # seed 003: rotation, acceleration
}


@dataclass
class CarResult:
    """Per-car outcome of one race (arrays of shape (k,))."""

    distance: np.ndarray  # m along the centreline from the start line (race distance), capped at the race length
    time: np.ndarray  # s, finishing time, or the race duration for cars that did not finish
    laps: np.ndarray
    clean_laps: np.ndarray  # the most consecutive clean laps the car drove (a later contact does not undo them)
    crashed: np.ndarray
    finished: np.ndarray
    agent_steps: np.ndarray  # control steps each car was racing
    env_steps: int  # control steps the race lasted


@dataclass
class EvaluationResult:
    """Outcome of :meth:`RaceEvaluator.evaluate` for N genomes, in the order given."""

    fitness: np.ndarray  # (N,) metres covered (capped at the race length)
    criteria: np.ndarray  # (N, 2) (-distance left, -time), lexicographic, for RankGA
    laps: np.ndarray  # (N,) int
    clean_laps: np.ndarray  # (N,) int, the most consecutive clean laps each car drove
    crashed: np.ndarray  # (N,) bool
    env_steps: int  # sum over races of the control steps each race lasted
    agent_steps: int  # sum over cars of the control steps each car was racing

    @staticmethod
    def concatenate(parts: list[EvaluationResult]) -> EvaluationResult:
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
        return EvaluationResult(
            cat("fitness"), cat("criteria"), cat("laps"), cat("clean_laps"), cat("crashed"),
            int(sum(p.env_steps for p in parts)), int(sum(p.agent_steps for p in parts)),
        )


@dataclass(frozen=True)
class RaceEvaluator:
    """Plain-data, picklable configuration of a population evaluation on race_v0.

    Args:
        track: race_v0 track name ("circuit", "oval", "random").
        k: cars per race, 1 to race_v0's 16 (seed 000 raced 1, 2, 4, 8 and 16).
        sensors: "torcs" (60 inputs) or "lasers7" (8 inputs).
        actions: "torcs" (seed 000's 5 outputs, manual gearbox, via race_torcs_actions),
            "continuous" (3 outputs, automatic gearbox) or "discrete" (seed 003's 2 outputs).
        crash, car_collisions, max_damage, max_steps, max_laps, start, control_hz: race_v0's.
        hidden, activation: the FeedForward controller (inputs and outputs follow from
            ``sensors`` and ``actions``).
        stall_steps, stall_distance: a race ends when no car gained ``stall_distance`` m in
            ``stall_steps`` steps (0: never).
        shared_space: race a call's races of k cars in one simulation (see the module docstring).
        inputs: what the network sees: ``"unit"``, race_v0's observation, or ``"centred"``,
            re-centred (:mod:`baselines.race_inputs`).
    """

    track: str = "circuit"
    k: int = 8
    sensors: str = "torcs"
    actions: str = "torcs"
    crash: str = "destroy"
    car_collisions: bool = True
    max_damage: float = 10000.0
    max_steps: int = 1500
    max_laps: int = 2
    start: str = "grid"
    control_hz: float = 20.0
    hidden: tuple = (10,)
    activation: str = "sigmoid"
    sensor_noise: float = field(default=0.0)
    stall_steps: int = 100  # end a race when no car gained stall_distance in this many steps (0: never)
    stall_distance: float = 1.0  # m
    shared_space: bool = False  # batched races in one RaceBatch (one physics call a step)
    inputs: str = "unit"  # network inputs: race_v0's observation ("unit") or re-centred ("centred")

    def __post_init__(self) -> None:
        check_int("k", self.k, 1, MAX_CARS)
        if self.actions not in ACTIONS:
            raise ValueError(f"RaceEvaluator: actions={self.actions!r} is not allowed; choose one of {tuple(ACTIONS)}")
        if not isinstance(self.track, str):
            raise TypeError(f"RaceEvaluator: track must be a track name (plain data), got {type(self.track).__name__}")
        if self.track == "random":
            raise ValueError("RaceEvaluator: track='random' has no fixed race length; use 'circuit' or 'oval'")
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.inputs not in RACE_INPUTS:
            raise ValueError(f"RaceEvaluator: inputs={self.inputs!r} is not allowed; choose one of {RACE_INPUTS}")
        if not isinstance(self.shared_space, bool):
            raise ValueError(f"RaceEvaluator: shared_space must be True or False, got {self.shared_space!r}")
        check_int("stall_steps", self.stall_steps, 0)
        self.races(self.k)  # validates every race_v0 argument

    # ------------------------------------------------------------------ build
    def race_kwargs(self, n_cars: int) -> dict:
        """race_v0's arguments for a race of ``n_cars`` of these genomes."""
        _, gearbox, action_type = ACTIONS[self.actions]
        return dict(
            n_cars=n_cars, track=self.track, action_type=action_type, gearbox=gearbox,
            sensors=self.sensors, sensor_noise=self.sensor_noise, crash=self.crash,
            car_collisions=self.car_collisions, max_damage=self.max_damage,
            max_laps=self.max_laps, max_steps=self.max_steps, start=self.start,
            control_hz=self.control_hz,
        )

    def races(self, n_cars: int, n_races: int = 1) -> RaceBatch:
        """``n_races`` races of ``n_cars`` cars side by side (race_v0's batch API)."""
        return race_v0.batch_env(n_races, **self.race_kwargs(n_cars))

    @property
    def race_length(self) -> float:
        """Metres of a whole race (``max_laps`` laps of the track): the cap on the fitness."""
        return self.races(1).race_length

    def controller(self) -> FeedForward:
        n_out = ACTIONS[self.actions][0]
        return FeedForward(OBSERVATION_SIZE[self.sensors], self.hidden, n_out, activation=self.activation)

    @property
    def n_params(self) -> int:
        return self.controller().n_params

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> RaceEvaluator:
        return cls(**d)

    def groups(self, n: int) -> list[tuple[int, int]]:
        """(start, stop) rows of each race for N genomes: consecutive blocks of k."""
        return [(start, min(start + self.k, n)) for start in range(0, n, self.k)]

    def controls(self, outputs: np.ndarray) -> np.ndarray:
        """(n, n_out) network outputs -> (n, 4) simulation controls: steer, throttle, brake, gear."""
        controls = np.zeros((len(outputs), 4))
        if self.actions == "torcs":
            controls[:] = race_torcs_actions(outputs)
        elif self.actions == "continuous":
            controls[:, :3] = race_continuous_actions(outputs)
        else:
            controls[:] = action_controls("discrete", race_discrete_actions(outputs))
        return controls

    # --------------------------------------------------------------- evaluate
    def race_group(self, genomes, seed: int, group: int = 0) -> CarResult:
        """Race up to k genomes together (one car each); the single-race path.

        ``seed`` and ``group`` (the race's index within the evaluation) seed the race, so
        the same arguments give the same result in any process.
        """
        return self._run_races([np.asarray(genomes, np.float64)], seed, [group])[0]

    def evaluate(self, genomes, seed: int, first_group: int = 0, batched: bool = True) -> EvaluationResult:
        """Race ``genomes`` (N, n_params) in groups of k, in order; see the module docstring.

        ``first_group`` numbers the races (an executor evaluating a slice of the population
        passes the slice's first race index, so the slice is raced exactly as in a whole
        call). ``batched=False`` runs the races one after the other (same results).
        """
        genomes = np.asarray(genomes, np.float64)
        self.controller().from_genomes(genomes)  # raises ValueError on a bad shape or NaN
        bounds = self.groups(len(genomes))
        blocks = [genomes[a:b] for a, b in bounds]
        indices = [first_group + i for i in range(len(blocks))]
        if batched:
            cars = self._run_races(blocks, seed, indices)
        else:
            cars = [self._run_races([block], seed, [i])[0] for block, i in zip(blocks, indices)]
        return self._assemble(cars)

    def _assemble(self, cars: list[CarResult]) -> EvaluationResult:
        cat = lambda name: np.concatenate([getattr(c, name) for c in cars])  # noqa: E731
        distance, time = cat("distance"), cat("time")
        race_length = self.race_length
        criteria = np.stack([distance - race_length, -time], axis=1)
        return EvaluationResult(
            fitness=distance, criteria=criteria, laps=cat("laps"), clean_laps=cat("clean_laps"),
            crashed=cat("crashed"), env_steps=int(sum(c.env_steps for c in cars)),
            agent_steps=int(sum(int(c.agent_steps.sum()) for c in cars)),
        )

    def _run_races(self, blocks: list[np.ndarray], seed: int, indices: list[int]) -> list[CarResult]:
        """Step every race of ``blocks`` side by side; one controller call per step for all cars.

        Each race has its own ``RaceBatch``; with ``shared_space`` the races of k cars
        share one (``n_races=...``) and a smaller last race has its own. The rules (stall,
        crashes, step counts) apply race by race either way.
        """
        controller = self.controller()
        params = controller.from_genomes(np.concatenate(blocks))
        full = sum(len(block) == self.k for block in blocks) if self.shared_space else 0  # consecutive from 0
        groups = ([list(range(full))] if full else []) + [[i] for i in range(full, len(blocks))]
        units = []  # (simulation, its races' block indices), in block order: cars stack as the genomes do
        for members in groups:
            sim = self.races(len(blocks[members[0]]), len(members))
            sim.reset(np.random.default_rng(np.random.SeedSequence([int(seed), int(indices[members[0]])])))
            units.append((sim, members))
        # block i -> (its simulation, its rows in that simulation, its rows among all cars)
        where, n_cars = [], 0
        for sim, members in units:
            for j, i in enumerate(members):
                n = len(blocks[i])
                where.append((sim, np.arange(j * self.k, j * self.k + n), np.arange(n_cars, n_cars + n)))
                n_cars += n
        agent_steps = np.zeros(n_cars, np.int64)
        # each car's best clean-lap streak (a contact resets the simulation's own count)
        best_streak = {sim: np.zeros(sim.n, np.int64) for sim, _ in units}
        race_steps = np.zeros(len(blocks), np.int64)
        running = np.ones(len(blocks), bool)
        checkpoint = [sim.distance()[local].copy() for sim, local, _ in where]  # distances at the last stall check
        for step in range(self.max_steps):  # capped: a race ends at max_steps
            for i in np.flatnonzero(running).tolist():
                sim, local, _ = where[i]
                stalled = bool(self.stall_steps and step and step % self.stall_steps == 0
                               and self._stalled(sim, local, checkpoint, i))
                if stalled:  # its cars stop where they are
                    sim.retire_races([local[0] // self.k])
                if stalled or not sim.alive[local].any():
                    running[i] = False
            if not running.any():
                break
            live_units = [(sim, [i for i in members if running[i]]) for sim, members in units if running[members].any()]
            if all(sim.n_races == 1 for sim, _ in live_units):  # one sensor call for every race
                obs = self._observe([sim for sim, _ in live_units])
            else:  # one sensor call per simulation, for its running races' cars
                obs = np.concatenate([
                    sim.observe(np.concatenate([where[i][1] for i in live])) for sim, live in live_units
                ]).astype(np.float64)
            rows = np.concatenate([where[i][2] for i in np.flatnonzero(running)])
            inputs = race_inputs(obs, self.sensors, self.inputs)
            outputs, _ = controller.act(_take(params, rows), inputs[:, None, :])
            controls = np.zeros((n_cars, 4))
            controls[rows] = self.controls(outputs[:, 0])
            for sim, live in live_units:
                sim_controls = np.zeros((sim.n, 4))
                for i in live:
                    _, local, cars = where[i]
                    agent_steps[cars] += sim.alive[local]
                    sim_controls[local] = controls[cars]
                sim.step(sim_controls)
                np.maximum(best_streak[sim], sim.clean_laps, out=best_streak[sim])
            race_steps[running] += 1
        return [
            self._car_result(sim, agent_steps[cars], best_streak[sim][local], local, int(race_steps[i]))
            for i, (sim, local, cars) in enumerate(where)
        ]

    def _stalled(self, sim: RaceBatch, rows: np.ndarray, checkpoint: list, i: int) -> bool:
        """True when no racing car of ``rows`` gained ``stall_distance`` since the last check
        (seed 000's stuck car)."""
        distance = sim.distance()[rows]
        gain = (distance - checkpoint[i])[sim.alive[rows]]
        checkpoint[i] = distance.copy()
        return bool(gain.size == 0 or gain.max() < self.stall_distance)

    def _observe(self, sims: list[RaceBatch]) -> np.ndarray:
        """(cars, n_in) float64 observations of all cars of ``sims``, as each ``sim.observe()``."""
        return observe_batches(sims).astype(np.float64)

    def _car_result(self, sim: RaceBatch, agent_steps: np.ndarray, clean_laps: np.ndarray, rows: np.ndarray,
                    env_steps: int) -> CarResult:
        """The cars ``rows`` of ``sim`` (one race), raced for ``env_steps`` control steps."""
        race_length = sim.race_length
        duration = self.max_steps * sim.dt
        finished = sim.finished[rows].copy()
        time = np.where(finished, agent_steps * sim.dt, duration)  # s from the start signal
        return CarResult(
            distance=np.minimum(sim.race_distance()[rows], race_length), time=time, laps=sim.lap[rows].copy(),
            clean_laps=clean_laps.copy(), crashed=sim.crashed[rows].copy(), finished=finished,
            agent_steps=agent_steps.copy(), env_steps=env_steps,
        )


def _take(params, rows: np.ndarray):
    """FeedForward params restricted to genome ``rows`` (the cars still racing)."""
    if len(rows) == params[0].weights.shape[0]:
        return params
    return tuple(type(layer)(layer.weights[rows], None if layer.bias is None else layer.bias[rows]) for layer in params)

