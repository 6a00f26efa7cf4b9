"""Hashing of whole trajectories, shared by the environments' determinism tests."""

import hashlib

import numpy as np


def hash_step(digest, observations, rewards, terminations, truncations, infos) -> None:
    """Feed one parallel-env step (every agent's observation, reward, flags, info) to ``digest``."""
    for agent in sorted(observations):
        digest.update(agent.encode())
        digest.update(observations[agent].tobytes())
        digest.update(np.float64(rewards[agent]).tobytes())
        digest.update(bytes([terminations[agent], truncations[agent]]))
        digest.update(repr(sorted(infos[agent].items())).encode())


def seeded_rollout_digest(env, seed: int, steps: int, choose_actions, reset_options=None) -> str:
    """SHA-256 of every step (:func:`hash_step`) and the global state after it, of ``steps`` steps of
    ``env`` from ``reset(seed=seed)``; ``env`` is closed at the end.

    ``choose_actions(env, action_rng)`` gives each step's actions, ``action_rng`` being a generator
    seeded with ``seed + 1000``. Whenever the episode ends the env is reset without a seed (with
    ``options=reset_options(episode)``, episode 1, 2, ..., if given), so the steps cross several
    episodes and exercise the environment's own generator too.
    """
    action_rng = np.random.default_rng(seed + 1000)
    digest = hashlib.sha256()
    env.reset(seed=seed)
    episode = 0
    for _ in range(steps):
        if not env.agents:
            episode += 1
            env.reset(options=None if reset_options is None else reset_options(episode))
        hash_step(digest, *env.step(choose_actions(env, action_rng)))
        digest.update(env.state().tobytes())
    env.close()
    return digest.hexdigest()


def policy_rollout_digest(env, policy, seed: int, steps: int) -> str:
    """SHA-256 of every step (:func:`hash_step`) and the global state after it, of ``steps`` steps of
    ``env`` driven by ``policy`` (``{agent: observation} -> {agent: action}``, with ``reset()``) from
    ``reset(seed=seed)``; whenever the episode ends both are reset, the env without a seed."""
    digest = hashlib.sha256()
    observations, _ = env.reset(seed=seed)
    policy.reset()
    for _ in range(steps):
        if not env.agents:
            observations, _ = env.reset()
            policy.reset()
        results = env.step(policy({agent: observations[agent] for agent in env.agents}))
        observations = results[0]
        hash_step(digest, *results)
        digest.update(env.state().tobytes())
    return digest.hexdigest()
