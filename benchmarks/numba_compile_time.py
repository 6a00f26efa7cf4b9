"""First-call cost of the compiled race kernels: compiling them, and loading them from numba's cache.

Run: ``python benchmarks/numba_compile_time.py [--repeats 2]``

Each figure is a fresh Python process that imports race_v0, builds an 8-car torcs race on
`circuit`, resets it and takes the steps that call every kernel once, timed from the start of
the process to the end of the steps:

* ``numpy``: ``ROBO_ARENA_NUMBA=0``, the reference (no numba kernels);
* ``cold``: numba's cache in an empty temporary folder (``NUMBA_CACHE_DIR``), so every kernel
  is compiled;
* ``warm``: the same folder again, so the kernels are loaded from the cache.

``cold - numpy`` is the compile time a first process pays once per machine (or per change of
the kernels' source); ``warm - numpy`` is what every later process pays. The rounds run the
three in turn (medians); this machine may be shared, so compare within one run.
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
CODE = """
import time
start = time.perf_counter()
import numpy as np
from robo_arena import race_v0
env = race_v0.parallel_env(n_cars=8)
env.reset(seed=0)
for _ in range(3):
    env.step({agent: np.array([0.0, 0.5, 0.0]) for agent in env.agents})
env.sim.observe(np.arange(3))
print(time.perf_counter() - start)
"""


def _run(extra_env: dict) -> float:
    env = dict(os.environ, **extra_env)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    result = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True, cwd=ROOT, env=env)
    return float(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="rounds (medians)")
    args = parser.parse_args()
    times = {"numpy": [], "cold": [], "warm": []}
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as cache:
            times["numpy"].append(_run({"ROBO_ARENA_NUMBA": "0"}))
            times["cold"].append(_run({"ROBO_ARENA_NUMBA": "1", "NUMBA_CACHE_DIR": cache}))
            times["warm"].append(_run({"ROBO_ARENA_NUMBA": "1", "NUMBA_CACHE_DIR": cache}))
    median = {name: statistics.median(values) for name, values in times.items()}
    for name, value in median.items():
        print(f"{name:5s}: {value:6.2f} s from process start to the end of the first steps")
    print(f"compile (cold - numpy): {median['cold'] - median['numpy']:.2f} s; "
          f"cache load (warm - numpy): {median['warm'] - median['numpy']:.2f} s")


if __name__ == "__main__":
    main()
