"""The attempts cost rule (docs/tasks/cost.md): the charged figure does not depend on how
many episodes run at once nor on how a method restarts them."""

from __future__ import annotations

import dataclasses

import pytest

from tests.scripted_episodes import WINNER, run_batch, run_envs, scripted_task

WAYS = {
    "1 car at a time": lambda task, **kw: run_envs(task, n_cars=1, **kw),
    "race of 4, race restarts": lambda task, **kw: run_envs(task, n_cars=4, **kw),
    "race of 16": lambda task, **kw: run_envs(task, n_cars=16, **kw),
    "batch of 4 races of 1": lambda task, **kw: run_batch(task, 4, 1, "race", **kw),
    "batch of 4 races of 4, race restarts": lambda task, **kw: run_batch(task, 4, 4, "race", **kw),
    "batch of 4 races of 4, car restarts": lambda task, **kw: run_batch(task, 4, 4, "car", **kw),
    "batch of 16 races of 1, car restarts": lambda task, **kw: run_batch(task, 16, 1, "car", **kw),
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


@pytest.mark.parametrize("way", WAYS)
def test_a_cost_budget_above_the_winner_stops_no_way_of_running_it(way):
    """With a cost budget of WINNER + 1 every way is still solved at WINNER: in a race of 16
    the later cars' crashes pass the budget long before episode 6 finishes its lap, but they
    are numbered above it and would not be charged to it."""
    record = WAYS[way](scripted_task(), cost_budget=WINNER + 1)
    assert record["solved"] and record["stop_reason"] == "solved"
    assert record["cost"] == WINNER


@pytest.mark.parametrize("way", WAYS)
def test_a_cost_budget_at_the_winner_censors_every_way_of_running_it(way):
    """With a cost budget of WINNER the winner would be charged WINNER: every way stops once no
    episode numbered below it is still running, unsolved, charged at least the budget."""
    record = WAYS[way](scripted_task(), cost_budget=WINNER)
    assert not record["solved"] and record["stop_reason"] == "cost_budget"
    assert record["cost"] == record["attempts"] >= WINNER


def test_a_cost_budget_under_the_v0_rule_stops_at_that_cost():
    """Under cost_rule "v0" (cars destroyed) the run stops at the crash that reaches the budget."""
    v0 = dataclasses.replace(scripted_task(), cost_rule="v0")
    assert run_envs(v0, n_cars=1, cost_budget=5)["solved"]  # 4 crashes before the lap
    record = run_envs(v0, n_cars=1, cost_budget=4)
    assert record["stop_reason"] == "cost_budget" and not record["solved"] and record["cost"] == 4


def test_a_cost_budget_is_part_of_the_run_key_only_when_set():
    from robo_arena.bench.grid import RunSpec

    plain = RunSpec("race-clean-laps-v1", "random", 0)
    capped = RunSpec("race-clean-laps-v1", "random", 0, cost_budget=20_000)
    assert "cost_budget" not in plain.settings() and capped.settings()["cost_budget"] == 20_000
    assert plain.key() != capped.key() != RunSpec("race-clean-laps-v1", "random", 0, cost_budget=10_000).key()


@pytest.mark.parametrize("task, cost_budget, named", [
    ("race-clean-laps-v1", 0, "cost_budget=0"),
    ("race-clean-laps-v1", 2.5, "cost_budget=2.5"),
    ("race-cars-per-race-v1", 100, "final population"),
])
def test_a_bad_cost_budget_names_what_is_allowed(task, cost_budget, named):
    from robo_arena.bench.grid import RunSpec
    from robo_arena.errors import UserError

    with pytest.raises(UserError, match=named) as error:
        RunSpec(task, "random", 0, cost_budget=cost_budget).check()
    assert "allowed" in str(error.value)


def test_a_cost_budget_on_a_task_judged_by_evaluation_stops_once_that_many_episodes_started():
    """hunt-v1 is solved between episodes at the cost of every episode started by then: once 3
    have started the run can no longer cost less, and the 3rd episode's first step stops it
    (the agent-step budget, 10 epochs, stops a run that misses that)."""
    import numpy as np

    from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
    from robo_arena.bench.tasks import get_task

    monitor = LearningCostMonitor(get_task("hunt-v1"), budget=2000, cost_budget=3)
    env = monitor.make_env()
    resets = 0
    with pytest.raises(TrainingStopped, match="cost_budget"):
        while True:
            env.reset(seed=resets)
            resets += 1
            while env.agents:  # robots that stand still: every epoch runs to its time limit
                env.step({agent: np.zeros(env.action_space(agent).shape) for agent in env.agents})
    record = monitor.summary()
    assert resets == 3 and record["stop_reason"] == "cost_budget" and not record["solved"]
    assert record["cost"] == record["agent_episodes"] == 3 and record["agent_steps"] == 2 * 200 + 1
