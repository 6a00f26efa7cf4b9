"""Same seed, same trajectory: bit for bit, across resets and processes."""

import numpy as np
import pytest

from robo_arena import predator_prey_v0
from robo_arena.sim import compiled
from tests.env_suite import assert_reset_with_seed_restores_the_start, rollout_digests_in_another_process
from tests.rollout_hash import seeded_rollout_digest

ROLLOUT_CONFIG = dict(arena="random", n_predators=2, n_prey=2, light_sensors=True, reward="shaped", max_cycles=120)


def rollout_digest(seed: int, steps: int = 600) -> str:
    """SHA-256 of every observation, reward, flag and info of a seeded random rollout.

    The epoch resets without a new seed (switching starts every time) whenever it ends, so
    the steps cross several epochs and exercise the environment's own generator too.
    """
    env = predator_prey_v0.parallel_env(**ROLLOUT_CONFIG)
    return seeded_rollout_digest(env, seed, steps, _random_actions, _switched_starts)


def _random_actions(env, action_rng) -> dict:
    return {agent: action_rng.uniform(-1, 1, 2) for agent in env.agents}


def _switched_starts(epoch: int) -> dict:
    return {"swap_starts": epoch % 2 == 1}


def test_same_seed_same_rollout_in_one_process():
    assert rollout_digest(7) == rollout_digest(7)


def test_same_seed_same_rollout_in_another_process():
    assert rollout_digests_in_another_process("tests.test_predator_prey_determinism", (7,)) == [rollout_digest(7)]


def test_different_seed_different_rollout():
    assert rollout_digest(7, steps=100) != rollout_digest(8, steps=100)


def test_reset_with_seed_restores_the_start():
    env = predator_prey_v0.parallel_env(arena="random", light_sensors=True)
    assert_reset_with_seed_restores_the_start(env, np.array([0.5, 1.0]))


# The seeded rollouts' digests as the numpy reference gives them; the compiled kernels must give
# the same bits (robo_arena/envs/predator_prey/kernels.py, robo_arena/sim/robot_kernels.py).
PINNED = {
    (7, 600): "fca43a7a03a2eddbba8903e2fa2f9dd561aa55c94ea07898a884bd2ca817a3cc",
    (3, 400): "9a73a463e90839e1ef176d6d532ee2464f4b90fad56f215ecb39fa0a1bc43439",
}


@pytest.mark.parametrize("kernels", ["compiled", "numpy"])
@pytest.mark.parametrize("seed, steps", list(PINNED))
def test_rollouts_are_the_pinned_ones(seed, steps, kernels):
    with compiled.use_compiled(kernels == "compiled"):
        assert rollout_digest(seed, steps) == PINNED[seed, steps]
