"""The race BBR on seed 003's car: raw 8 m lasers with no speed entry, the kinematic car whose
speed the driver reckons from its own commands, and the GA's threshold actions."""

from __future__ import annotations

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.tasks import RACE_CLEAN_LAPS_V1
from robo_arena.envs.race.actions import threshold_indices
from robo_arena.envs.race.heuristic import KINEMATIC_LASER_PARAMS, THRESHOLD_OUTPUTS, RaceBBR


def _v1_env(**overrides):
    return race_v0.parallel_env(**{**RACE_CLEAN_LAPS_V1.env_kwargs, "n_cars": 1, **overrides})


def test_threshold_outputs_read_back_as_the_discrete_choices():
    np.testing.assert_array_equal(threshold_indices(THRESHOLD_OUTPUTS[None, :]), [[0, 1, 2]])


def test_raw_lasers_without_the_kinematic_car_are_refused_naming_why():
    with pytest.raises(ValueError, match="'lasers7_raw' has no speed entry: the driver needs the kinematic car"):
        RaceBBR("lasers7_raw", "discrete")
    with pytest.raises(ValueError, match="lasers7_raw"):
        RaceBBR.for_env(_v1_env(dynamics="single_track", gearbox="automatic"))


@pytest.mark.parametrize("action_type", ["thresholds", "discrete", "continuous"])
def test_the_reckoned_speed_is_the_cars_speed_at_every_step(action_type):
    env = _v1_env(action_type=action_type)
    driver = RaceBBR.for_env(env)
    assert driver.params == KINEMATIC_LASER_PARAMS
    speeds, reckoned = [], []
    for seed in (0, 1):  # a second episode after reset(): the reckoning restarts at standstill
        observations, _ = env.reset(seed=seed)
        driver.reset()
        for _ in range(300):
            observations, *_ = env.step(driver(observations))
            speeds.append(float(env.unwrapped.sim.kinematic.speed[0]))
            reckoned.append(driver._speeds["car_0"])
    assert reckoned == speeds  # exactly: the kinematic car's speed is the sum of its increments
    assert max(speeds) > 8.0 and min(speeds[20:300]) > 5.0  # it gets going and keeps the stall rule's pace


def test_the_bbr_laps_seed_003s_circuit_cleanly():
    env = _v1_env()
    driver = RaceBBR.for_env(env)
    observations, _ = env.reset(seed=3)
    driver.reset()
    for _ in range(2500):
        observations, _, terminations, truncations, infos = env.step(driver(observations))
        assert not any(terminations.values()) and not any(truncations.values())
    assert infos["car_0"]["clean_laps"] >= 3 and not infos["car_0"]["crashed"]


def test_the_bbr_method_reaches_a_short_clean_laps_target_without_a_crash():
    record = run_one(RunSpec("race-clean-laps-v1", "bbr", 0, target=3))
    assert record["task"] == "race-clean-laps-v1[target=3]"
    assert record["solved"] and record["cost"] == 0 and record["best_progress"] >= 3
