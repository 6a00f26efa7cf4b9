"""Every throughput goal of issue 25 as a ratio, in one interleaved run; writes a JSON and a table.

Run: ``python benchmarks/suite.py [--quick] [--steps 600] [--repeats 5] [--no-write]``

Each figure is set up once (environment built, actions recorded or drawn before the clock
starts) and then timed in rounds: every round times every figure once, in the same order, so
a load spike on this shared machine hits all figures alike; a figure is the median of its
rounds. Figures, in agent-steps per second (environment time only):

* race_v0 8 cars and 1 car, torcs sensors (the default), ``driving`` (the BBR driver's actions
  recorded on ``circuit`` and replayed, ghost cars so that all keep racing) and ``random``
  (uniform actions, resetting whenever the episode ends); 8 cars also with the numpy kernels
  (``ROBO_ARENA_NUMBA=0``'s path), for the compiled kernels' own ratio;
* predator_prey_v0 1v1 and 4v4, rover_v0 and phototaxis_v0 (1 robot), BBR actions replayed;
* MPE ``simple_tag_v4`` (mpe2; 4 agents, random actions, 25-cycle episodes), the peer of all
  the above;
* the batched race (``race_v0.batch_env(n_races=128)`` of 8 colliding cars, torcs sensors, every
  car observed each step; and with ghost cars) against VMAS ``navigation`` (CPU, 128
  environments of 8 agents, random actions);
* a scaling table: the batched race's microseconds per car-step from 1 to 128 races of 8
  cars (8 to 1,024 cars) and 1 to 256 races of 1 car;
* (in rounds of their own after those, so that no worker process is alive beside the figures
  above) the executors: an 80-genome generation of ``benchmarks/evolution_speed.py`` (10 races of 8
  driving cars, torcs sensors) through ``evaluate_population`` on the process pool and on a
  local Dask cluster of 2 workers, against the serial executor, in genomes per second (wall
  time; each executor started and warmed up before the clock starts). Each worker's peak RSS
  is printed. The ratio needs 2 otherwise idle cores: on a loaded machine it is low;
* PPO: the harness's ``ppo`` path (``PPO_DEFAULTS["race_v0"]``: 2 race_v0 copies of 8 cars
  through ``ParallelEnvVecEnv``, MaskedPPO) against the same PPO on a trivial env with the same
  spaces behind the same adapter (and on a VecEnv of plain arrays, PPO's cost alone), in live
  agent-steps per second of this process's CPU time (one torch thread), one rollout and its
  update a round (``--quick``: rollouts of 64 steps instead of 256; ``benchmarks/ppo_throughput.py``
  is the longer measurement); the full run also
  times PPO on a replay of two recorded rollouts of that race (the env and adapter costing
  nothing: the most a faster race_v0 step could give the ``ppo`` path).

Every figure is printed with ``uptime``'s load average before and after the run.

Without mpe2 or VMAS (``pip install mpe2 vmas``; VMAS needs torch) the absolute rates are
printed and the ratio is marked missing. The full run writes ``results/benchmarks/suite.json``
and ``docs/performance.md`` (machine, date, tables); ``--quick`` (about a minute) prints only.
"""

from __future__ import annotations

import argparse
import datetime
import functools
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import race_bbr_drive, random_pool, recorded_pool, time_actions  # noqa: E402

from baselines.bbr.race import RaceBBR  # noqa: E402
from robo_arena import phototaxis_v0, predator_prey_v0, race_v0, rover_v0  # noqa: E402
from robo_arena.sim import compiled  # noqa: E402

JSON_PATH = ROOT / "results" / "benchmarks" / "suite.json"
DOC_PATH = ROOT / "docs" / "performance.md"
FIGURE_PATH = ROOT / "docs" / "performance_scaling.png"


# ---------------------------------------------------------------------- figures
def _race_driving(n_cars: int, steps: int):
    env, recorded = race_bbr_drive(n_cars, steps)
    return lambda: time_actions(env, 0, recorded)


