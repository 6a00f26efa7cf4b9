"""Calibration records: how hard a task is, measured by its references.

``robo-arena calibrate TASK`` (:func:`calibrate`) writes ``results/calibration/<task>.json``
and a plot ``<task>.png``:

* the score and cost of three references on the task as it is (its target, budget and cost
  counter): a **random** policy, the environment's **BBR** (its heuristic policy), both played
  under the learning-cost monitor like any method, and one **learning** method: its committed
  grid records under ``results/published/`` for the task's exact id, or a fresh run of a
  registered method (``--method``);
* a **difficulty curve**: the BBR's score with Gaussian noise on its observations, noise level
  ``sigma`` times each observation's range (:data:`NOISE_LEVELS`), the same knob for every
  environment (for predator_prey the noise reaches the learner's side only; its opponent plays
  as the task's evaluation has it).

Where the BBR cannot drive the task (its settings rule,
:data:`robo_arena.bench.reference_methods.BBR_DRIVES`; today it drives every task), the record
says so: the BBR reference is *not applicable*, with the reason, and so is its difficulty curve;
the other references decide the status.

A task is **proven** when some reference reaches its target: a fixed policy whose monitored run
is solved, or a learning method with at least one solved run record. A task with a record
whose references all miss the target is **unproven**; ``robo-arena list`` and the task's page
say so (:func:`calibration_status`, :func:`page_line`).

The record is validated against ``calibration_schema.json`` when written and when read, and
carries provenance like a run record (:func:`robo_arena.bench.provenance.provenance`).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo.utils import BaseParallelWrapper

from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.provenance import provenance, task_settings
from robo_arena.bench.reference_methods import BBRMethod, bbr_misfit
from robo_arena.bench.tasks import Task, get_task
from robo_arena.errors import UserError

FORMAT = "robo_arena.calibration/1"
REPOSITORY = Path(__file__).resolve().parents[2]
CALIBRATION_DIR = REPOSITORY / "results" / "calibration"
PUBLISHED_DIR = REPOSITORY / "results" / "published"
SCHEMA_FILE = Path(__file__).with_name("calibration_schema.json")
FIXED_POLICIES = ("random", "bbr")

NOISE_LEVELS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.4)
"""The difficulty knob: standard deviation of the noise on the BBR's observations, as a fraction
of each observation entry's range (``high - low`` of its space), clipped to the space."""
QUICK_NOISE_LEVELS = (0.0, 0.1, 0.4)
SEEDS, QUICK_SEEDS = 1, 1  # runs per noise level (a task judged by evaluation: each over its evaluation epochs)
EPISODES, QUICK_EPISODES = 3, 1  # training episodes a reference plays on a task judged in training
FIXED_BUDGET = 120_000
"""Agent-steps a fixed policy plays at most on a task judged in training: one car's whole
episode of race-clean-laps-v0, so a one-car BBR run is never cut short."""
PAGE_MARK = "<!-- calibration line: written by `robo-arena calibrate`, checked by tests/test_calibration.py -->"


# ----------------------------------------------------------------- playing fixed policies
class _NoisyObservations:
    """Gaussian noise of ``sigma`` times the range of a Box space, clipped to it (none at 0)."""

    def __init__(self, sigma: float, low: np.ndarray, high: np.ndarray, rng: np.random.Generator):
        self.sigma, self.low, self.high, self.rng = sigma, low, high, rng

    def __call__(self, obs):
        if self.sigma == 0.0:
            return obs
        obs = np.asarray(obs)
        noisy = obs + self.rng.normal(0.0, self.sigma, obs.shape) * (self.high - self.low)
        return np.clip(noisy, self.low, self.high).astype(obs.dtype)


class _NoisyController:
    """A controller that sees noisy observations: ``act(batch)`` (predator_prey) or
    ``__call__({agent: obs})`` (the other environments); ``reset`` is passed on."""

    def __init__(self, inner, noise: _NoisyObservations):
        self.inner, self.noise = inner, noise

    def reset(self, *args):
        if hasattr(self.inner, "reset"):
            self.inner.reset(*args)

    def act(self, obs):
        return self.inner.act(self.noise(obs))

    def __call__(self, observations: dict) -> dict:
        return self.inner({agent: self.noise(obs) for agent, obs in observations.items()})


