"""Checks that the wheeled-robot environments' tests share, each called with the environment's
own module (``predator_prey_v0``, ``rover_v0``, ``phototaxis_v0``) and configs.

* :data:`PETTINGZOO_CHECKS`: PettingZoo's parallel and AEC API tests, its render test and its
  seed test, by name; a test file parametrizes one test over them and its configs.
* :func:`rollout_digests_in_another_process`: a determinism test file's ``rollout_digest``
  computed in a fresh Python process (same seed, same trajectory across processes).
* :func:`assert_reset_with_seed_restores_the_start`: stepping, then resetting with the same
  seed, gives the first observations again.
* :data:`BAD_WHEEL_ACTIONS` and :func:`assert_error_names`, for the bad-input tests: a clear
  error names what was wrong and what is allowed (SPEC 8).
"""

import functools
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, render_test

ROOT = Path(__file__).resolve().parent.parent


def check_parallel_api(env_module, config: dict) -> None:
    env = env_module.parallel_env(**config)
    parallel_api_test(env, num_cycles=250)
    env.close()


def check_aec_api(env_module, config: dict) -> None:
    env = env_module.env(**config)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(env, num_cycles=100)
    env.close()


def check_render(env_module, config: dict) -> None:
    render_test(functools.partial(env_module.env, **config))


def check_parallel_seed(env_module, config: dict) -> None:
    parallel_seed_test(functools.partial(env_module.parallel_env, **config), num_cycles=50)


PETTINGZOO_CHECKS = {
    "parallel_api": check_parallel_api,
    "aec_api": check_aec_api,
    "render": check_render,
    "parallel_seed": check_parallel_seed,
}


def rollout_digests_in_another_process(module: str, *calls: tuple) -> list[str]:
    """``rollout_digest(*args)`` of the test module ``module`` (e.g. "tests.test_rover_determinism")
    for each ``args`` in ``calls``, computed in a new Python process."""
    code = f"from {module} import rollout_digest; print(*(rollout_digest(*args) for args in {calls!r}))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    return result.stdout.split()


def assert_reset_with_seed_restores_the_start(env, action: np.ndarray, seed: int = 11, steps: int = 20) -> None:
    """Reset with ``seed``, drive every agent with ``action`` for ``steps`` steps, reset with
    ``seed`` again: the observations must be the first ones, bit for bit."""
    first, _ = env.reset(seed=seed)
    for _ in range(steps):
        env.step({agent: action for agent in env.agents})
    again, _ = env.reset(seed=seed)
    for agent in first:
        np.testing.assert_array_equal(first[agent], again[agent])


# Malformed wheel commands ((2,) Box actions) that must raise ValueError naming the agent.
BAD_WHEEL_ACTIONS = {
    "nan": np.array([np.nan, 0.5]),
    "inf": np.array([0.0, np.inf]),
    "short": np.array([0.5]),
    "wrong-shape": np.zeros((2, 2)),
    "text": "fast",
}


def assert_error_names(error: type, words: list[str], call, *args, **kwargs) -> None:
    """``call(*args, **kwargs)`` raises ``error`` with a message that contains every one of ``words``."""
    with pytest.raises(error) as excinfo:
        call(*args, **kwargs)
    message = str(excinfo.value)
    for word in words:
        assert word in message, f"{word!r} missing from {message!r}"
