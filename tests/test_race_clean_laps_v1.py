"""race-clean-laps-v1: seed 003's task (kinematic car, kth_circuit, 7 raw 8 m lasers, stall rule,
the attempts cost rule) beside an unchanged race-clean-laps-v0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import TASKS, get_task

V1 = "race-clean-laps-v1"


def test_the_task_builds_seed_003s_environment():
    task = get_task(V1)
    assert task.cost_rule == "attempts" and task.success == "clean_laps" and task.target == 100
    env = task.make_env()
    config = env.unwrapped.config
    assert (config.dynamics, config.track, config.sensors, config.laser_range) == ("kinematic", "kth_circuit",
                                                                                  "lasers7_raw", 8.0)
    assert (config.n_cars, config.action_type, config.crash, config.car_collisions) == (10, "thresholds", "destroy",
                                                                                         False)
    assert (config.stall_distance, config.stall_seconds) == (10.0, 2.0)  # 5 m/s held over 2 s
    assert config.max_laps == 100 and config.max_steps == 130_000  # 65 s a lap
    observations, _ = env.reset(seed=0)
    assert observations["car_0"].shape == (7,) and observations["car_0"].max() <= 8.0
    assert task.make_env(action_type="discrete", reward="kth", n_cars=1).unwrapped.config.action_type == "discrete"
    # the budget: 2,000 generations x 10 cars, 2,000 agent-steps a car (docs/tasks/race-clean-laps-v1.md)
    assert task.budget == 2_000 * 10 * 2_000


def test_a_quick_variant_keeps_65_s_a_lap():
    task = get_task(V1, target=3)
    assert task.id == "race-clean-laps-v1[target=3]"
    assert task.env_kwargs["max_laps"] == 3 and task.env_kwargs["max_steps"] == 3 * 1300
    assert get_task("race-clean-laps-v0", target=3).env_kwargs["max_steps"] == 3 * 1200  # v0 as it was


def test_v0_is_unchanged():
    v0 = TASKS["race-clean-laps-v0"]
    assert dict(v0.env_kwargs) == dict(track="circuit", crash="destroy", car_collisions=False, sensors="lasers7",
                                       max_laps=100, max_steps=120_000)
    assert v0.cost_rule == "v0" and v0.cost == "cars_destroyed" and v0.budget == 20_000_000
    assert set(v0.tunable) == {"n_cars", "sensors", "action_type", "reward", "gearbox"}


@pytest.mark.parametrize("choices, words", [
    (dict(sensors="torcs"), ["sensors", "not tunable"]),
    (dict(action_type="continuous"), ["action_type='continuous'", "thresholds", "discrete"]),
    (dict(n_cars=17), ["n_cars=17", "not allowed"]),
    (dict(dynamics="single_track"), ["dynamics", "not tunable"]),
    (dict(stall_distance=None), ["stall_distance", "not tunable"]),
    (dict(laser_range=50.0), ["laser_range", "not tunable"]),
])
def test_bad_choices_are_refused(choices, words):
    with pytest.raises(ValueError) as error:
        get_task(V1).make_env(**choices)
    for word in words:
        assert word in str(error.value)


# --------------------------------------------------------------- a scripted run, charged
TURN_STEP = math.radians(5.0)


def _follow(sim, car: int, speed: float = 10.0) -> np.ndarray:
    """Seed 003's discrete heads (0 nothing, 1 right / accelerate, 2 left / decelerate) toward
    the centreline point 8 m ahead of car ``car``, at ``speed``: a privileged scripted driver."""
    target, _ = sim.track.point_at(np.array([sim.s[car] + 8.0]) % sim.track.length)
    offset = target[0] - sim.position[car]
    error = (math.atan2(offset[1], offset[0]) - sim.heading[car] + math.pi) % (2 * math.pi) - math.pi
    turn = 2 if error > TURN_STEP / 2 else 1 if error < -TURN_STEP / 2 else 0
    v = sim.kinematic.speed[car]
    accel = 1 if v < speed - 0.25 else 2 if v > speed + 0.25 else 0
    return np.array([turn, accel])


def _script(number: int):
    """Episode 0 steers into the wall, 1 stands still (the stall rule ends it), 2 laps, the
    rest crash."""
    if number == 1:
        return lambda sim, car: np.array([0, 0])
    if number == 2:
        return _follow
    return lambda sim, car: np.array([2, 1])  # full left, accelerate: into the wall


def _run(task, n_cars: int) -> dict:
    monitor = LearningCostMonitor(task)
    env = monitor.make_env(n_cars=n_cars, action_type="discrete")
    started = 0
    try:
        while True:
            env.reset(seed=started)
            drivers = {agent: _script(started + slot) for slot, agent in enumerate(env.agents)}
            started += n_cars
            sim = env.unwrapped.sim
            while env.agents:
                _, _, _, truncations, infos = env.step(
                    {agent: drivers[agent](sim, int(agent.split("_")[1])) for agent in env.agents})
                for agent, truncated in truncations.items():
                    if truncated and drivers[agent] is not _follow:
                        assert infos[agent]["stalled"]  # the parked car: ended by the stall rule
    except TrainingStopped:
        return monitor.summary()


@pytest.mark.parametrize("n_cars", [1, 4])
def test_a_scripted_run_is_charged_by_the_attempts_rule(n_cars):
    """A crash and a stalled car before the lapping car are charged (2), however many run at
    once; the crash in the winner's race after it is not."""
    record = _run(get_task(V1, target=1), n_cars)
    assert record["solved"] and record["cost_rule"] == "attempts"
    assert record["attempts"] == record["cost"] == record["cost_at_success"] == 2
    assert record["cars_destroyed"] == (1 if n_cars == 1 else 2)  # v0 would charge crashes only


def test_a_stalled_car_is_truncated_in_2_s():
    env = get_task(V1).make_env(n_cars=1, action_type="discrete")
    env.reset(seed=0)
    steps = 0
    while env.agents:
        _, _, terminations, truncations, infos = env.step({"car_0": np.array([0, 0])})
        steps += 1
    assert steps == 40 and truncations["car_0"] and not terminations["car_0"] and infos["car_0"]["stalled"]
    # a car that drives away at full throttle is not stalled by the first check
    env.reset(seed=0)
    for _ in range(41):
        env.step({"car_0": np.array([0, 1])})
    assert env.agents == ["car_0"]


def test_the_task_is_listed_with_its_paper_reference():
    reference = get_task(V1).extra["reference"]
    assert "819-6,559" in reference and "3,763" in reference


def test_ppo_kth_trains_on_the_kth_reward_and_discrete_heads():
    from robo_arena.bench.registry import make_method

    method = make_method("ppo-kth")
    assert method.settings()["choices"] == {"reward": "kth", "action_type": "discrete"}
    assert "choices" not in make_method("ppo").settings()  # ppo's run-store keys are unchanged
    task = get_task(V1)
    monitor = LearningCostMonitor(task, budget=300)
    try:
        method.train(task, monitor, 0)
    except TrainingStopped:
        pass
    assert monitor.env_choices["reward"] == "kth" and monitor.env_choices["action_type"] == "discrete"
    assert monitor.summary()["agent_steps"] >= 300
