"""rover_v0 and phototaxis_v0 (1 robot, the BBR's actions replayed) against MPE simple_tag_v4, with
the compiled kernels and with the numpy reference, in interleaved rounds of one process.

Run: ``python benchmarks/robot_env_speed.py [--steps 300] [--rounds 5] [--compile-time]``

Each figure is agent-steps per second of environment time only (``timing.time_actions``: the
actions are recorded beforehand and replayed from the same seed, resetting whenever an episode
ends), the median of ``--rounds`` rounds that time every figure in turn; the ratios to MPE are
what ``benchmarks/suite.py`` reports for these two environments. ``--compile-time`` also times
a fresh process that steps both environments once, with numba's cache in an empty folder
(every kernel compiled) and again with that folder filled (the kernels loaded), against
``ROBO_ARENA_NUMBA=0``. This machine may be shared: compare the figures of one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import random_pool, recorded_pool, time_actions  # noqa: E402

from robo_arena import phototaxis_v0, rover_v0  # noqa: E402
from robo_arena.sim import compiled  # noqa: E402

FIRST_STEPS = """
import time
start = time.perf_counter()
import numpy as np
from robo_arena import phototaxis_v0, rover_v0
for env in (rover_v0.parallel_env(n_rovers=2), phototaxis_v0.parallel_env(n_robots=2)):
    env.reset(seed=0)
    env.step({agent: np.ones(env.action_space(agent).shape, np.float32) for agent in env.agents})
print(time.perf_counter() - start)
"""


def _timers(steps: int) -> dict:
    from baselines.bbr.phototaxis import PhototaxisBBR
    from baselines.bbr.rover import RoverBBR

    rover = rover_v0.parallel_env(n_rovers=1)
    rover_pool = recorded_pool(rover, RoverBBR.for_env(rover), steps, 0)
    photo = phototaxis_v0.parallel_env(n_robots=1)
    photo_pool = recorded_pool(photo, PhototaxisBBR.for_env(photo), steps, 0)

    def replay(env, pool, on: bool):
        def run():
            with compiled.use_compiled(on):
                return time_actions(env, 0, pool)
        return run

    timers = {"rover_v0, compiled": replay(rover, rover_pool, True), "rover_v0, numpy": replay(rover, rover_pool, False),
              "phototaxis_v0, compiled": replay(photo, photo_pool, True),
              "phototaxis_v0, numpy": replay(photo, photo_pool, False)}
    try:
        from mpe2 import simple_tag_v4
    except ImportError:
        return timers
    mpe = simple_tag_v4.parallel_env(max_cycles=25, continuous_actions=False)
    mpe_pool = random_pool(mpe, steps, 0)
    timers["MPE simple_tag_v4"] = lambda: time_actions(mpe, 0, mpe_pool)
    return timers


def _process_seconds(numba: bool, cache: str) -> float:
    env = dict(os.environ, ROBO_ARENA_NUMBA="1" if numba else "0", NUMBA_CACHE_DIR=cache,
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, "-c", FIRST_STEPS], capture_output=True, text=True, check=True,
                            cwd=ROOT, env=env)
    return float(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="recorded BBR steps per timed replay")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (median)")
    parser.add_argument("--compile-time", action="store_true", help="also time a first process, cold and warm cache")
    args = parser.parse_args()
    timers = _timers(args.steps)
    rates = {name: [] for name in timers}
    for _ in range(args.rounds):
        for name, timer in timers.items():
            rates[name].append(timer())
    medians = {name: statistics.median(values) for name, values in rates.items()}
    mpe = medians.get("MPE simple_tag_v4")
    for name, rate in medians.items():
        shown = "" if mpe is None or name.startswith("MPE") else f"   x{rate / mpe:.2f} MPE"
        print(f"{name:28s} {rate:10,.0f} agent-steps/s{shown}")
    for env_name in ("rover_v0", "phototaxis_v0"):
        print(f"{env_name}: compiled / numpy kernels x{medians[env_name + ', compiled'] / medians[env_name + ', numpy']:.2f}")
    if args.compile_time:
        with tempfile.TemporaryDirectory() as cache:
            numpy_s = _process_seconds(False, cache)
            cold = _process_seconds(True, cache)
            warm = _process_seconds(True, cache)
        print(f"first process: numpy {numpy_s:.2f} s, compiling the kernels +{cold - numpy_s:.2f} s, "
              f"loading them from the cache +{warm - numpy_s:.2f} s")


if __name__ == "__main__":
    main()