def _race_random(n_cars: int, steps: int):
    env = race_v0.parallel_env(n_cars=n_cars)
    pool = random_pool(env, steps, 0)
    return lambda: time_actions(env, 0, pool)


def _numpy_kernels(timer):
    def run():
        with compiled.use_compiled(False):
            return timer()
    return run


def _bbr_replay(env, policy, steps: int):
    pool = recorded_pool(env, policy, steps, 0)
    return lambda: time_actions(env, 0, pool)


def _predator_prey(n: int, steps: int):
    from baselines.bbr.predator_prey import TeamPolicy

    env = predator_prey_v0.parallel_env(n_predators=n, n_prey=n, arena="obstacles")
    return _bbr_replay(env, TeamPolicy.for_env(env), steps)


def _rover(steps: int):
    from baselines.bbr.rover import RoverBBR

    env = rover_v0.parallel_env(n_rovers=1)
    return _bbr_replay(env, RoverBBR.for_env(env), steps)


def _phototaxis(steps: int):
    from baselines.bbr.phototaxis import PhototaxisBBR

    env = phototaxis_v0.parallel_env(n_robots=1)
    return _bbr_replay(env, PhototaxisBBR.for_env(env), steps)


def _mpe(steps: int):
    try:
        from mpe2 import simple_tag_v4
    except ImportError:
        return None
    env = simple_tag_v4.parallel_env(max_cycles=25, continuous_actions=False)
    pool = random_pool(env, steps, 0)
    return lambda: time_actions(env, 0, pool)


@functools.lru_cache(maxsize=None)
def _bbr_controls(n_cars: int, steps: int, collisions: bool) -> np.ndarray:
    """(steps, n_cars, 4) controls of the BBR driver, recorded from one race of ``n_cars`` cars
    on ``circuit`` (zeros for cars that have left it)."""
    env = race_v0.parallel_env(n_cars=n_cars, car_collisions=collisions, max_laps=1000, max_steps=10 * steps)
    driver = RaceBBR.for_env(env)
    observations, _ = env.reset(seed=0)
    recorded = np.zeros((steps, n_cars, 4))
    for step in range(steps):
        if not env.agents:
            break
        actions = driver({agent: observations[agent] for agent in env.agents})
        for agent, action in actions.items():
            recorded[step, env.agent_index[agent], :3] = action
        observations, *_ = env.step(actions)
    return recorded


def _batched_race(n_races: int, n_cars: int, steps: int, collisions: bool = True):
    """Agent-steps/s of ``race_v0.batch_env(n_races)`` (torcs sensors): every race replays the BBR
    driver's controls of one race (so all races drive, as a batch under one policy does), and
    every car is stepped and observed each step; live cars are counted."""
    sim = race_v0.batch_env(n_races, n_cars=n_cars, car_collisions=collisions)
    controls = np.tile(_bbr_controls(n_cars, steps, collisions), (1, n_races, 1))

    def run():
        sim.reset(np.random.default_rng(0))
        agent_steps = 0
        start = time.perf_counter()
        for action in controls:
            agent_steps += int(sim.alive.sum())
            sim.step(action)
            sim.observe()
        return agent_steps / (time.perf_counter() - start)
    return run


class _Closers(list):
    """What the figures started (executors) and must shut down after the rounds."""

    def close(self) -> None:
        while self:
            self.pop()()


CLOSERS = _Closers()
WORKER_RSS: dict[str, list[float]] = {}  # executor figure -> peak RSS (MB) of each worker


