"""Same seed, same trajectory: bit for bit, across resets and processes."""

import numpy as np
import pytest

from baselines.bbr.phototaxis import PhototaxisBBR
from robo_arena import phototaxis_v0
from robo_arena.sim import compiled
from tests.env_suite import assert_reset_with_seed_restores_the_start, rollout_digests_in_another_process
from tests.rollout_hash import policy_rollout_digest, seeded_rollout_digest

ROLLOUT_CONFIGS = {
    "angle": dict(n_robots=4, action_type="angle", reward="progress", max_steps=80),
    "wheels": dict(n_robots=3, action_type="wheels", reward="fitness", max_steps=80),
}


# The digests of these rollouts as the environment gave them before its step was compiled (numpy
# only): the compiled kernels and the numpy path must both still give them.
PINNED = {
    ("random", "angle"): "bac72a9d01c0765f72aede4992e4c8e6d202580dfc34faa0296d866c1e278536",  # rollout_digest(7, "angle")
    ("random", "wheels"): "91939102fb5de0b2598e94385ae3ef7161e1ca9caba254951617d1ee0d001901",  # rollout_digest(7, "wheels")
    ("bbr", 1): "bd1b8aafdb829b6625a0d9d113442f911f2351206685507f94a6d8872760d209",  # bbr_rollout_digest(1)
    ("bbr", 3): "87ecc15aaf187b9e669b0c38a851d3386e862806bd15032678e19501ce0527d3",  # bbr_rollout_digest(3)
}


def rollout_digest(seed: int, action_type: str = "angle", steps: int = 300) -> str:
    """SHA-256 of every observation, reward, flag, info and state of a seeded random rollout.

    The run resets without a new seed whenever it ends, so the steps cross several layouts
    and exercise the environment's own generator too.
    """
    env = phototaxis_v0.parallel_env(**ROLLOUT_CONFIGS[action_type])
    return seeded_rollout_digest(env, seed, steps, _random_actions)


def bbr_rollout_digest(n_robots: int, seed: int = 5, steps: int = 1000) -> str:
    """SHA-256 of every step and state of the BBR driving ``n_robots`` robots with the default
    arguments over many runs (the robots reach the light, new layouts are drawn)."""
    env = phototaxis_v0.parallel_env(n_robots=n_robots)
    return policy_rollout_digest(env, PhototaxisBBR.for_env(env), seed, steps)


def _random_actions(env, action_rng) -> dict:
    """Uniform in [-1.2, 1.2], so some actions are clipped."""
    return {agent: action_rng.uniform(-1.2, 1.2, env.sim.action_dim) for agent in env.agents}


@pytest.mark.parametrize("action_type", ["angle", "wheels"])
def test_same_seed_same_rollout_in_one_process(action_type):
    assert rollout_digest(7, action_type) == rollout_digest(7, action_type)


def test_same_seed_same_rollout_in_another_process():
    digests = rollout_digests_in_another_process("tests.test_phototaxis_determinism", (7, "angle"), (7, "wheels"))
    assert digests == [rollout_digest(7, "angle"), rollout_digest(7, "wheels")]


def test_different_seed_different_rollout():
    assert rollout_digest(7, steps=50) != rollout_digest(8, steps=50)


def test_reset_with_seed_restores_the_start():
    env = phototaxis_v0.parallel_env(n_robots=2)
    env.reset(seed=11)
    layout = env.sim.layout
    assert_reset_with_seed_restores_the_start(env, np.array([0.3]))
    np.testing.assert_array_equal(env.sim.layout.boxes, layout.boxes)
    np.testing.assert_array_equal(env.sim.layout.light, layout.light)


@pytest.mark.parametrize("kernels", ["compiled", "numpy"])
@pytest.mark.parametrize("driver, variant", list(PINNED))
def test_rollouts_are_the_pinned_ones(driver, variant, kernels):
    with compiled.use_compiled(kernels == "compiled"):
        digest = rollout_digest(7, variant) if driver == "random" else bbr_rollout_digest(variant)
    assert digest == PINNED[driver, variant]
