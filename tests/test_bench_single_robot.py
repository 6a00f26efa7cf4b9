"""rover-route-v0 and phototaxis-v0 through the harness: costs as the tasks define them,
success judged on uncharged evaluation episodes, every baseline trains through the monitor."""

import numpy as np
import pytest

from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.monitor import LearningCostMonitor
from robo_arena.bench.tasks import get_task


def test_rover_collisions_and_episodes_are_both_charged():
    """A rover driving flat out straight ahead hits the wall: each collision event is charged on top
    of the episode, exactly as many as the environment's own counters report."""
    monitor = LearningCostMonitor(get_task("rover-route-v0"), budget=10_000)
    env = monitor.make_env()
    reported = 0
    for seed in range(2):  # two whole episodes (at most 940 steps each): within the budget
        _, infos = env.reset(seed=seed, options={"beacon": True})
        final = infos["rover_0"]
        while env.agents:
            _, _, _, _, infos = env.step({"rover_0": np.array([1.0, 1.0], np.float32)})
            final = infos["rover_0"]
        reported += final["collisions"]
    assert reported > 0
    assert monitor.record.episodes == 2 and monitor.record.cost == 2 + reported


def test_rover_bbr_solves_at_the_first_evaluation_without_collisions():
    result = run_one(RunSpec("rover-route-v0", "bbr", 0))
    assert result["solved"] and result["stop_reason"] == "solved"
    assert result["cost"] == result["episodes"] == 160  # no collision was charged
    (episodes, _, cost, score), = result["evaluations"]
    assert (episodes, cost, score) == (160, 160, 1.0)


def test_phototaxis_bbr_solves_at_the_first_evaluation():
    result = run_one(RunSpec("phototaxis-v0", "bbr", 0))
    assert result["solved"] and result["cost"] == 30
    (_, _, _, score), = result["evaluations"]
    assert score >= 0.9


@pytest.mark.parametrize("task, name", [("rover-route-v0", "ga-seed002"), ("phototaxis-v0", "ga-seed001-trnn"),
                                        ("phototaxis-v0", "ga-seed001-pnn")])
def test_evolution_methods_train_through_the_monitor(task, name):
    budget = 12_000
    result = run_one(RunSpec(task, name, 0, budget=budget))
    assert result["stop_reason"] == "budget" and result["agent_steps"] >= budget and not result["bypassed"]
    assert result["cost"] >= result["episodes"] > 1
    again = run_one(RunSpec(task, name, 0, budget=budget))
    assert (again["cost"], again["env_steps"], again["evaluations"]) == (
        result["cost"], result["env_steps"], result["evaluations"])


def test_phototaxis_ga_is_evaluated_every_30_episodes():
    result = run_one(RunSpec("phototaxis-v0", "ga-seed001-trnn", 0, budget=200 * 95))
    evaluations = result["evaluations"]
    assert [e[0] for e in evaluations] == [30 * k for k in range(1, len(evaluations) + 1)] and evaluations
    assert all(0.0 <= score <= 1.0 for *_, score in evaluations)


@pytest.mark.parametrize("task", ["rover-route-v0", "phototaxis-v0"])
def test_ppo_trains_on_the_single_robot_tasks(task):
    result = run_one(RunSpec(task, "ppo", 0, budget=3000))
    assert result["stop_reason"] == "budget" and result["episodes"] >= 1 and not result["bypassed"]


def test_evaluations_play_the_sensors_the_method_chose():
    """A method that trains with the 10-input front6 layout is evaluated with it too."""
    monitor = LearningCostMonitor(get_task("rover-route-v0"), budget=10**6)
    env = monitor.make_env(sensors="front6")
    seen = set()

    def stand_still(observations):
        seen.update(obs.shape for obs in observations.values())
        return {agent: np.zeros(2, np.float32) for agent in observations}

    monitor.register_controller(lambda: stand_still)
    for seed in range(161):  # the 161st reset runs the first evaluation (every 160 episodes)
        env.reset(seed=seed)
    (_, _, cost, score), = monitor.record.evaluations
    assert seen == {(10,)} and cost == 160 and score == 0.0