class _CalibrationEnv(BaseParallelWrapper):
    """The monitor's environment with noise on the learner's observations, stopping the run at
    the reset after ``stop()`` says so."""

    def __init__(self, env, owner: _CalibrationMonitor):
        super().__init__(env)
        self.owner = owner

    def _noisy(self, observations: dict) -> dict:
        owner = self.owner
        return {agent: owner.noise_for(self, agent)(obs) if owner.monitor.is_learner(agent) else obs
                for agent, obs in observations.items()}

    def reset(self, seed=None, options=None):
        self.owner.check_stop()
        observations, infos = self.env.reset(seed=seed, options=options)
        if self.owner.monitor.task.evaluation:
            self.owner.check_stop()  # an evaluation at this reset that did not solve the task
        return self._noisy(observations), infos

    def step(self, actions):
        observations, *rest = self.env.step(actions)
        return (self._noisy(observations), *rest)


class _CalibrationMonitor:
    """What a fixed policy sees as its monitor: the real monitor's environments and controller
    registration, with observation noise, and a stop once the policy has shown its score (its
    first evaluation, or ``episodes`` training episodes on a task judged in training)."""

    def __init__(self, monitor: LearningCostMonitor, sigma: float, seed: int, episodes: int):
        self.monitor, self.sigma, self.episodes = monitor, sigma, episodes
        self.rng = np.random.default_rng([seed, 7])
        self._noises: dict = {}
        self._bounds = None  # the learner's observation space bounds (for controllers)

    def __getattr__(self, name):
        return getattr(self.monitor, name)

    def noise_for(self, env, agent) -> _NoisyObservations:
        if agent not in self._noises:
            space = env.observation_space(agent)
            self._noises[agent] = _NoisyObservations(self.sigma, space.low, space.high, self.rng)
        return self._noises[agent]

    def make_env(self, **choices):
        env = _CalibrationEnv(self.monitor.make_env(**choices), self)
        learner = next(agent for agent in env.possible_agents if self.monitor.is_learner(agent))
        space = env.observation_space(learner)
        self._bounds = (space.low, space.high)
        return env

    def register_controller(self, source, key=None) -> None:
        evaluations = iter(range(2**31))

        def noisy():
            rng = np.random.default_rng([int(self.rng.integers(2**31)), next(evaluations)])
            return _NoisyController(source(), _NoisyObservations(self.sigma, *self._bounds, rng))

        if self.sigma:  # noisy observations differ at every evaluation: no score is reused
            self.monitor.register_controller(noisy)
        else:
            self.monitor.register_controller(source, key)

    def check_stop(self) -> None:
        record = self.monitor.record
        done = record.evaluations if self.monitor.task.evaluation else record.episodes >= self.episodes
        if done:
            raise TrainingStopped("calibrated")


class RandomPolicy:
    """Uniformly random actions for the learner's agents on any task (the other side of a
    predator_prey task plays its BBR), offered for evaluation as a random controller."""

    name = "random"

    def train(self, task: Task, monitor, seed: int):
        choices = {}
        cars = task.tunable.get("n_cars")
        if cars:  # as many cars as the registered `random` races where the task allows it
            choices["n_cars"] = 8 if 8 in cars else max(cars)
        env = monitor.make_env(**choices)
        rng = np.random.default_rng(seed)
        for agent in env.possible_agents:
            env.action_space(agent).seed(int(rng.integers(2**31)))
        learner = next(agent for agent in env.possible_agents if monitor.is_learner(agent))
        space = env.action_space(learner)
        if task.env_module.endswith("predator_prey_v0"):
            from robo_arena.envs.predator_prey.heuristic import (
                PredatorBBR,
                PreyBBR,
                TeamPolicy,
            )

            config = env.unwrapped.config
            wheels = _RandomWheels(space, np.random.default_rng([seed, 1]))
            monitor.register_controller(lambda: wheels)
            if task.extra.get("role") == "prey":
                policy = TeamPolicy(PredatorBBR(config.rod_fov, config.light_sensors), wheels,
                                    config.n_predators, config.n_prey)
            else:
                policy = TeamPolicy(wheels, PreyBBR(config.rod_fov, config.light_sensors),
                                    config.n_predators, config.n_prey)
        else:
            def policy(observations):
                return {agent: env.action_space(agent).sample() for agent in observations}

            monitor.register_controller(lambda: policy)
        epoch = 0
        while True:  # ends when the monitor raises TrainingStopped
            observations, _ = env.reset(seed=int(rng.integers(2**31)), options={"swap_starts": epoch % 2 == 1}
                                        if task.env_module.endswith("predator_prey_v0") else None)
            if hasattr(policy, "reset"):
                policy.reset()
            while env.agents:
                observations, *_ = env.step(policy({agent: observations[agent] for agent in env.agents}))
            epoch += 1