def _generation(kind: str, steps: int, workers: int = 2):
    """Genomes/s of an 80-genome generation on executor ``kind`` (serial, process, dask)."""
    from evolution_speed import genomes_that_drive

    from baselines.evaluation.race import RaceEvaluator
    from baselines.evaluation.runner import evaluate_population
    from robo_arena.bench.executors import make_executor, worker_peak_rss

    if kind == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            return None
    evaluator = RaceEvaluator(k=8, sensors="torcs", actions="torcs", car_collisions=False, max_steps=steps,
                              max_laps=100, stall_steps=0)
    genomes = genomes_that_drive(evaluator, 80, np.random.default_rng(0))
    executor = make_executor(kind, None if kind == "serial" else workers)
    CLOSERS.append(executor.shutdown)
    evaluate_population(evaluator, genomes, 0, executor)  # workers started, imports done, tables read
    name = f"executor {kind}, 80 genomes"

    def run():
        start = time.perf_counter()
        evaluate_population(evaluator, genomes, 1, executor)
        rate = len(genomes) / (time.perf_counter() - start)
        WORKER_RSS[name] = worker_peak_rss(executor)
        return rate
    return run


def _ppo(variant: str, n_steps: int | None = None):
    """Live agent-steps per CPU second of PPO_DEFAULTS["race_v0"]'s PPO on ``variant``: "race"
    (race_v0 copies behind ParallelEnvVecEnv, the ``ppo`` method's path), "trivial" (a trivial
    env of the same spaces behind the same adapter) or "arrays" (a VecEnv of plain arrays)."""
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError:
        return None
    from ppo_throughput import Measured, ReplayVecEnv, TrivialEnv, TrivialVecEnv, record_race

    from baselines.ppo.config import default_config
    from baselines.ppo.train import make_vec_env
    from baselines.ppo.vec_env import ParallelEnvVecEnv

    config = default_config("race_v0").replace(progress_bar=False)
    if n_steps is not None:
        config = config.replace(n_steps=n_steps)
    if variant == "race":
        vec_env = make_vec_env("race_v0", config)
    elif variant == "replay":
        vec_env = ReplayVecEnv(record_race(config, 2))
    else:
        probe = race_v0.parallel_env(**config.env_kwargs)
        n_cars, max_steps = len(probe.possible_agents), config.env_kwargs.get("max_steps", 3000)
        spaces = probe.observation_space("car_0"), probe.action_space("car_0")
        if variant == "trivial":
            vec_env = ParallelEnvVecEnv([lambda: TrivialEnv(n_cars, *spaces, max_steps) for _ in range(config.n_envs)])
        else:
            vec_env = TrivialVecEnv(config.n_envs * n_cars, *spaces, max_steps)
    measured = Measured(vec_env, config)
    CLOSERS.append(vec_env.close)

    def run():
        measured.round()
        last = measured.rounds[-1]
        return last["live"] / last["cpu"]
    return run


def _vmas(n_envs: int, n_agents: int, steps: int):
    try:
        import torch
        import vmas
    except ImportError:
        return None
    torch.set_num_threads(1)  # as the environments here: one core each (torch's pool would fight the load)
    env = vmas.make_env("navigation", num_envs=n_envs, device="cpu", continuous_actions=True, n_agents=n_agents, seed=0)
    generator = torch.Generator().manual_seed(0)
    actions = [[torch.rand((n_envs, 2), generator=generator) * 2 - 1 for _ in range(n_agents)] for _ in range(steps)]

    def run():
        env.reset()
        start = time.perf_counter()
        for action in actions:
            env.step(action)
        return n_envs * n_agents * len(actions) / (time.perf_counter() - start)
    return run


