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
resumes from it. A checkpoint of another run (another seed, evaluator setting, algorithm or
algorithm setting such as the population size; only ``n_generations``, the target, may grow)
raises UserError naming each changed setting with its old and new value; a damaged one (empty,
truncated, bit-flipped, missing keys, wrong shapes) raises UserError naming the file and what is
wrong; a ``run.json`` without its ``checkpoint.npz`` raises UserError rather than starting afresh.
Checkpoints are read with ``allow_pickle=False``.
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
from robo_arena.errors import UserError

CHECKPOINT_FORMAT = "robo_arena.evaluation.run"
CHECKPOINT_VERSION = 1
CHECKPOINT_NAME = "checkpoint.npz"
SUMMARY_NAME = "run.json"
RESUMABLE_SETTINGS = ("n_generations",)  # algorithm settings a resumed run may change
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
    elif path is not None and path.with_name(SUMMARY_NAME).exists():
        raise UserError(f"{path.with_name(SUMMARY_NAME)} records a run but {path} is missing; restore the "
                        f"checkpoint to resume, or delete {SUMMARY_NAME} (or choose another checkpoint "
                        "directory) to start afresh")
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
    return read_run_checkpoint(path)


def read_run_checkpoint(path: Path) -> dict:
    """The checkpoint dict at ``path``, its layout checked; UserError naming the file and what is
    wrong for a missing, empty, truncated or bit-flipped file, missing keys or wrong shapes."""
    if not path.exists():
        raise UserError(f"{path}: no such checkpoint")
    if path.stat().st_size == 0:
        raise UserError(f"{path}: the checkpoint is empty (0 bytes); delete it or restore it")
    try:
        d = load_checkpoint(path)
    except Exception as error:  # zip, zlib, JSON and numpy errors of a damaged file
        raise UserError(f"{path}: the checkpoint is damaged (truncated or corrupted: "
                        f"{type(error).__name__}: {error}); delete it or restore it") from error
    if not isinstance(d, dict) or d.get("format") != CHECKPOINT_FORMAT or d.get("version") != CHECKPOINT_VERSION:
        got = (d.get("format"), d.get("version")) if isinstance(d, dict) else type(d).__name__
        raise UserError(f"{path}: not a robo_arena evolution-run checkpoint (format/version {got!r}, want "
                        f"{(CHECKPOINT_FORMAT, CHECKPOINT_VERSION)!r})")
    problem = _layout_problem(d)
    if problem:
        raise UserError(f"{path}: the checkpoint is damaged: {problem}; delete it or restore it")
    return d


