"""predator_prey_v0's step speed against MPE simple_tag_v4, in interleaved rounds.

Times the figures of ``benchmarks/suite.py`` that concern predator_prey_v0 (1v1 and 4v4 in the
obstacle arena, the BBR team's actions recorded and replayed; MPE ``simple_tag_v4`` with random
actions as the peer) and, with ``--numpy``, the same with the numpy kernels
(``ROBO_ARENA_NUMBA=0``'s path). Every round times every figure once; a figure is the median
of its rounds, in agent-steps per second.

``--clock process`` times with the process's CPU time instead of the wall clock: on a machine
shared with other jobs it is steadier, since time spent waiting for a core is left out. To
compare two checkouts, run this script from each in turn (``PYTHONPATH=<checkout>``)::

    PYTHONPATH=$PWD python benchmarks/predator_prey_speed.py --clock process
    PYTHONPATH=/path/to/main python benchmarks/predator_prey_speed.py --clock process
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import timing  # noqa: E402

from robo_arena import predator_prey_v0  # noqa: E402
from robo_arena.sim import compiled  # noqa: E402


CLOCK = {"wall": time.perf_counter, "process": time.process_time}
_clock = CLOCK["wall"]


def _time_actions(env, seed: int, pool: list[dict]) -> float:
    """:func:`timing.time_actions` on this script's clock."""
    env.reset(seed=seed)
    agent_steps = 0
    start = _clock()
    for actions in pool:
        if not env.agents:
            env.reset()
        live = {agent: actions[agent] for agent in env.agents}
        env.step(live)
        agent_steps += len(live)
    return agent_steps / (_clock() - start)


def _predator_prey(n: int, steps: int):
    from baselines.bbr.predator_prey import TeamPolicy

    env = predator_prey_v0.parallel_env(n_predators=n, n_prey=n, arena="obstacles")
    pool = timing.recorded_pool(env, TeamPolicy.for_env(env), steps, 0)
    return lambda: _time_actions(env, 0, pool)


def _mpe(steps: int):
    try:
        from mpe2 import simple_tag_v4
    except ImportError:
        return None
    env = simple_tag_v4.parallel_env(max_cycles=25, continuous_actions=False)
    pool = timing.random_pool(env, steps, 0)
    return lambda: _time_actions(env, 0, pool)


def _numpy(timer):
    def run():
        with compiled.use_compiled(False):
            return timer()
    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps per timing")
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds (median)")
    parser.add_argument("--clock", choices=("wall", "process"), default="wall")
    parser.add_argument("--numpy", action="store_true", help="also time the numpy kernels")
    args = parser.parse_args()
    global _clock
    _clock = CLOCK[args.clock]
    figures = {"MPE simple_tag_v4": _mpe(args.steps),
               "predator_prey_v0 1v1, bbr": _predator_prey(1, args.steps),
               "predator_prey_v0 4v4, bbr": _predator_prey(4, args.steps)}
    if args.numpy:
        figures["predator_prey_v0 1v1, bbr, numpy kernels"] = _numpy(figures["predator_prey_v0 1v1, bbr"])
        figures["predator_prey_v0 4v4, bbr, numpy kernels"] = _numpy(figures["predator_prey_v0 4v4, bbr"])
    figures = {name: timer for name, timer in figures.items() if timer is not None}
    for timer in figures.values():  # warm-up: compile the kernels, fill the caches
        timer()
    rates = {name: [] for name in figures}
    for _ in range(args.rounds):
        for name, timer in figures.items():
            rates[name].append(timer())
    peer = statistics.median(rates["MPE simple_tag_v4"]) if "MPE simple_tag_v4" in rates else None
    print(f"robo_arena from {Path(predator_prey_v0.__file__).resolve().parent}, {args.clock} clock, "
          f"{args.rounds} rounds of {args.steps} steps, numba {'on' if compiled.enabled() else 'off'}")
    for name, values in rates.items():
        rate = statistics.median(values)
        ratio = f"   x{rate / peer:.2f} MPE" if peer else ""
        print(f"{name:45s} {rate:10,.0f} agent-steps/s{ratio}")


if __name__ == "__main__":
    main()
