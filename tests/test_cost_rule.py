"""The attempts cost rule (docs/tasks/cost.md): the charged figure does not depend on how
many episodes run at once nor on how a method restarts them."""

from __future__ import annotations

import dataclasses

import pytest

from tests.scripted_episodes import WINNER, run_batch, run_envs, scripted_task

WAYS = {
    "1 car at a time": lambda task: run_envs(task, n_cars=1),
    "race of 4, race restarts": lambda task: run_envs(task, n_cars=4),
    "race of 16": lambda task: run_envs(task, n_cars=16),
    "batch of 4 races of 1": lambda task: run_batch(task, 4, 1, "race"),
    "batch of 4 races of 4, race restarts": lambda task: run_batch(task, 4, 4, "race"),
    "batch of 4 races of 4, car restarts": lambda task: run_batch(task, 4, 4, "car"),
    "batch of 16 races of 1, car restarts": lambda task: run_batch(task, 16, 1, "car"),
}


@pytest.mark.parametrize("way", WAYS)
def test_charged_attempts_do_not_depend_on_parallelism_or_restarts(way):
    """Episode i is driven by scripted policy i (crashes, parked cars truncated at the time
    limit, one clean lap at episode 6): every way of running them charges the 6 before it."""
    record = WAYS[way](scripted_task())
    assert record["solved"] and record["stop_reason"] == "solved"
    assert record["attempts"] == record["attempts_at_success"] == WINNER
    assert record["cost"] == record["cost_at_success"] == WINNER  # the task's cost_rule is "attempts"
    assert record["agent_episodes"] >= WINNER + 1


def test_a_v0_task_keeps_its_cost_and_gains_the_attempts_axis():
    """Under cost_rule "v0" the cost is still the cars destroyed; attempts is recorded beside it."""
    v0 = dataclasses.replace(scripted_task(), cost_rule="v0")
    serial, parallel = run_envs(v0, n_cars=1), run_envs(v0, n_cars=16)
    assert serial["attempts"] == parallel["attempts"] == WINNER
    assert serial["cost"] == serial["cars_destroyed"] == 4  # the crashes before the lap; parked cars are free
    assert parallel["cost"] == parallel["cars_destroyed"] == 16 - 2 - 1  # every crash of the 16 racing at once


def test_every_run_records_every_axis():
    record = run_envs(scripted_task(), n_cars=4)
    assert record["cost_rule"] == "attempts"
    assert record["cars_destroyed"] > 0 and record["env_steps"] > 0
    assert record["learner_agent_steps"] == record["agent_steps"] > record["env_steps"]  # 4 cars a step
    assert 0 < record["cpu_time"] and 0 < record["wall_time"]


def test_an_unsolved_run_is_charged_every_episode_it_started():
    """At the budget stop the cars still racing are truncated by it: charged too."""
    from tests.scripted_episodes import park

    task = scripted_task()
    record = run_envs(dataclasses.replace(task, budget=4 * 1250), n_cars=4, script=(park,) * 8)
    assert record["stop_reason"] == "budget" and not record["solved"]
    assert record["agent_episodes"] == record["attempts"] == record["cost"] == 8  # 4 timed out, 4 cut by the stop
