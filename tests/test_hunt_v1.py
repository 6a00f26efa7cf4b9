"""hunt-v1 / evade-v1: seed 004's fitness as the score, against the fixed opponent pool v1; the
tasks build, run through the harness (charging only the learner) and refuse bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robo_arena.bench.evaluation import EPOCH_BLOCK, _play_pool, evade_pool_avoidance, hunt_pool_fitness
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.tasks import TASKS, get_task
from robo_arena.envs.predator_prey.heuristic import PredatorBBR, PreyBBR
from robo_arena.envs.predator_prey.opponents import load_pool
from robo_arena.errors import UserError


@pytest.mark.parametrize("task_id, role", [("hunt-v1", "predator"), ("evade-v1", "prey")])
def test_the_tasks_score_seed_004_fitness_against_the_pool(task_id, role):
    task = get_task(task_id)
    assert task.cost_rule == "attempts" and task.extra["role"] == role and task.evaluation["pool"] == "v1"
    pool = load_pool("v1", "prey" if role == "predator" else "predator")
    assert task.evaluation["epochs"] % (EPOCH_BLOCK * len(pool)) == 0  # every opponent weighs the same
    assert task.evaluation["test_seed"] >= task.evaluation["seed"] + task.evaluation["epochs"]
    assert 0.0 < task.target <= 1.0 and task.env_kwargs == TASKS["hunt-v0"].env_kwargs
    epochs = EPOCH_BLOCK * len(pool)
    bbr = PredatorBBR() if role == "predator" else PreyBBR()
    results = _play_pool(task, bbr, role, epochs, 123)
    score = (hunt_pool_fitness if role == "predator" else evade_pool_avoidance)(task, bbr, epochs, 123)
    expected = np.mean([r.predator if role == "predator" else r.prey_avoidance for r in results])
    assert score == pytest.approx(expected)
    with pytest.raises(UserError, match=f"epochs=10 is not allowed for {task_id}.*a multiple of {epochs}"):
        _play_pool(task, bbr, role, 10, 0)


def test_the_v0_tasks_are_unchanged():
    hunt, evade = TASKS["hunt-v0"], TASKS["evade-v0"]
    assert (hunt.target, evade.target, hunt.cost_rule, evade.cost_rule) == (0.8, 0.8, "v0", "v0")
    assert hunt.evaluation["function"] == "robo_arena.bench.evaluation:hunt_capture_rate"
    assert evade.evaluation["function"] == "robo_arena.bench.evaluation:evade_escape_rate"


@pytest.mark.parametrize("task_id", ["hunt-v1", "evade-v1"])
def test_a_short_harness_run_charges_only_the_learners_epochs(task_id):
    record = run_one(RunSpec(task_id, "bbr", 0, budget=1500))
    assert record["stop_reason"] == "budget" and not record["solved"]
    assert record["cost_rule"] == "attempts" and record["cost"] == record["attempts"] == record["episodes"] >= 8
    # the learner's agent-steps only (one robot a cycle), not the opponent's
    assert record["learner_agent_steps"] == record["agent_steps"] == record["env_steps"] == 1500


@pytest.mark.parametrize("task_id", ["hunt-v1", "evade-v1"])
def test_the_target_is_published_with_a_reference_run_that_reaches_it(task_id):
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    task = get_task(task_id)
    records = [json.loads(line) for line in (root / "results" / "reference" / task_id / "results.jsonl").open()]
    reached = [r for r in records if r["task"] == task_id and r["solved"] and r["target"] == task.target]
    assert reached, f"no committed run of {task_id} reaches its target {task.target}"
    for record in reached:
        assert record["validation_score"] >= task.target and record["test_score"] >= task.target
        assert record["cost_rule"] == "attempts" and record["stop_reason"] == "solved"
    page = (root / task.doc).read_text()
    assert f"results/reference/{task_id}/results.jsonl" in page and f"{task.target:.2f}" in page