class _RandomWheels:
    """A batched random controller (``reset(n)``, ``act(obs)``) for predator_prey."""

    def __init__(self, space, rng: np.random.Generator):
        self.space, self.rng = space, rng

    def reset(self, n: int) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return self.rng.uniform(self.space.low, self.space.high, (len(obs), *self.space.shape))


def play_fixed_policy(task: Task, policy: str, seed: int, sigma: float = 0.0, episodes: int = EPISODES) -> dict:
    """One monitored run of a fixed policy (``"bbr"`` or ``"random"``) on ``task``: its score
    (the task's success measure: clean laps, finishers or the evaluation score), whether it
    reached the target and the task's cost it was charged (``cost`` at success, else None;
    ``cost_spent``), with ``sigma`` noise on its observations. It plays until its first
    evaluation, or on a task judged in training ``episodes`` episodes and at most
    :data:`FIXED_BUDGET` agent-steps."""
    method = BBRMethod() if policy == "bbr" else RandomPolicy()
    monitor = LearningCostMonitor(task, budget=None if task.evaluation else min(task.budget, FIXED_BUDGET))
    started = time.perf_counter()
    try:
        method.train(task, _CalibrationMonitor(monitor, sigma, seed, episodes), seed)
    except TrainingStopped:
        pass
    record = monitor.summary()
    solved = bool(record["solved"])
    return {
        "method": policy,
        "kind": "fixed",
        "seed": int(seed),
        "noise": float(sigma),
        "score": float(record["best_progress"]),
        "reached": solved,
        "cost": record["cost_at_success"] if solved else None,
        "cost_spent": record["cost"],
        "agent_steps": record["agent_steps_at_success"] if solved else record["agent_steps"],
        "episodes": record["episodes"],
        "evaluations": len(record["evaluations"]),
        "test_score": record["test_score"],
        "wall_time": time.perf_counter() - started,
    }


# ----------------------------------------------------------------- the learning reference
def _runs_of(task_id: str, published: Path) -> dict[tuple[str, str], list[dict]]:
    """(results file relative to the repository, method) -> the run records of ``task_id``
    (exactly: a variant such as ``[target=1]`` is another task) by a learning method."""
    groups: dict = {}
    for path in sorted(published.glob("*/results.jsonl")):
        for line in path.read_text().splitlines():
            if not line.strip():
                continue
            row = json.loads(line)
            if "study" in row or row.get("task") != task_id or row.get("method") in FIXED_POLICIES:
                continue
            try:
                where = str(path.resolve().relative_to(REPOSITORY))
            except ValueError:
                where = str(path)
            groups.setdefault((where, row["method"]), []).append(row)
    return groups


def _learning_summary(method: str, source: str, rows: list[dict]) -> dict:
    rows = sorted(rows, key=lambda row: row["seed"])
    solved = [row for row in rows if row["solved"] and not row.get("bypassed")]
    scores = [row.get("score") if row.get("score") is not None else row.get("best_progress") or 0.0 for row in rows]
    return {
        "method": method,
        "kind": "learning",
        "source": source,
        "runs": len(rows),
        "solved": len(solved),
        "reached": bool(solved),
        "score": float(max(scores)),
        "median_score": float(statistics.median(scores)),
        "cost": float(statistics.median(row["cost"] for row in solved)) if solved else None,
        "budget": int(rows[0]["budget"]),
        "seeds": [{"seed": row["seed"], "solved": bool(row["solved"]), "cost": row["cost"], "score": score,
                   "agent_steps": row["agent_steps"], "wall_time": row["wall_time"]}
                  for row, score in zip(rows, scores)],
    }


