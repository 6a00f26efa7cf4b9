"""The evolution loop: ask -> evaluate on an executor -> tell, checkpointed every generation.

:func:`run_evolution` drives any ask/tell algorithm of :mod:`baselines.evolution` with a
population evaluator (:class:`~baselines.evaluation.race.RaceEvaluator`). Each evaluation:

1. ``population = algorithm.ask()`` (best-ranked first for RankGA and the GA presets);
2. the races of the population are split into one contiguous chunk per worker of the
   executor and mapped over it; the results are put back together in population order;
3. ``algorithm.tell(...)`` with the criteria ``(-distance left, -time)`` for RankGA and the
   fitness (metres) for every other algorithm (``objective=`` overrides).

The evaluation seed of the n-th evaluation of a run is derived from ``(seed, n)`` only, so
the executor, the number of workers and an interruption change nothing: a resumed run
reproduces an uninterrupted one bit for bit (the algorithm's generator state is in the
checkpoint).

The learning curve has one row per generation (``CURVE_FIELDS``): ``best``, ``mean`` and
``worst`` fitness of the generation's last evaluation (the population the algorithm keeps;
RankGA evaluates twice a generation, after recombination and after mutation); ``best_so_far``
over every evaluation of the run; ``max_laps``, ``max_clean_laps`` (the most laps, and clean
laps, of any car) and ``crashed`` (cars crashed) over every evaluation of the generation;
``evaluations`` (genomes evaluated), ``env_steps`` and ``agent_steps`` cumulative; ``wall_s``.

Checkpoint (``checkpoint_dir/checkpoint.npz``, written after every generation to a temporary
file, then ``os.replace``d): one ``.npz`` through :func:`baselines.evolution.save_checkpoint`
(arrays as members, everything else as JSON, ``allow_pickle=False``) holding the algorithm's
``state_dict()``, the evaluator, the seed, the number of evaluations, the learning curve and
the hall of fame (each generation's champion). ``checkpoint_dir/run.json`` is a readable
summary, also replaced atomically. A run started on a directory that holds a checkpoint
resumes from it; a checkpoint of another run (other seed, evaluator or algorithm) or a
corrupt one raises ValueError.
"""

from __future__ import annotations

import functools
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.evaluation.executors import SerialExecutor, n_workers_of
from baselines.evaluation.race import EvaluationResult, RaceEvaluator
from baselines.evolution import RankGA, load_checkpoint, save_checkpoint
from baselines.evolution.base import lex_better

CHECKPOINT_FORMAT = "robo_arena.evaluation.run"
CHECKPOINT_VERSION = 1
CHECKPOINT_NAME = "checkpoint.npz"
CURVE_FIELDS = ("generation", "evaluations", "best", "mean", "worst", "best_so_far", "max_laps",
                "max_clean_laps", "crashed", "env_steps", "agent_steps", "wall_s")


@dataclass
class RunResult:
    """What :func:`run_evolution` returns (and :func:`load_run` reads back)."""

    best_genome: np.ndarray  # best individual of the run by the objective
    best_fitness: float  # its fitness (metres covered)
    best_criteria: np.ndarray  # its objective vector as told to the algorithm
    curve: dict[str, np.ndarray]  # per generation, CURVE_FIELDS
    hall_of_fame: dict[str, np.ndarray]  # per generation champion: genomes, fitness, criteria
    generation: int
    n_evaluations: int
    resumed_from: int | None  # generation the run resumed at, or None


