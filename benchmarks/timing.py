"""Timers the throughput benchmarks share: environment time only, actions prepared beforehand.

* :func:`random_pool` draws ``steps`` uniformly random joint actions (one per possible agent)
  from seeded action spaces;
* :func:`recorded_pool` records a controller's joint actions (``policy.reset()`` at every
  episode start, ``policy({agent: obs}) -> {agent: action}``) from a seeded run, zeros for agents
  that have left the episode, so that replaying them from the same seed repeats its episodes;
* :func:`time_actions` replays a pool from a reset seed, resetting whenever the episode ends,
  and returns agent-steps per second (only live agents' actions are passed and counted);
* :func:`race_bbr_drive` records the BBR driver's joint actions on a race_v0 of ghost cars
  (no car may crash while recording, so a replay from the same seed drives the same race);
* :func:`median_rate` is the median of several such timings; :func:`mpe_simple_tag` times MPE
  ``simple_tag_v4`` (mpe2) the same way, the peer the ratios are taken against (None without mpe2).
"""

from __future__ import annotations

import statistics
import time

import numpy as np


def random_pool(env, steps: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    for agent in env.possible_agents:
        env.action_space(agent).seed(int(rng.integers(2**31)))
    return [{agent: env.action_space(agent).sample() for agent in env.possible_agents} for _ in range(steps)]


def recorded_pool(env, policy, steps: int, seed: int) -> list[dict]:
    observations, _ = env.reset(seed=seed)
    policy.reset()
    pool = []
    for _ in range(steps):
        if not env.agents:
            observations, _ = env.reset()
            policy.reset()
        actions = policy({agent: observations[agent] for agent in env.agents})
        pool.append({
            agent: actions[agent] if agent in actions else np.zeros(env.action_space(agent).shape, env.action_space(agent).dtype)
            for agent in env.possible_agents
        })
        observations, *_ = env.step(actions)
    return pool


def race_bbr_drive(n_cars: int, steps: int):
    """``(env, recorded)``: a race_v0 of ``n_cars`` ghost cars and ``steps`` joint actions of the
    BBR driver recorded on it from ``reset(seed=0)``."""
    from robo_arena import race_v0
    from robo_arena.envs.race.heuristic import RaceBBR

    env = race_v0.parallel_env(n_cars=n_cars, car_collisions=False, max_laps=1000, max_steps=10 * steps)
    driver = RaceBBR.for_env(env)
    observations, _ = env.reset(seed=0)
    recorded = []
    for _ in range(steps):
        actions = driver({agent: observations[agent] for agent in env.agents})
        recorded.append(actions)
        observations, *_ = env.step(actions)
    if len(env.agents) != n_cars:
        raise RuntimeError("the BBR driver crashed while recording; the replay would be invalid")
    return env, recorded


def time_actions(env, seed: int, pool: list[dict]) -> float:
    env.reset(seed=seed)
    agent_steps = 0
    start = time.perf_counter()
    for actions in pool:
        if not env.agents:
            env.reset()
        live = {agent: actions[agent] for agent in env.agents}
        env.step(live)
        agent_steps += len(live)
    return agent_steps / (time.perf_counter() - start)


def median_rate(env, pool: list[dict], repeats: int, seed: int = 0) -> float:
    """Median agent-steps/s of ``repeats`` replays of ``pool`` from reset seed ``seed``."""
    return statistics.median(time_actions(env, seed, pool) for _ in range(repeats))


def mpe_simple_tag(steps: int, repeats: int) -> float | None:
    """MPE simple_tag_v4 (4 agents, random discrete actions, 25-cycle episodes), or None."""
    try:
        from mpe2 import simple_tag_v4
    except ImportError:
        return None
    env = simple_tag_v4.parallel_env(max_cycles=25, continuous_actions=False)
    return statistics.median(time_actions(env, seed, random_pool(env, steps, seed)) for seed in range(repeats))
