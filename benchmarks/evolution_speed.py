"""Evaluation speed of one race generation: single-race loop versus all races batched.

Run: ``python benchmarks/evolution_speed.py [--genomes 80] [--k 8] [--repeats 3] [--steps 600]
[--executors serial process dask] [--workers 2] [--no-paths]``

An 80-genome generation with k = 8 cars a race (10 races) on `circuit`, seed 000's controller
(FeedForward(60, (10,), 5), torcs sensors, manual gearbox). To time racing rather than
crashing, the genomes are a hand-set network that follows the track axis slowly, perturbed a little
(every car keeps driving), cars do not collide and the stall rule is off, so every
race lasts ``--steps`` steps unless cars hit a wall.

* ``single``: ``RaceEvaluator.evaluate(batched=False)``: race after race, one controller call
  per race and step (what ``race_group`` does).
* ``batched``: ``evaluate(batched=True)``: the 10 races stepped side by side, one controller
  call and one rangefinder call per step for all 80 cars (physics still per race).
* ``shared``: ``RaceEvaluator(shared_space=True)``: the same with the 10 races in one
  ``race_v0.batch_env(n_races=10)``, so the physics too is one call a step for all 80 cars.

Prints genomes/s and agent-steps/s (medians of ``--repeats``) and checks that the three paths
return identical results (``shared`` is identical while every race of a step needs the same
physics sub-step count, i.e. no car above about 39 m/s; these cars stay far below).

Executors (``--executors serial process dask``, ``--workers 2``; ``--executors`` with no names
skips this part): the generation through :func:`~baselines.evaluation.runner.evaluate_population`
on each executor, as ``run_evolution`` evaluates it (the population cut into one chunk of races
per worker, each chunk raced batched). Each executor is started and warmed up with one
generation before the clock starts (workers started, imports done, sensor tables read), then the
executors are timed in interleaved rounds. Printed: each executor's median time, its ratio to
serial (issue 25's goal: >= 1.7x with 2 workers on an idle 2-core machine), whether its results
equal serial's, every worker's peak RSS, and the load average before and after (on a machine
shared with other jobs the ratio is low by about the share of the cores they take).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import numpy as np

from baselines.evaluation.race import RaceEvaluator
from baselines.evaluation.runner import evaluate_population
from robo_arena.bench.executors import DaskExecutor, make_executor, worker_peak_rss


def genomes_that_drive(ev: RaceEvaluator, n: int, rng: np.random.Generator) -> np.ndarray:
    """A hand-set 60-10-5 network that follows the track axis slowly in 1st gear, plus small noise.

    Hidden neuron 0 sums 20 x angle to the axis - 4 x track position; the steering output
    is sigmoid(8 (h0 - 1/2)); accelerator sigmoid(-3) (about 0.05), brake ~0, gear 1 from output
    biases. With more throttle (0.1 to 0.3, any steering gain tried) every car leaves the
    track at `circuit`'s first corner, about 100 m from the start; at this one all 80 keep
    driving for 600 steps (about 170 m), so the timings are of cars that race.
    """
    net = ev.controller()
    g = np.zeros(net.n_params)
    g[0 * 10 + 0], g[1 * 10 + 0] = 20.0, -4.0  # input -> hidden 0
    out = 61 * 10  # second layer block (11, 5)
    g[out + 0 * 5 + 3], g[out + 10 * 5 + 3] = 8.0, -4.0  # steer
    g[out + 10 * 5 + 0] = -3.0  # accelerator
    g[out + 10 * 5 + 1] = -6.0  # brake
    g[out + 10 * 5 + 4] = -0.92  # gear: round(7 sigmoid - 1) = 1
    return g + rng.normal(0.0, 0.01, (n, net.n_params))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--genomes", type=int, default=80)
    p.add_argument("--k", type=int, default=8)
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--sensors", default="torcs", choices=("torcs", "lasers7"))
    p.add_argument("--executors", nargs="*", default=["serial", "process", "dask"],
                   choices=("serial", "process", "dask"), help="executors to time (none: skip)")
    p.add_argument("--workers", type=int, default=2, help="workers of the process pool and the Dask cluster")
    p.add_argument("--no-paths", action="store_true", help="skip the single / batched / shared comparison")
    args = p.parse_args()
    actions = "torcs" if args.sensors == "torcs" else "discrete"
    ev = RaceEvaluator(k=args.k, sensors=args.sensors, actions=actions, car_collisions=False,
                       max_steps=args.steps, max_laps=100, stall_steps=0)
    genomes = genomes_that_drive(ev, args.genomes, np.random.default_rng(0)) if actions == "torcs" else \
        np.random.default_rng(0).normal(0, 0.5, (args.genomes, ev.n_params))
    if args.executors:
        time_executors(ev, genomes, args)
    if args.no_paths:
        return
    ev.evaluate(genomes[: args.k], 0)  # warm-up: track sensing tables, imports
    shared = dataclasses.replace(ev, shared_space=True)
    results, times = {}, {"single": [], "batched": [], "shared": []}
    for _ in range(args.repeats):
        for name in times:
            start = time.perf_counter()
            evaluator = shared if name == "shared" else ev
            results[name] = evaluator.evaluate(genomes, 1, batched=name != "single")
            times[name].append(time.perf_counter() - start)
    a = results["single"]
    identical = all(
        np.array_equal(getattr(a, f), getattr(results[name], f))
        for name in ("batched", "shared") for f in ("fitness", "criteria", "laps", "crashed")
    ) and all(a.agent_steps == results[name].agent_steps and a.env_steps == results[name].env_steps
              for name in ("batched", "shared"))
    print(f"{args.genomes} genomes, k={args.k}, {args.genomes // args.k} races, {args.sensors}, "
          f"{a.agent_steps} agent-steps ({a.env_steps} race-steps), crashed {int(a.crashed.sum())}, "
          f"mean distance {a.fitness.mean():.0f} m; identical: {identical}")
    for name, ts in times.items():
        t = statistics.median(ts)
        print(f"{name:8s} {t:7.2f} s  {args.genomes / t:8.1f} genomes/s  {a.agent_steps / t:9.0f} agent-steps/s")
    for name in ("batched", "shared"):
        print(f"speed-up {name} / single: {statistics.median(times['single']) / statistics.median(times[name]):.2f}x")


def _load() -> str:
    try:
        return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "load average unknown"


def _worker_cpu(executor) -> list[float]:
    """CPU seconds used so far by each worker of ``executor`` (this process for serial)."""
    if isinstance(executor, DaskExecutor):
        return list(executor.client.run(time.process_time).values())
    pids = list(getattr(executor, "_processes", None) or {})
    if not pids:
        return [time.process_time()]
    try:
        import psutil
    except ImportError:
        return []
    return [sum(psutil.Process(pid).cpu_times()[:2]) for pid in pids]


def time_executors(ev: RaceEvaluator, genomes: np.ndarray, args) -> None:
    """An 80-genome generation on each executor (see the module docstring)."""
    kinds = list(dict.fromkeys(["serial", *args.executors]))  # serial is the reference
    print(f"executors: {len(genomes)} genomes, k={args.k}, {args.workers} workers, {os.cpu_count()} cores; "
          f"before: {_load()}", flush=True)
    executors, results, times = {}, {}, {kind: [] for kind in kinds}
    parent_cpu, busiest = {kind: [] for kind in kinds}, {kind: [] for kind in kinds}
    try:
        for kind in kinds:
            start = time.perf_counter()
            executors[kind] = make_executor(kind, None if kind == "serial" else args.workers)
            results[kind] = evaluate_population(ev, genomes, 0, executors[kind])  # warm-up generation
            print(f"  {kind:8s} start-up and first generation {time.perf_counter() - start:6.2f} s", flush=True)
        for _ in range(args.repeats):
            for kind in kinds:
                before = _worker_cpu(executors[kind])
                start, parent = time.perf_counter(), time.process_time()
                results[kind] = evaluate_population(ev, genomes, 1, executors[kind])
                times[kind].append(time.perf_counter() - start)
                parent_cpu[kind].append(time.process_time() - parent)
                after = _worker_cpu(executors[kind])
                if before and len(after) == len(before):
                    busiest[kind].append(max(b - a for a, b in zip(before, after)))
        peaks = {kind: worker_peak_rss(executors[kind]) for kind in kinds}
    finally:
        for executor in executors.values():
            executor.shutdown()
    serial = statistics.median(times["serial"])
    reference = results["serial"]
    for kind in kinds:
        t = statistics.median(times[kind])
        same = all(np.array_equal(getattr(reference, f), getattr(results[kind], f))
                   for f in ("fitness", "criteria", "laps", "crashed"))
        rss = ", ".join(f"{mb:.0f}" for mb in peaks[kind]) or "n/a"
        print(f"  {kind:8s} {t:7.2f} s  {len(genomes) / t:7.1f} genomes/s  x{serial / t:.2f} serial"
              f"{'' if kind == 'serial' else ' (goal x1.7)'}  identical: {same}  peak RSS MB per "
              f"{'process' if kind == 'serial' else 'worker'}: {rss}")
        if kind != "serial" and busiest[kind] and busiest["serial"]:
            worker, parent = statistics.median(busiest[kind]), statistics.median(parent_cpu[kind])
            serial_cpu = statistics.median(busiest["serial"])
            print(f"           cpu s a generation: busiest worker {worker:.2f}, this process {parent:.2f}, serial "
                  f"{serial_cpu:.2f}: x{serial_cpu / (worker + parent):.2f} serial with a core for every process "
                  "(this process's work counted as if it never overlapped the workers')")
    print(f"executors: after: {_load()}", flush=True)


if __name__ == "__main__":
    main()
