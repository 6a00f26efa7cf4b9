"""Same seed, same trajectory: bit for bit, across resets and processes."""

import numpy as np

from robo_arena import rover_v0
from tests.env_suite import assert_reset_with_seed_restores_the_start, rollout_digests_in_another_process
from tests.rollout_hash import seeded_rollout_digest

ROLLOUT_CONFIG = dict(n_rovers=4, sensors="all8", reward="progress", max_seconds=6.0)


def rollout_digest(seed: int, steps: int = 500) -> str:
    """SHA-256 of every observation, reward, flag and info of a seeded rollout.

    Rovers 0-1 drive forward with a random wobble (so they follow the start segment, collide
    and turn), rovers 2-3 drive randomly; the episode resets without a new seed whenever it
    ends, so the steps cross several episodes and exercise the environment's own generator
    (beacon draws, start jitter) too.
    """
    return seeded_rollout_digest(rover_v0.parallel_env(**ROLLOUT_CONFIG), seed, steps, _wobbly_actions)


def _wobbly_actions(env, action_rng) -> dict:
    noise = action_rng.uniform(-1, 1, (4, 2))
    return {agent: (0.8 + 0.4 * noise[i]) if i < 2 else noise[i]
            for i, agent in enumerate(env.possible_agents) if agent in env.agents}


def test_same_seed_same_rollout_in_one_process():
    assert rollout_digest(7) == rollout_digest(7)


def test_same_seed_same_rollout_in_another_process():
    assert rollout_digests_in_another_process("tests.test_rover_determinism", (7,)) == [rollout_digest(7)]


def test_different_seed_different_rollout():
    assert rollout_digest(7, steps=100) != rollout_digest(8, steps=100)


def test_reset_with_seed_restores_the_start():
    assert_reset_with_seed_restores_the_start(rover_v0.parallel_env(n_rovers=2), np.array([0.5, 1.0]))
