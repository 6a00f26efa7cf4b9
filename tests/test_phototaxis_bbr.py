"""The Braitenberg BBR solves phototaxis_v0: it reaches the light in at least 80 % of 50
random layouts (the environment is solvable as configured), in both action types."""

import time

import numpy as np
import pytest

from baselines.bbr.phototaxis import PhototaxisBBR, evaluate
from robo_arena import phototaxis_v0


def test_bbr_reaches_the_light_in_80_percent_of_50_layouts():
    env = phototaxis_v0.parallel_env()
    start = time.perf_counter()
    result = evaluate(env, PhototaxisBBR.for_env(env), n_layouts=50, seed=0)
    elapsed = time.perf_counter() - start
    print(f"BBR: {result}, {elapsed:.1f} s")
    assert result["success_rate"] >= 0.8
    assert 20 < result["mean_steps"] < 150  # at least 0.3 m to go at 16 mm a step
    assert result["mean_fitness"] > 0.7


@pytest.mark.parametrize("n_robots", [1, 4])
def test_bbr_with_wheels_and_several_robots(n_robots):
    env = phototaxis_v0.parallel_env(n_robots=n_robots, action_type="wheels")
    result = evaluate(env, PhototaxisBBR.for_env(env), n_layouts=15, seed=100)
    assert result["success_rate"] >= 0.6


def test_bbr_beats_random_actions():
    env = phototaxis_v0.parallel_env()
    bbr = evaluate(env, PhototaxisBBR.for_env(env), n_layouts=10, seed=200)

    class Random:
        rng = np.random.default_rng(0)

        def reset(self):
            pass

        def __call__(self, observations):
            return {agent: self.rng.uniform(-1, 1, 1) for agent in observations}

    random = evaluate(env, Random(), n_layouts=10, seed=200)
    assert bbr["success_rate"] > random["success_rate"] + 0.5
    assert bbr["mean_fitness"] > random["mean_fitness"] + 0.4


@pytest.mark.parametrize("action_type, dim", [("angle", 1), ("wheels", 2)])
def test_bbr_interface(action_type, dim):
    env = phototaxis_v0.env(n_robots=3, action_type=action_type)  # AEC form: for_env unwraps it
    policy = PhototaxisBBR.for_env(env)
    assert policy.n_robots == 3 and policy.action_type == action_type
    obs = np.zeros((3, 7))
    obs[:, 4] = obs[:, 5] = 0.5  # the light straight ahead
    obs[1, 3] = 0.9  # robot_1: the light far to the left
    out = policy.act(obs)
    assert out.shape == (3, dim) and np.all(np.abs(out) <= 1.0)
    if action_type == "angle":
        assert out[0, 0] == pytest.approx(0.0, abs=1e-9) and out[1, 0] > 0.3
    else:
        assert out[0, 0] == pytest.approx(out[0, 1]) and out[1, 1] > out[1, 0]
    policy.reset()
    actions = policy({"robot_2": obs[2], "robot_0": obs[0]})
    assert set(actions) == {"robot_0", "robot_2"} and actions["robot_2"].shape == (dim,)
    assert actions["robot_2"].dtype == np.float32


def test_bbr_turns_away_from_an_obstacle_on_one_side():
    policy = PhototaxisBBR(n_robots=2)
    obs = np.zeros((2, 7))
    obs[:, 4] = obs[:, 5] = 0.5
    obs[0, 2] = 0.8  # robot 0: something close on the right
    obs[1, 0] = 0.8  # robot 1: on the left
    out = policy.act(obs)
    assert out[0, 0] > 0.2 and out[1, 0] < -0.2