def _layout_problem(d: dict) -> str | None:
    """What is wrong with the layout of a run checkpoint dict, or None."""
    need = {"seed": int, "evaluator": dict, "algorithm": dict, "counters": dict, "curve": dict,
            "hall_of_fame": dict, "best": dict, "best_so_far": (int, float)}
    for key, kind in need.items():
        if key not in d:
            return f"key {key!r} is missing"
        if not isinstance(d[key], kind) or isinstance(d[key], bool):
            return f"{key!r} is a {type(d[key]).__name__}"
    for key in ("n_evaluations", "evaluated", "env_steps", "agent_steps"):
        value = d["counters"].get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            return f"counters[{key!r}] is {value!r}, not a whole number >= 0"
    lengths = set()
    for name in CURVE_FIELDS:
        values = d["curve"].get(name)
        if not isinstance(values, np.ndarray) or values.ndim != 1:
            return f"curve[{name!r}] is missing or not a 1-d array"
        lengths.add(len(values))
    hof = d["hall_of_fame"]
    for key, ndim in (("genomes", 2), ("fitness", 1), ("criteria", 2), ("generation", 1)):
        value = hof.get(key)
        if not isinstance(value, np.ndarray) or value.ndim != ndim:
            return f"hall_of_fame[{key!r}] is missing or not a {ndim}-d array"
        lengths.add(len(value))
    if len(lengths) != 1:
        return f"the curve and hall of fame hold different numbers of generations {sorted(lengths)}"
    n_params = d["algorithm"].get("n_params")
    if not isinstance(n_params, int) or hof["genomes"].shape[1] != n_params:
        return f"hall_of_fame genomes have shape {hof['genomes'].shape}, the algorithm n_params={n_params!r}"
    algorithm = d["algorithm"]
    for key in ("population", "pending", "init", "best_genome"):
        value = algorithm.get(key)
        if isinstance(value, np.ndarray) and (value.ndim not in (1, 2) or value.shape[-1] != n_params):
            return f"the algorithm's {key} has shape {value.shape}, genomes of n_params={n_params}"
    population, fitness = algorithm.get("population"), algorithm.get("fitness")
    pop_size = (algorithm.get("config") or {}).get("pop_size")
    if isinstance(population, np.ndarray) and pop_size is not None and len(population) != pop_size:
        return f"the algorithm's population has {len(population)} genomes, its pop_size is {pop_size}"
    if isinstance(population, np.ndarray) and isinstance(fitness, np.ndarray) and len(fitness) != len(population):
        return f"the algorithm's fitness has {len(fitness)} rows for {len(population)} genomes"
    best = d["best"]
    if set(best) != {"genome", "fitness", "criteria"}:
        return f"'best' has keys {sorted(best)}, want ['criteria', 'fitness', 'genome']"
    if best["genome"] is not None and (not isinstance(best["genome"], np.ndarray) or best["genome"].shape != (n_params,)):
        return f"best genome has shape {np.shape(best['genome'])}, want ({n_params},)"
    return None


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
        d = read_run_checkpoint(path)
        problems = []
        if d["seed"] != self.seed:
            problems.append(f"seed: {d['seed']} in the checkpoint, {self.seed} now")
        problems += self._changed_evaluator(d["evaluator"])
        problems += self._changed_algorithm(d["algorithm"])
        if problems:
            raise UserError(f"{path} belongs to another run ({'; '.join(problems)}); rerun with the old "
                            "settings to resume, or choose another checkpoint directory to start a new run")
        try:
            self.algorithm.load_state_dict(d["algorithm"])
        except Exception as error:  # a damaged algorithm state: keys, shapes or types
            raise UserError(f"{path}: the checkpoint's algorithm state is damaged "
                            f"({type(error).__name__}: {error}); delete it or restore it") from error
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

    def _changed_evaluator(self, saved: dict) -> list[str]:
        """``"name: old in the checkpoint, new now"`` for each evaluator setting that differs;
        fields added since the checkpoint was written take their defaults (a checkpoint without
        ``inputs`` raced ``inputs="unit"``)."""
        now = self.evaluator.to_dict()
        if saved == now:
            return []
        try:
            saved = type(self.evaluator).from_dict(saved).to_dict()
        except (TypeError, ValueError, AttributeError) as error:
            return [f"evaluator: {saved} in the checkpoint ({error}), {now} now"]
        return _differences("evaluator", saved, now)

    def _changed_algorithm(self, saved: dict) -> list[str]:
        now = self.algorithm.state_dict()
        if saved.get("algorithm") != now["algorithm"] or saved.get("n_params") != now["n_params"]:
            return [f"algorithm: {saved.get('algorithm')}(n_params={saved.get('n_params')}) in the checkpoint, "
                    f"{now['algorithm']}(n_params={now['n_params']}) now"]
        config = saved.get("config")
        if not isinstance(config, dict):
            return [f"algorithm config: {config!r} in the checkpoint"]
        keep = {k: v for k, v in config.items() if k not in RESUMABLE_SETTINGS}
        return _differences("", keep, {k: v for k, v in now["config"].items() if k not in RESUMABLE_SETTINGS})

    def result(self, resumed_from) -> RunResult:
        d = self._dict()
        return RunResult(
            best_genome=self.best["genome"], best_fitness=self.best["fitness"], best_criteria=self.best["criteria"],
            curve=d["curve"], hall_of_fame=d["hall_of_fame"], generation=self.algorithm.generation,
            n_evaluations=self.n_evaluations, resumed_from=resumed_from,
        )


def _differences(prefix: str, old: dict, new: dict) -> list[str]:
    """``"name: old in the checkpoint, new now"`` for every key whose value differs (lists and
    tuples compare equal)."""
    def plain(value):
        return list(value) if isinstance(value, tuple) else value

    names = sorted(set(old) | set(new))
    return [f"{prefix + '.' if prefix else ''}{name}: {old.get(name)!r} in the checkpoint, {new.get(name)!r} now"
            for name in names if plain(old.get(name)) != plain(new.get(name))]


def _best_row(told: np.ndarray) -> int:
    from baselines.evolution import rank_order

    return int(rank_order(told)[0])