def published_learning_reference(task: Task, published: Path = PUBLISHED_DIR) -> dict | None:
    """The learning method whose committed records of ``task`` reach its target most often
    (then: the lowest median cost of the solved runs, then the best score), or None."""
    groups = [_learning_summary(method, source, rows) for (source, method), rows in _runs_of(task.id, published).items()]
    if not groups:
        return None
    return max(groups, key=lambda g: (g["solved"], -(g["cost"] if g["cost"] is not None else 0), g["score"]))


def run_learning_reference(task: Task, method: str, seed: int = 0, budget: int | None = None) -> dict:
    """A fresh run of registered method ``method`` on ``task``, summarised as a published one."""
    from robo_arena.bench.grid import RunSpec, run_one

    spec = RunSpec(task.id, method, seed, budget=budget)
    spec.check()
    row = run_one(spec)
    return _learning_summary(method, "run by robo-arena calibrate", [row])


# ----------------------------------------------------------------- the record
def difficulty_curve(task: Task, levels=NOISE_LEVELS, seeds: int = SEEDS, episodes: int = 1) -> dict:
    """The BBR's score at each noise level (``seeds`` runs each): after ``episodes`` training
    episodes, or for a task judged by evaluation its first evaluation, after one."""
    played = task
    if task.evaluation:
        played = dataclasses.replace(task, evaluation={**task.evaluation, "every": 1})
    points = []
    for sigma in levels:
        runs = [play_fixed_policy(played, "bbr", seed, sigma, episodes) for seed in range(seeds)]
        scores = [run["score"] for run in runs]
        points.append({"noise": float(sigma), "scores": scores, "mean_score": float(np.mean(scores)),
                       "reached": sum(run["score"] >= task.target for run in runs), "runs": len(runs)})
    return {
        "knob": "observation_noise",
        "description": ("the BBR with Gaussian noise on its observations, standard deviation `noise` times "
                        "each observation's range, clipped to the space; score: the task's success measure "
                        "after " + ("its first evaluation (on the validation seeds)" if task.evaluation
                                    else f"at most {episodes} training episode(s)")),
        "points": points,
    }


def reached_by(record: dict) -> list[str]:
    """Names of the references whose runs reach the record's target (a reference that is not
    applicable reaches nothing)."""
    return [name for name, ref in record["references"].items() if ref is not None and ref.get("reached")]


def not_applicable(policy: str, reason: str) -> dict:
    """The reference of a fixed policy that cannot play the task, and why."""
    return {"method": policy, "kind": "not_applicable", "reason": reason}


def no_difficulty_curve(reason: str) -> dict:
    """The difficulty curve of a task whose BBR cannot play it: recorded as not available."""
    return {"knob": "observation_noise", "available": False,
            "reason": f"the BBR, whose noisy observations the curve measures, cannot play the task: {reason}"}


def calibrate(task_id: str | Task, out: str | Path = CALIBRATION_DIR, quick: bool = False, method: str | None = None,
              budget: int | None = None, published: Path = PUBLISHED_DIR, page: bool | None = None) -> Path:
    """Measure ``task_id``'s references and difficulty curve; write ``<task>.json`` (validated)
    and ``<task>.png`` under ``out`` and (``page``; by default when ``out`` is the repository's
    :data:`CALIBRATION_DIR`, whose records the pages and ``robo-arena list`` read) the
    calibration line of the task's page."""
    task = task_id if isinstance(task_id, Task) else get_task(task_id)
    if method is not None:
        from robo_arena.bench.registry import check_method

        check_method(method, task)
    origin = provenance()  # of the code as the run starts
    timings = {}
    started = time.perf_counter()
    episodes = QUICK_EPISODES if quick else EPISODES
    bbr_reason = bbr_misfit(task)
    references = {name: not_applicable(name, f"the BBR cannot drive the task: {bbr_reason}")
                  if name == "bbr" and bbr_reason else play_fixed_policy(task, name, 0, episodes=episodes)
                  for name in FIXED_POLICIES}
    timings["fixed"] = time.perf_counter() - started
    started = time.perf_counter()
    if method is not None:
        learning = run_learning_reference(task, method, budget=budget)
    else:
        learning = published_learning_reference(task, published)
    references["learning"] = learning
    timings["learning"] = time.perf_counter() - started
    started = time.perf_counter()
    if bbr_reason:
        curve = no_difficulty_curve(bbr_reason)
    else:
        curve = difficulty_curve(task, QUICK_NOISE_LEVELS if quick else NOISE_LEVELS, QUICK_SEEDS if quick else SEEDS)
    timings["difficulty"] = time.perf_counter() - started
    record = build_record(task, references, curve, timings, origin, quick)
    return write_record(task, record, out, page)


