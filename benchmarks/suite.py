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
  cars (8 to 1,024 cars) and 1 to 256 races of 1 car.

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
        "(which also writes `results/benchmarks/suite.json`). Every figure is environment time only, in",
        "agent-steps per second, the median of interleaved rounds of one run: compare the ratios, not the",
        "absolute figures, across runs and machines.",
        "",
        f"Machine: {result['machine']}. Date: {result['date']}. Rounds: {result['repeats']}, "
        f"{result['steps']} steps a figure.{' ' + result['note'] if result.get('note') else ''}",
        "",
        "## Goals (issue 25)",
        "",
        "| figure | agent-steps/s | against | its agent-steps/s | ratio | goal |",
        "|---|---:|---|---:|---:|---:|",
    ]
    for goal in result["goals"]:
        peer = goal["peer_rate"]
        ratio = "peer missing" if goal["ratio"] is None else f"{goal['ratio']:.2f}x"
        target = "" if goal["goal"] is None else f">= {goal['goal']:g}x"
        lines.append(f"| {goal['figure']} | {goal['rate']:,.0f} | {goal['peer']} | "
                     f"{'-' if peer is None else f'{peer:,.0f}'} | {ratio} | {target} |")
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
    rates = _rounds(timers, repeats)
    goals = []
    for figure, peer, target in GOALS:
        rate, peer_rate = rates[figure], rates.get(peer)
        ratio = None if peer_rate is None else rate / peer_rate
        goals.append({"figure": figure, "rate": rate, "peer": peer, "peer_rate": peer_rate, "ratio": ratio, "goal": target})
        shown = "peer missing" if ratio is None else f"x{ratio:.2f}"
        print(f"{figure:42s} {rate:12,.0f}   vs {peer:42s} {shown}" + ("" if target is None else f"   (goal x{target:g})"))
    print("scaling ...", flush=True)
    scaling = _scaling(args.quick, steps)
    for row in scaling:
        print(f"  {row['races']:4d} races x {row['cars_per_race']:2d} cars: {row['agent_steps_per_s']:10,.0f} agent-steps/s, "
              f"{row['us_per_car_step']:6.1f} us per car-step")
    result = {"machine": _machine(), "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
              "steps": steps, "repeats": repeats, "note": args.note, "rates": rates, "goals": goals, "scaling": scaling}
    if args.quick or args.no_write:
        return
    JSON_PATH.parent.mkdir(parents=True, exist_ok=True)
    JSON_PATH.write_text(json.dumps(result, indent=2) + "\n")
    DOC_PATH.write_text(_markdown(result))
    _plot_scaling(scaling, FIGURE_PATH)
    print(f"wrote {JSON_PATH.relative_to(ROOT)}, {DOC_PATH.relative_to(ROOT)} and {FIGURE_PATH.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