# ---------------------------------------------------------------------- run
def _figures(quick: bool, steps: int) -> dict:
    """name -> timer (None where the peer is not installed)."""
    batch_steps = max(30, steps // 6)
    figures = {
        "MPE simple_tag_v4 (4 agents, random)": _mpe(steps),
        "race_v0 8 cars, driving": _race_driving(8, steps),
        "race_v0 8 cars, random": _race_random(8, steps),
        "race_v0 8 cars, driving, numpy kernels": _numpy_kernels(_race_driving(8, steps)),
        "race_v0 1 car, driving": _race_driving(1, steps),
        "race_v0 1 car, random": _race_random(1, steps),
        "predator_prey_v0 1v1, bbr": _predator_prey(1, steps),
        "predator_prey_v0 4v4, bbr": _predator_prey(4, steps),
        "rover_v0 1 robot, bbr": _rover(steps),
        "phototaxis_v0 1 robot, bbr": _phototaxis(steps),
        "VMAS navigation 128 x 8 (CPU, random)": _vmas(128, 8, batch_steps),
        "batched race 128 x 8, colliding": _batched_race(128, 8, batch_steps),
        "batched race 128 x 8, ghost cars": _batched_race(128, 8, batch_steps, collisions=False),
    }
    return figures


def _executor_figures(quick: bool) -> dict:
    """The executors' figures, set up (workers started) only when their rounds come."""
    steps = 150 if quick else 600
    return {f"executor {kind}, 80 genomes": _generation(kind, steps) for kind in ("serial", "process", "dask")}


def _ppo_figures(quick: bool) -> dict:
    n_steps = 64 if quick else None  # quick: rollouts of 64 steps a slot, a quarter of the default's
    return {name: _ppo(variant, n_steps) for variant, name in PPO_FIGURES.items() if variant != "replay" or not quick}


PPO_FIGURES = {  # _ppo variant -> figure
    "race": "PPO ppo path, race_v0 2 x 8 cars (cpu)",
    "trivial": "PPO trivial env, same adapter (cpu)",
    "arrays": "PPO trivial arrays (cpu)",
    "replay": "PPO ppo path, race replayed, env free (cpu)",  # full run only: the bound of a faster env
}


GOALS = [  # (figure, peer, goal ratio)
    ("race_v0 8 cars, driving", "MPE simple_tag_v4 (4 agents, random)", 5.0),
    ("race_v0 8 cars, random", "MPE simple_tag_v4 (4 agents, random)", 5.0),
    ("race_v0 1 car, driving", "MPE simple_tag_v4 (4 agents, random)", 1.0),
    ("race_v0 1 car, random", "MPE simple_tag_v4 (4 agents, random)", 1.0),
    ("predator_prey_v0 1v1, bbr", "MPE simple_tag_v4 (4 agents, random)", 2.0),
    ("predator_prey_v0 4v4, bbr", "MPE simple_tag_v4 (4 agents, random)", 2.0),
    ("rover_v0 1 robot, bbr", "MPE simple_tag_v4 (4 agents, random)", 2.0),
    ("phototaxis_v0 1 robot, bbr", "MPE simple_tag_v4 (4 agents, random)", 2.0),
    ("batched race 128 x 8, colliding", "VMAS navigation 128 x 8 (CPU, random)", 3.0),
    ("batched race 128 x 8, ghost cars", "VMAS navigation 128 x 8 (CPU, random)", 4.0),
    ("race_v0 8 cars, driving", "race_v0 8 cars, driving, numpy kernels", None),
    ("executor process, 80 genomes", "executor serial, 80 genomes", 1.7),
    ("executor dask, 80 genomes", "executor serial, 80 genomes", 1.7),
    (PPO_FIGURES["race"], PPO_FIGURES["trivial"], 0.8),
    (PPO_FIGURES["race"], PPO_FIGURES["arrays"], None),
    (PPO_FIGURES["replay"], PPO_FIGURES["trivial"], None),
]


def _rounds(timers: dict, repeats: int) -> dict:
    rates = {name: [] for name, timer in timers.items() if timer is not None}
    for round_index in range(repeats):
        for name in rates:
            rates[name].append(timers[name]())
        print(f"  round {round_index + 1}/{repeats} done", flush=True)
    return {name: statistics.median(values) for name, values in rates.items()}


def _scaling(quick: bool, steps: int) -> list[dict]:
    """Microseconds per car-step (step + observe) of batches of 8-car and 1-car races."""
    rows = []
    shapes = [(1, 8), (16, 8), (128, 8), (1, 1), (256, 1)] if quick else \
        [(1, 8), (4, 8), (16, 8), (64, 8), (128, 8), (1, 1), (16, 1), (64, 1), (256, 1), (256, 4)]
    timers = {shape: _batched_race(*shape, steps=max(20, steps // 10)) for shape in shapes}
    rates = _rounds({f"{r} x {k}": timers[(r, k)] for r, k in shapes}, 3)
    for r, k in shapes:
        rate = rates[f"{r} x {k}"]
        rows.append({"races": r, "cars_per_race": k, "cars": r * k, "agent_steps_per_s": rate, "us_per_car_step": 1e6 / rate})
    return rows


def _plot_scaling(scaling: list[dict], path: Path) -> None:
    """Agent-steps/s and microseconds per car-step against the number of cars, one line per
    race size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (rate_axis, cost_axis) = plt.subplots(1, 2, figsize=(9, 3.6))
    for k in sorted({row["cars_per_race"] for row in scaling}):
        rows = sorted((row for row in scaling if row["cars_per_race"] == k), key=lambda row: row["cars"])
        cars = [row["cars"] for row in rows]
        label = f"{k} car{'s' if k > 1 else ''} a race"
        rate_axis.plot(cars, [row["agent_steps_per_s"] for row in rows], "o-", label=label)
        cost_axis.plot(cars, [row["us_per_car_step"] for row in rows], "o-", label=label)
    for axis, title in ((rate_axis, "agent-steps/s"), (cost_axis, "us per car-step")):
        axis.set_xscale("log", base=2)
        axis.set_yscale("log")
        axis.set_xlabel("cars in the batch (races x cars a race)")
        axis.set_title(title)
        axis.grid(True, which="both", alpha=0.3)
    rate_axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def _machine() -> str:
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, " \
           f"Python {platform.python_version()}, numpy {np.__version__}, " \
           f"numba {'on' if compiled.enabled() else 'off'}"


def _markdown(result: dict) -> str:
    lines = [
        "# Performance",
        "",
        "Throughput of the environments against MPE and VMAS, written by `python benchmarks/suite.py`",
        "(which also writes `results/benchmarks/suite.json`). Every figure is the median of interleaved",
        "rounds of one run: compare the ratios, not the absolute figures, across runs and machines.",
        "",
        f"Machine: {result['machine']}. Date: {result['date']}. Rounds: {result['repeats']}, "
        f"{result['steps']} steps a figure. Load average (1, 5, 15 min) before the rounds "
        f"{result['load']['before']}, after {result['load']['after']}."
        f"{' ' + result['note'] if result.get('note') else ''}",
        "",
        "Rates are agent-steps per second of environment time only, but the executors' (genomes per",
        "second of an 80-genome generation, wall time) and PPO's (live agent-steps per second of the",
        "process's CPU time, training included).",
        "",
        "## Goals (issue 25)",
        "",
        "| figure | rate | against | its rate | ratio | goal |",
        "|---|---:|---|---:|---:|---:|",
    ]
    for goal in result["goals"]:
        peer = goal["peer_rate"]
        ratio = "peer missing" if goal["ratio"] is None else f"{goal['ratio']:.2f}x"
        target = "" if goal["goal"] is None else f">= {goal['goal']:g}x"
        lines.append(f"| {goal['figure']} | {_rate(goal['rate'])} | {goal['peer']} | "
                     f"{'-' if peer is None else _rate(peer)} | {ratio} | {target} |")
    lines += [
        "",
        "## Scaling of the batched race",
        "",
        "`race_v0.batch_env(n_races=R)` of k colliding cars a race, torcs sensors, every car stepped and",
        "observed each step. The opponent sensor pairs the cars of each race (R x k x k), so the cost",
        "per car stays flat as races are added.",
        "",
        "| races | cars a race | cars | agent-steps/s | us per car-step |",
        "|---:|---:|---:|---:|---:|",
    ]
    for row in result["scaling"]:
        lines.append(f"| {row['races']} | {row['cars_per_race']} | {row['cars']} | {row['agent_steps_per_s']:,.0f} | "
                     f"{row['us_per_car_step']:.1f} |")
    lines += ["", f"![agent-steps/s and cost per car-step against the cars of the batch]({FIGURE_PATH.name})"]
    lines += [
        "",
        "## Executors and worker memory",
        "",
        "An 80-genome generation (10 races of 8 driving cars, torcs sensors, the genomes of",
        "`benchmarks/evolution_speed.py`) through `evaluate_population`, as `run_evolution` runs it:",
        "one chunk of races a worker, 2 workers. The culling tables are read from the machine's file",
        "cache (`ROBO_ARENA_CACHE`, see `docs/distributed.md`), so no worker builds them; every worker",
        "runs one numeric thread. Peak RSS per worker (MB):",
        "",
    ]
    for name, peaks in result.get("worker_rss_mb", {}).items():
        lines.append(f"* {name}: {', '.join(f'{mb:.0f}' for mb in peaks) or 'n/a'}")
    lines += [
        "",
        "The ratio to serial needs two otherwise idle cores; `python benchmarks/evolution_speed.py",
        "--no-paths` prints it with each worker's CPU time, which tells the ratio the work would give",
        "with a core for every process, and the load average.",
        "",
        "## PPO's default path",
        "",
        "The harness's `ppo` method trains `PPO_DEFAULTS[\"race_v0\"]`: 2 race_v0 copies of 8 cars",
        "through `ParallelEnvVecEnv`, MaskedPPO, one torch thread. Its rate is set by three costs:",
        "PPO's own work per row, the rows of cars that have crashed and wait for their copy's last car",
        "(PPO pays their forward passes but learns nothing from them), and race_v0's step. The",
        "figure `PPO ppo path, race replayed, env free` replays recorded rollouts of that race, so",
        "only the first two remain: its ratio to the trivial env is the most a faster race_v0 step or",
        "adapter could give this layout, and what separates it from the `ppo` path's ratio is the",
        "env's own cost. Car restarts and batched races (`ppo-batched`, `docs/baselines/ppo.md`) remove",
        "the waiting rows, but they change what PPO learns for a seed, so the `ppo` method keeps its",
        "published layout.",
        "",
        *[line for budget in ppo_env_budget(result["rates"]) for line in (budget, "")],
        "## Compiled kernels",
        "",
        "The per-car numeric work of the race step (rays over the culling table, the tyre model, the",
        "track projection, the opponent sensors) runs in numba kernels (`robo_arena/envs/race/kernels.py`,",
        "`robo_arena/sim/raycast_kernels.py`) that give the numpy reference's floats bit for bit",
        "(`tests/test_race_kernels.py`). `ROBO_ARENA_NUMBA=0` selects the numpy path; where numba cannot",
        "be imported the numpy path runs and a warning says so once. The kernels compile on first use",
        "and are cached next to their modules (`cache=True`), so only the first process pays the compile;",
        "`python benchmarks/numba_compile_time.py` measures both costs (compiling, loading from the cache).",
        "",
    ]
    return "\n".join(lines)


def ppo_env_budget(rates: dict) -> list[str]:
    """What the PPO figures say of the env's cost (empty without the race, replay and trivial
    figures): CPU microseconds per live agent-step of the ``ppo`` path, of its replay (PPO's own
    work on the race's rows, waiting rows included) and of the trivial env, the env and adapter's
    share (race - replay), and the most they may cost for 0.8 of the trivial env."""
    race, replay, trivial = (rates.get(PPO_FIGURES[key]) for key in ("race", "replay", "trivial"))
    if not (race and replay and trivial):
        return []
    us = {name: 1e6 / rate for name, rate in (("race", race), ("replay", replay), ("trivial", trivial))}
    allowed = 1e6 / (0.8 * trivial) - us["replay"]
    return [
        f"Per live agent-step (CPU): the `ppo` path {us['race']:.0f} us, its replay {us['replay']:.0f} us, the trivial "
        f"env {us['trivial']:.0f} us; so race_v0's step and the adapter cost {us['race'] - us['replay']:.0f} us a live "
        f"agent-step, and 0.8 of the trivial env leaves them at most {allowed:.0f} us "
        f"({(us['race'] - us['replay']) / allowed:.1f} times less than now)." if allowed > 0 else
        f"Per live agent-step (CPU): the `ppo` path {us['race']:.0f} us, its replay {us['replay']:.0f} us, the trivial "
        f"env {us['trivial']:.0f} us: even an env that cost nothing would stay below 0.8 of the trivial env.",
    ]


def _rate(rate: float) -> str:
    """A rate for a table: whole numbers, or two decimals below 100 (genomes/s)."""
    return f"{rate:,.0f}" if rate >= 100 else f"{rate:.2f}"


def _load() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short smoke run (about a minute); prints only")
    parser.add_argument("--steps", type=int, default=None, help="environment steps per timed run")
    parser.add_argument("--repeats", type=int, default=None, help="interleaved rounds (median)")
    parser.add_argument("--no-write", action="store_true", help="print only, write neither JSON nor docs")
    parser.add_argument("--note", default="", help="a line for the docs page (e.g. the machine's load)")
    args = parser.parse_args()
    steps = args.steps or (100 if args.quick else 500)
    repeats = args.repeats or (2 if args.quick else 5)
    print(f"numba kernels: {'on' if compiled.enabled() else 'off'}; setting up figures ...", flush=True)
    timers = _figures(args.quick, steps)
    for name, timer in timers.items():
        if timer is None:
            print(f"{name}: peer not installed (pip install mpe2 vmas) - its ratios are missing")
    load_before = _load()
    rates = _rounds(timers, repeats)
    for group, make in (("executors", _executor_figures), ("PPO", _ppo_figures)):
        # each group in rounds of its own, so that no worker or model is alive beside the others
        print(f"{group}: setting up ...", flush=True)
        try:
            group_timers = make(args.quick)
            timers.update(group_timers)
            rates.update(_rounds(group_timers, repeats))
        finally:
            CLOSERS.close()
    load_after = _load()
    print(f"load average (1, 5, 15 min): before {load_before}, after {load_after}")
    for name, peaks in WORKER_RSS.items():
        print(f"{name}: peak RSS per {'process' if 'serial' in name else 'worker'} "
              f"{', '.join(f'{mb:.0f}' for mb in peaks) or 'n/a'} MB")
    goals = []
    for figure, peer, target in GOALS:
        rate, peer_rate = rates.get(figure), rates.get(peer)
        if rate is None:
            if figure in timers:
                print(f"{figure}: not measured (needs {'dask.distributed' if 'dask' in figure else 'stable-baselines3'})")
            continue
        ratio = None if peer_rate is None else rate / peer_rate
        goals.append({"figure": figure, "rate": rate, "peer": peer, "peer_rate": peer_rate, "ratio": ratio, "goal": target})
        shown = "peer missing" if ratio is None else f"x{ratio:.2f}"
        print(f"{figure:42s} {_rate(rate):>12s}   vs {peer:42s} {shown}" + ("" if target is None else f"   (goal x{target:g})"))
    for line in ppo_env_budget(rates):
        print(line)
    print("scaling ...", flush=True)
    scaling = _scaling(args.quick, steps)
    for row in scaling:
        print(f"  {row['races']:4d} races x {row['cars_per_race']:2d} cars: {row['agent_steps_per_s']:10,.0f} agent-steps/s, "
              f"{row['us_per_car_step']:6.1f} us per car-step")
    result = {"machine": _machine(), "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
              "steps": steps, "repeats": repeats, "note": args.note, "rates": rates, "goals": goals, "scaling": scaling,
              "load": {"before": load_before, "after": load_after}, "worker_rss_mb": WORKER_RSS}
    if args.quick or args.no_write:
        return
    JSON_PATH.parent.mkdir(parents=True, exist_ok=True)
    JSON_PATH.write_text(json.dumps(result, indent=2) + "\n")
    DOC_PATH.write_text(_markdown(result))
    _plot_scaling(scaling, FIGURE_PATH)
    print(f"wrote {JSON_PATH.relative_to(ROOT)}, {DOC_PATH.relative_to(ROOT)} and {FIGURE_PATH.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
