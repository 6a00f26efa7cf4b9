"""One RankGA run of ``race-cars-per-race-v1`` with ``damage_model="torcs"`` in place of the
task's ``"impulse"`` (docs/envs/race.md, "Damage models"): what its finishers carry.

``python docs/envs/evolve_torcs_damage.py K SEED OUT.json`` runs ``rankga-seed000-kK`` (K cars a
race) with seed SEED on the task with only the damage model changed (budget, track, protocol and
record as the task's), and writes the monitor's record (its ``race`` part holds Table 4's
columns) with the run's figures to OUT.json.
"""

import dataclasses
import json
import os
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

from robo_arena.bench.methods import make_method  # noqa: E402
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped  # noqa: E402
from robo_arena.bench.tasks import get_task  # noqa: E402

k, seed, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
task = get_task("race-cars-per-race-v1")
task = dataclasses.replace(task, id=f"{task.id}-torcs-damage",
                           env_kwargs={**task.env_kwargs, "damage_model": "torcs"})
method_name = "rankga-seed000" if k == 8 else f"rankga-seed000-k{k}"
monitor = LearningCostMonitor(task)
started = time.perf_counter()
try:
    make_method(method_name).train(task, monitor, seed)
    reason = "returned"
except TrainingStopped as stop:
    reason = stop.reason
record = monitor.summary()
summary = {"task": task.id, "env_kwargs": dict(task.env_kwargs), "method": method_name, "seed": seed,
           "stop_reason": reason, "solved": record["solved"], "episodes": record["episodes"],
           "agent_steps": record["agent_steps"], "wall_time": time.perf_counter() - started,
           "race": record["race"]}
with open(out, "w") as file:
    json.dump(summary, file, indent=1, default=float)
print(json.dumps({key: summary[key] for key in ("method", "seed", "stop_reason", "episodes", "wall_time")}))
print(json.dumps(summary["race"], default=float)[:2000])