def evaluation_seed(seed: int, n: int) -> int:
    """Seed of the n-th population evaluation of a run with ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(n)]).generate_state(1)[0])


def _evaluate_chunk(evaluator: RaceEvaluator, task: tuple) -> EvaluationResult:
    genomes, seed, first_group = task
    return evaluator.evaluate(genomes, seed, first_group=first_group)


def evaluate_population(evaluator: RaceEvaluator, genomes: np.ndarray, seed: int, executor: Any) -> EvaluationResult:
    """Evaluate ``genomes`` on ``executor`` in race groups; identical to ``evaluator.evaluate``."""
    genomes = np.asarray(genomes, np.float64)
    groups = evaluator.groups(len(genomes))
    n_chunks = max(1, min(len(groups), n_workers_of(executor)))
    cuts = np.linspace(0, len(groups), n_chunks + 1).round().astype(int)
    tasks = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b > a:
            tasks.append((genomes[groups[a][0]:groups[b - 1][1]], seed, int(a)))
    parts = list(executor.map(functools.partial(_evaluate_chunk, evaluator), tasks))
    return EvaluationResult.concatenate(parts)


def run_evolution(algorithm, evaluator: RaceEvaluator, generations: int, seed: int, executor: Any = None,
                  checkpoint_dir=None, progress: bool = True, objective: str | None = None,
                  callback=None, stop=None) -> RunResult:
    """Evolve until ``algorithm.generation == generations``; see the module docstring.

    Args:
        algorithm: an ask/tell algorithm (RankGA, GA, ...) built with its own seeded rng.
        evaluator: the population evaluator.
        generations: target value of ``algorithm.generation``.
        seed: run seed (evaluation seeds derive from it).
        executor: a ``concurrent.futures``-style executor (default: serial).
        checkpoint_dir: where to checkpoint and resume from (None: no checkpoints).
        progress: show a tqdm progress bar.
        objective: "criteria" or "fitness" to tell; default "criteria" for RankGA.
        callback: ``callback(generation, curve_row)`` after every generation.
        stop: ``stop() -> bool`` asked after every generation; True ends the run there
            (a wall-clock budget; the checkpoint lets a later call continue).
    """
    if isinstance(generations, bool) or not isinstance(generations, (int, np.integer)) or generations < 0:
        raise ValueError(f"run_evolution: generations must be an int >= 0, got {generations!r}")
    objective = objective or ("criteria" if isinstance(algorithm, RankGA) else "fitness")
    if objective not in ("criteria", "fitness"):
        raise ValueError(f"run_evolution: objective={objective!r}; allowed: 'criteria', 'fitness'")
    if algorithm.n_params != evaluator.n_params:
        raise ValueError(f"run_evolution: algorithm has n_params={algorithm.n_params}, the evaluator's "
                         f"controller needs {evaluator.n_params}")
    executor = SerialExecutor() if executor is None else executor
    state = _RunState(algorithm, evaluator, seed)
    path = None if checkpoint_dir is None else Path(checkpoint_dir) / CHECKPOINT_NAME
    resumed_from = None
    if path is not None and path.exists():
        state.load(path)
        resumed_from = algorithm.generation
    bar = _progress_bar(progress, generations, algorithm.generation)
    start = time.perf_counter() - (state.curve["wall_s"][-1] if state.curve["wall_s"] else 0.0)
    for _ in range(10**9):  # capped by generations: every iteration is one evaluation
        if algorithm.generation >= generations:
            break
        population = algorithm.ask()
        result = evaluate_population(evaluator, population, evaluation_seed(seed, state.n_evaluations), executor)
        told = result.criteria if objective == "criteria" else result.fitness
        before = algorithm.generation
        algorithm.tell(told)
        state.record_evaluation(population, result, np.atleast_2d(told.T).T)
        if algorithm.generation > before:
            row = state.end_generation(time.perf_counter() - start)
            if path is not None:
                state.save(path)
            if bar is not None:
                bar.update(algorithm.generation - before)
                bar.set_postfix(best=f"{row['best']:.0f}m", laps=row["max_laps"], clean=row["max_clean_laps"])
            if callback is not None:
                callback(algorithm.generation, row)
            if stop is not None and stop():
                break
    if bar is not None:
        bar.close()
    return state.result(resumed_from)


def load_run(checkpoint_dir) -> dict:
    """The raw checkpoint dict of a run directory (for reports); ValueError when it is not one."""
    path = Path(checkpoint_dir) / CHECKPOINT_NAME
    d = load_checkpoint(path)
    if not isinstance(d, dict) or d.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not a robo_arena evolution-run checkpoint (format {d.get('format')!r} "
                         f"if a dict, want {CHECKPOINT_FORMAT!r})")
    return d


def _progress_bar(progress: bool, total: int, initial: int):
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # progress is a convenience; run without it
        return None
    return tqdm(total=total, initial=initial, unit="gen", desc="evolution", dynamic_ncols=True)


class _RunState:
    """Curve, hall of fame and counters of a run; saved to and loaded from a checkpoint."""

    def __init__(self, algorithm, evaluator: RaceEvaluator, seed: int):
        self.algorithm, self.evaluator, self.seed = algorithm, evaluator, int(seed)
        self.n_evaluations = 0
        self.evaluated = 0  # genomes evaluated
        self.env_steps = 0
        self.agent_steps = 0
        self.curve: dict[str, list] = {name: [] for name in CURVE_FIELDS}
        self.hof: dict[str, list] = {"genomes": [], "fitness": [], "criteria": [], "generation": []}
        self.best_so_far = -np.inf
        self.best: dict[str, Any] = {"genome": None, "fitness": None, "criteria": None}
        self.last: tuple | None = None
        self._reset_generation_totals()

    def record_evaluation(self, population, result: EvaluationResult, told: np.ndarray) -> None:
        self.n_evaluations += 1
        self.evaluated += len(population)
        self.env_steps += result.env_steps
        self.agent_steps += result.agent_steps
        champion = _best_row(told)
        if lex_better(told[champion], self.best["criteria"]):
            self.best = {"genome": population[champion].copy(), "fitness": float(result.fitness[champion]),
                         "criteria": told[champion].copy()}
        self.last = (population, result, told, champion)
        # every evaluation of the generation counts (RankGA evaluates twice a generation)
        self.best_so_far = max(self.best_so_far, float(result.fitness.max()))
        self.max_laps = max(self.max_laps, int(result.laps.max()))
        self.max_clean_laps = max(self.max_clean_laps, int(result.clean_laps.max()))
        self.crashed += int(result.crashed.sum())

    def _reset_generation_totals(self) -> None:
        self.max_laps = self.max_clean_laps = self.crashed = 0

    def end_generation(self, wall_s: float) -> dict:
        population, result, told, champion = self.last
        fitness = result.fitness
        row = {"generation": self.algorithm.generation, "evaluations": self.evaluated,
               "best": float(fitness.max()), "mean": float(fitness.mean()), "worst": float(fitness.min()),
               "best_so_far": self.best_so_far, "max_laps": self.max_laps,
               "max_clean_laps": self.max_clean_laps, "crashed": self.crashed,
               "env_steps": self.env_steps, "agent_steps": self.agent_steps, "wall_s": float(wall_s)}
        self._reset_generation_totals()
        for name in CURVE_FIELDS:
            self.curve[name].append(row[name])
        self.hof["genomes"].append(population[champion].copy())
        self.hof["fitness"].append(float(fitness[champion]))
        self.hof["criteria"].append(told[champion].copy())
        self.hof["generation"].append(self.algorithm.generation)
        return row

    # ------------------------------------------------------------ checkpoints
    def _dict(self) -> dict:
        hof = self.hof
        n = self.algorithm.n_params
        return {
            "format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "seed": self.seed,
            "evaluator": self.evaluator.to_dict(), "algorithm": self.algorithm.state_dict(),
            "counters": {"n_evaluations": self.n_evaluations, "evaluated": self.evaluated,
                         "env_steps": self.env_steps, "agent_steps": self.agent_steps},
            "curve": {name: np.asarray(values, np.float64) for name, values in self.curve.items()},
            "hall_of_fame": {
                "genomes": np.asarray(hof["genomes"], np.float64).reshape(-1, n),
                "fitness": np.asarray(hof["fitness"], np.float64),
                "criteria": np.asarray(hof["criteria"], np.float64).reshape(len(hof["fitness"]), -1),
                "generation": np.asarray(hof["generation"], np.int64),
            },
            "best": self.best, "best_so_far": self.best_so_far,
        }

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        d = self._dict()
        tmp = path.with_name(path.name + ".tmp")
        save_checkpoint(tmp, d)
        os.replace(tmp, path)
        summary = {"format": CHECKPOINT_FORMAT, "seed": self.seed, "generation": self.algorithm.generation,
                   "n_evaluations": self.n_evaluations, "algorithm": type(self.algorithm).__name__,
                   "evaluator": d["evaluator"], "best_fitness": self.best["fitness"],
                   "best_criteria": None if self.best["criteria"] is None else self.best["criteria"].tolist()}
        tmp_json = path.with_name("run.json.tmp")
        tmp_json.write_text(json.dumps(summary, indent=1))
        os.replace(tmp_json, path.with_name("run.json"))

    def load(self, path: Path) -> None:
        try:
            d = load_checkpoint(path)
        except ValueError as error:
            raise ValueError(f"{path} is corrupt or not a checkpoint ({error}); delete it or choose another "
                             "checkpoint directory") from error
        if not isinstance(d, dict) or d.get("format") != CHECKPOINT_FORMAT or d.get("version") != CHECKPOINT_VERSION:
            got = (d.get("format"), d.get("version")) if isinstance(d, dict) else type(d).__name__
            raise ValueError(f"{path} is not a robo_arena evolution-run checkpoint (format/version {got!r}, want "
                             f"{(CHECKPOINT_FORMAT, CHECKPOINT_VERSION)!r})")
        problems = []
        if d["seed"] != self.seed:
            problems.append(f"seed {d['seed']} != {self.seed}")
        if not self._same_evaluator(d["evaluator"]):
            problems.append(f"evaluator {d['evaluator']} != {self.evaluator.to_dict()}")
        if problems:
            raise ValueError(f"{path} belongs to another run ({'; '.join(problems)}); choose another "
                             "checkpoint directory to start a new run")
        try:
            self.algorithm.load_state_dict(d["algorithm"])
        except (ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{path} belongs to another run: {error}") from error
        counters = d["counters"]
        self.n_evaluations, self.evaluated = int(counters["n_evaluations"]), int(counters["evaluated"])
        self.env_steps, self.agent_steps = int(counters["env_steps"]), int(counters["agent_steps"])
        ints = {"generation", "evaluations", "max_laps", "max_clean_laps", "crashed", "env_steps", "agent_steps"}
        self.curve = {name: [int(v) if name in ints else float(v) for v in d["curve"][name]] for name in CURVE_FIELDS}
        hof = d["hall_of_fame"]
        self.hof = {"genomes": list(hof["genomes"]), "fitness": [float(v) for v in hof["fitness"]],
                    "criteria": list(hof["criteria"]), "generation": [int(v) for v in hof["generation"]]}
        best = d["best"]
        self.best = {"genome": best["genome"], "fitness": best["fitness"],
                     "criteria": None if best["criteria"] is None else np.asarray(best["criteria"], np.float64)}
        self.best_so_far = float(d["best_so_far"])

    def _same_evaluator(self, saved: dict) -> bool:
        """The checkpoint's evaluator is this run's; fields added since it was written take
        their defaults (a checkpoint without ``inputs`` raced ``inputs="unit"``)."""
        if saved == self.evaluator.to_dict():
            return True
        try:
            return type(self.evaluator).from_dict(saved).to_dict() == self.evaluator.to_dict()
        except (TypeError, ValueError, AttributeError):
            return False

    def result(self, resumed_from) -> RunResult:
        d = self._dict()
        return RunResult(
            best_genome=self.best["genome"], best_fitness=self.best["fitness"], best_criteria=self.best["criteria"],
            curve=d["curve"], hall_of_fame=d["hall_of_fame"], generation=self.algorithm.generation,
            n_evaluations=self.n_evaluations, resumed_from=resumed_from,
        )


def _best_row(told: np.ndarray) -> int:
    from baselines.evolution import rank_order

    return int(rank_order(told)[0])
