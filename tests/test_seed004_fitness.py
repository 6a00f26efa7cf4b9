"""Seed 004's fitness of an epoch (robo_arena.envs.predator_prey.fitness): the known value on
scripted epochs (a capture at cycle Tc scores 1 - Tc/T; straight motion at a known speed scores
its Eq. 5 integral), and the environment's own running Eq. 5 sum on played ones."""

from __future__ import annotations

import numpy as np
import pytest

from robo_arena import predator_prey_v0
from robo_arena.envs.predator_prey.fitness import avoidance_term, play_epoch
from robo_arena.envs.predator_prey.heuristic import TeamPolicy

RADIUS = 0.0275  # Khepera body radius (m)
STEP = 0.008  # m a full-speed robot drives in one cycle


class Constant:
    """A scripted controller: the same wheel command every cycle."""

    def __init__(self, left: float, right: float):
        self.wheels = np.array([left, right])

    def reset(self, n: int) -> None:
        pass

    def act(self, obs):
        return np.tile(self.wheels, (len(np.atleast_2d(obs)), 1))


def test_a_capture_at_cycle_tc_scores_one_minus_tc_over_t():
    env = predator_prey_v0.parallel_env(arena="empty", max_cycles=200)
    gap = 0.2 - 2 * RADIUS  # predator drives straight at a standing prey 0.2 m ahead
    start = {"predator_0": (0.2, 0.3, 0.0), "prey_0": (0.4, 0.3, 0.0)}
    result = play_epoch(env, TeamPolicy(Constant(1, 1), Constant(0, 0)), seed=0, start=start)
    tc = result.time_to_contact
    assert abs(tc - np.ceil(gap / STEP)) <= 1  # contact when the gap is driven
    assert result.predator == pytest.approx(1.0 - tc / 200) and result.prey == pytest.approx(tc / 200)
    assert 0.85 < result.predator < 0.95
    assert result.prey_avoidance == 0.0  # a prey that stands still: v1 + v2 - 1 = 0


def test_straight_collision_free_motion_scores_its_eq5_integral():
    env = predator_prey_v0.parallel_env(arena="empty", arena_size=2.0, max_cycles=200)
    # the prey drives east at a quarter of full speed (0.4 m in 200 cycles, far from any wall);
    # the predator stands 1.4 m away facing the other way: no capture
    start = {"predator_0": (1.8, 1.0, np.pi), "prey_0": (0.3, 1.0, 0.0)}
    result = play_epoch(env, TeamPolicy(Constant(0, 0), Constant(0.25, 0.25)), seed=0, start=start)
    # each cycle: (v1 + v2 - 1) sqrt(1 - |v1 - v2|) / T = (2 * 0.625 - 1) * 1 / 200
    assert result.prey_avoidance == pytest.approx(0.25)
    assert (result.predator, result.prey, result.time_to_contact) == (0.0, 1.0, 200.0)


def test_eq5_equals_the_environments_own_running_sum():
    env = predator_prey_v0.parallel_env(arena="obstacles", reward="avoidance")
    policy = TeamPolicy.for_env(env)
    for seed in (3, 4):
        result = play_epoch(env, policy, seed=seed, swap_starts=seed % 2 == 1)
        assert result.prey_avoidance == pytest.approx(env.sim.avoidance[1], abs=1e-12)
        assert result.prey_avoidance != 0.0


def test_the_eq5_term_clips_the_wheels_and_zeroes_a_touching_cycle():
    ir_free, ir_touch = np.zeros(8), np.r_[np.zeros(7), 1.0]
    assert avoidance_term([1.0, 1.0], ir_free, 200) == pytest.approx(1 / 200)
    assert avoidance_term([5.0, 5.0], ir_free, 200) == pytest.approx(1 / 200)  # clipped as the env clips
    assert avoidance_term([-1.0, -1.0], ir_free, 200) == pytest.approx(-1 / 200)  # full backward
    assert avoidance_term([1.0, 1.0], ir_touch, 200) == 0.0
    assert avoidance_term([1.0, 0.0], ir_free, 100) == pytest.approx(0.5 * np.sqrt(0.5) / 100)
