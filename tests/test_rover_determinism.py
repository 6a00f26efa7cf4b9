"""Same seed, same trajectory: bit for bit, across resets and processes."""

import numpy as np
import pytest

from baselines.bbr.rover import RoverBBR
from robo_arena import rover_v0
from robo_arena.sim import compiled
from tests.env_suite import assert_reset_with_seed_restores_the_start, rollout_digests_in_another_process
from tests.rollout_hash import policy_rollout_digest, seeded_rollout_digest

ROLLOUT_CONFIG = dict(n_rovers=4, sensors="all8", reward="progress", max_seconds=6.0)
# The digests of these rollouts as the environment gave them before its step was compiled (numpy
# only): the compiled kernels and the numpy path must both still give them.
PINNED = {
    ("wobbly", 4): "917a7e623803f5ed70e5d808d4f282b476df8088873ff51267d33069c9e210fc",  # rollout_digest(7)
    ("bbr", 1): "62313448bfc9c5adf129ff603bc8b00010d5ff4e4620718b8f033d6056a5157c",  # bbr_rollout_digest(1)
    ("bbr", 2): "88c37a5dc6c4ad8ce97a6c9126bd82fc6d360560ebf9e2efefcb6b26c8b9011a",  # bbr_rollout_digest(2)
}


def rollout_digest(seed: int, steps: int = 500) -> str:
    """SHA-256 of every observation, reward, flag and info of a seeded rollout.

    Rovers 0-1 drive forward with a random wobble (so they follow the start segment, collide
    and turn), rovers 2-3 drive randomly; the episode resets without a new seed whenever it
    ends, so the steps cross several episodes and exercise the environment's own generator
    (beacon draws, start jitter) too.
    """
    return seeded_rollout_digest(rover_v0.parallel_env(**ROLLOUT_CONFIG), seed, steps, _wobbly_actions)


def bbr_rollout_digest(n_rovers: int, seed: int = 5, steps: int = 1200) -> str:
    """SHA-256 of every step and state of the BBR driving ``n_rovers`` rovers with the default
    arguments (fitness reward, boxes, 60 s episodes) over several episodes: the rovers follow the
    line, go round the boxes and reach the zone."""
    env = rover_v0.parallel_env(n_rovers=n_rovers)
    return policy_rollout_digest(env, RoverBBR.for_env(env), seed, steps)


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


@pytest.mark.parametrize("kernels", ["compiled", "numpy"])
@pytest.mark.parametrize("driver, n_rovers", list(PINNED))
def test_rollouts_are_the_pinned_ones(driver, n_rovers, kernels):
    with compiled.use_compiled(kernels == "compiled"):
        digest = rollout_digest(7) if driver == "wobbly" else bbr_rollout_digest(n_rovers)
    assert digest == PINNED[driver, n_rovers]