def build_record(task: Task, references: dict, curve: dict, timings: dict, origin: dict, quick: bool) -> dict:
    """The validated calibration record of ``task`` from its measured parts."""
    record = {
        "format": FORMAT,
        "task": task.id,
        "task_config": task_settings(task),
        "target": task.target,
        "success": task.success,
        "cost_name": task.cost,
        "budget": task.budget,
        "quick": bool(quick),
        "references": references,
        "difficulty": curve,
        "wall_time": timings,
        "provenance": origin,
    }
    record["reached_by"] = reached_by(record)
    record["status"] = "proven" if record["reached_by"] else "unproven"
    validate(record)
    return record


def write_record(task: Task, record: dict, out: str | Path = CALIBRATION_DIR, page: bool | None = None) -> Path:
    """Write ``<task>.json`` and ``<task>.png`` under ``out`` and (``page``; by default when
    ``out`` is the repository's :data:`CALIBRATION_DIR`) the task page's calibration line."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{task.id}.json"
    path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    plot(record, out / f"{task.id}.png")
    if page is None:
        page = out.resolve() == CALIBRATION_DIR
    if page and task.doc:
        write_page_line(task, record)
    return path


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema

    schema = json.loads(SCHEMA_FILE.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def validate(record: dict) -> None:
    """UserError naming the first place where ``record`` does not fit the schema, or where its
    status disagrees with its references."""
    error = next(iter(sorted(_validator().iter_errors(record), key=lambda e: list(e.path))), None)
    if error is not None:
        where = "/".join(str(part) for part in error.path) or "(top)"
        raise UserError(f"calibration record of {record.get('task')!r}: {where}: {error.message}")
    learning = record["references"]["learning"]
    if learning is not None and learning["reached"] != (learning["solved"] > 0):
        raise UserError(f"calibration record of {record['task']!r}: the learning reference's reached "
                        f"({learning['reached']}) disagrees with its {learning['solved']} solved runs")
    expected = reached_by(record)
    status = "proven" if expected else "unproven"
    if record["reached_by"] != expected or record["status"] != status:
        raise UserError(f"calibration record of {record['task']!r}: status {record['status']!r} (reached by "
                        f"{record['reached_by']}) but its references say {status!r} (reached by {expected})")


def load_record(task_id: str, folder: str | Path | None = None) -> dict | None:
    """The validated calibration record of ``task_id`` in ``folder`` (default
    :data:`CALIBRATION_DIR`), or None if there is none."""
    path = Path(CALIBRATION_DIR if folder is None else folder) / f"{task_id}.json"
    if not path.exists():
        return None
    record = json.loads(path.read_text())
    validate(record)
    return record


def calibration_status(task: Task, folder: str | Path | None = None) -> str:
    """``"proven"`` / ``"unproven"`` (what its record says), ``"stale"`` (a record of another
    configuration of the task: run ``robo-arena calibrate`` again) or ``"uncalibrated"``."""
    record = load_record(task.id, folder)
    if record is None:
        return "uncalibrated"
    if record["task_config"] != task_settings(task):
        return "stale"
    return record["status"]


# ----------------------------------------------------------------- the page line and the plot
def _figure(value) -> str:
    return f"{value:,.0f}" if float(value).is_integer() else f"{value:.3g}"


def _reference_text(name: str, ref: dict, task: Task | None = None) -> str:
    if ref["kind"] == "not_applicable":
        return f"{'BBR' if name == 'bbr' else name} not applicable ({ref['reason']})"
    if ref["kind"] == "learning":
        reach = (f"{ref['solved']}/{ref['runs']} runs reach it, median cost {_figure(ref['cost'])}"
                 if ref["reached"] else f"0/{ref['runs']} runs reach it")
        return f"{ref['method']} (learning, `{ref['source']}`): best score {_figure(ref['score'])}, {reach}"
    label = "BBR" if name == "bbr" else name
    cost = f", cost {_figure(ref['cost'])}" if ref["reached"] else ""
    return f"{label} {_figure(ref['score'])}{cost}"


def _label(name: str, record: dict) -> str:
    ref = record["references"][name]
    return "the BBR" if name == "bbr" else (f"{ref['method']} (learning)" if name == "learning" else name)


def page_line(record: dict) -> str:
    """The task page's calibration line, from its record (the references by name, as the
    record's JSON has them, so the line is the same from a record measured or read back)."""
    refs = record["references"]
    parts = [_reference_text(name, ref) for name, ref in sorted(refs.items()) if ref is not None]
    if refs.get("learning") is None:
        parts.append("no learning reference")
    target = _figure(record["target"])
    status = (f"**proven**: the target {target} is reached by "
              + " and ".join(_label(name, record) for name in record["reached_by"])
              if record["reached_by"] else f"**unproven**: no reference reaches the target {target}")
    return (f"**Calibration** (`results/calibration/{record['task']}.json`, `robo-arena calibrate "
            f"{record['task']}`): {status}. Scores ({record['cost_name']} charged): {'; '.join(parts)}.")


