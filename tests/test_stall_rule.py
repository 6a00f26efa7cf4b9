"""race_v0's stall rule (``stall_distance`` over ``stall_seconds``), and what the monitor charges
for stalled and truncated cars and for scripted opponents' steps."""

from __future__ import annotations

import dataclasses

import pytest

from robo_arena import race_v0
from robo_arena.bench.methods import BBRMethod
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task
from tests.scripted_episodes import crawl, lap, park, run_batch, run_envs, scripted_task

GHOSTS = dict(n_cars=2, track="circuit", car_collisions=False, sensors="lasers7", max_laps=1, max_steps=1000)


def play(env, drivers):
    """Step until every car has ended; the (step, termination, truncation, info) of each end."""
    observations, infos = env.reset(seed=0)
    ends, steps = {}, 0
    while env.agents:
        observations, _, terminations, truncations, infos = env.step(
            {agent: drivers[agent](observations[agent]) for agent in env.agents})
        steps += 1
        for agent in terminations:
            if terminations[agent] or truncations[agent]:
                ends[agent] = (steps, terminations[agent], truncations[agent], infos[agent])
    return ends


def test_a_parked_car_is_truncated_as_stalled_and_a_driving_car_is_not():
    env = race_v0.parallel_env(**GHOSTS, stall_distance=1.0, stall_seconds=5.0)
    ends = play(env, {"car_0": park, "car_1": crawl})
    step, terminated, truncated, info = ends["car_0"]
    assert (step, terminated, truncated, info["stalled"]) == (100, False, True, True)  # 5 s at 20 Hz
    step, terminated, truncated, info = ends["car_1"]
    assert (step, terminated, truncated, info["stalled"]) == (1000, False, True, False)  # the time limit


def test_the_stall_rule_is_off_by_default():
    ends = play(race_v0.parallel_env(**GHOSTS), {"car_0": park, "car_1": crawl})
    assert [ends[agent][0] for agent in ("car_0", "car_1")] == [1000, 1000]
    assert "stalled" not in ends["car_0"][3]  # the infos at default settings are unchanged


@pytest.mark.parametrize("value", [0, -1.0, float("nan")])
def test_bad_stall_distances_are_refused(value):
    with pytest.raises((ValueError, TypeError), match="stall_distance"):
        race_v0.parallel_env(stall_distance=value)
    with pytest.raises(ValueError, match="stall_seconds"):
        race_v0.parallel_env(stall_distance=1.0, stall_seconds=0.01)


STALL_THEN_TRUNCATE = (park, crawl, lap)  # a stalled car, a car truncated at the time limit, the lap


@pytest.mark.parametrize("way", ["serial", "race of 4", "batch, car restarts"])
def test_a_stalled_car_and_a_truncated_car_are_charged(way):
    task = scripted_task(stall_distance=1.0)
    run = {"serial": lambda: run_envs(task, 1, STALL_THEN_TRUNCATE),
           "race of 4": lambda: run_envs(task, 4, STALL_THEN_TRUNCATE),
           "batch, car restarts": lambda: run_batch(task, 2, 2, "car", STALL_THEN_TRUNCATE)}[way]
    record = run()
    assert record["solved"] and record["attempts"] == record["cost"] == 2
    if way == "serial":  # the v0 rule charges neither: no car was destroyed
        assert record["cars_destroyed"] == 0


def test_the_v0_cost_of_the_same_episodes_charges_neither():
    task = dataclasses.replace(scripted_task(stall_distance=1.0), cost_rule="v0")
    record = run_envs(task, 1, STALL_THEN_TRUNCATE)
    assert record["cost"] == 0 and record["attempts"] == 2


@pytest.mark.parametrize("task_id, learner", [("hunt-v0", "predator_0"), ("evade-v0", "prey_0")])
@pytest.mark.parametrize("cost_rule", ["v0", "attempts"])
def test_a_scripted_opponents_steps_are_not_the_learners(task_id, learner, cost_rule):
    """On hunt-v0 / evade-v0 one env step moves the learner and the BBR opponent: the learner's
    agent-steps count one of them; v0 tasks keep counting both as ``agent_steps``."""
    task = dataclasses.replace(get_task(task_id), cost_rule=cost_rule)
    monitor = LearningCostMonitor(task, budget=1000)
    with pytest.raises(TrainingStopped, match="budget"):
        BBRMethod().train(task, monitor, seed=0)
    record = monitor.summary()
    assert record["learner_agent_steps"] == record["env_steps"] > 0
    assert record["agent_steps"] == (2 if cost_rule == "v0" else 1) * record["env_steps"]
    assert record["agent_episodes"] == record["episodes"]  # one learner agent an epoch
    opponent = "prey_0" if learner == "predator_0" else "predator_0"
    assert monitor.is_learner(learner) and not monitor.is_learner(opponent)