def write_page_line(task: Task, record: dict, repository: Path = REPOSITORY) -> Path:
    """Put the calibration line (after :data:`PAGE_MARK`) into the task's page; a page without
    the mark gets it after its title."""
    path = repository / task.doc
    lines = path.read_text().splitlines()
    block = [PAGE_MARK, page_line(record)]
    if PAGE_MARK in lines:
        at = lines.index(PAGE_MARK)
        lines[at:at + 2] = block
    else:
        lines[1:1] = ["", *block]
    path.write_text("\n".join(lines) + "\n")
    return path


def page_line_of(task: Task, repository: Path = REPOSITORY) -> str | None:
    """The calibration line on the task's page as it stands, or None."""
    lines = (repository / task.doc).read_text().splitlines()
    if PAGE_MARK not in lines:
        return None
    at = lines.index(PAGE_MARK)
    return lines[at + 1] if at + 1 < len(lines) else ""


def plot(record: dict, path: Path) -> Path:
    """Two panels: each reference's score against the target (its cost written on it), and the
    difficulty curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = record["target"]
    refs = [(name, ref) for name, ref in record["references"].items() if ref is not None and "score" in ref]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    names = ["BBR" if n == "bbr" else (ref["method"] if n == "learning" else n) for n, ref in refs]
    scores = [ref["score"] for _, ref in refs]
    bars = left.bar(names, scores, color=["#2a7" if ref["reached"] else "#bbb" for _, ref in refs])
    for bar, (_, ref) in zip(bars, refs):
        text = (f"cost {_figure(ref['cost'])}" if ref["reached"] else "misses") + (
            f"\n{ref['solved']}/{ref['runs']} runs" if ref["kind"] == "learning" else "")
        left.annotate(text, (bar.get_x() + bar.get_width() / 2, bar.get_height()), ha="center", va="bottom",
                      fontsize=8)
    left.axhline(target, color="#c33", linestyle="--", label=f"target {_figure(target)}")
    left.set_ylabel("score (success measure)")
    left.set_title(f"{record['task']}: references ({record['status']})", fontsize=10)
    left.legend(fontsize=8, loc="lower right")
    left.set_ylim(0, max([target, *scores]) * 1.25 or 1)
    if record["difficulty"].get("available", True) is False:
        right.text(0.5, 0.5, "difficulty curve not available:\n" + record["difficulty"]["reason"].replace(": ", ":\n", 1),
                   ha="center", va="center", wrap=True, fontsize=8, transform=right.transAxes)
        right.set_axis_off()
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        return path
    points = record["difficulty"]["points"]
    noise = [p["noise"] for p in points]
    right.plot(noise, [p["mean_score"] for p in points], marker="o", color="#27a", label="BBR, mean")
    for p in points:
        right.scatter([p["noise"]] * len(p["scores"]), p["scores"], color="#27a", alpha=0.35, s=12)
    right.axhline(target, color="#c33", linestyle="--", label="target")
    right.set_xlabel("observation noise (fraction of each observation's range)")
    right.set_ylabel("score")
    right.set_title("difficulty: the BBR with noisy observations", fontsize=10)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def summary(record: dict) -> dict[str, Any]:
    """A few figures for the command line's output."""
    return {"status": record["status"], "reached_by": record["reached_by"],
            "wall_time": {k: round(v, 1) for k, v in record["wall_time"].items()}}
