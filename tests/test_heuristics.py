"""Each environment's heuristic policy lives beside it; the BBR baselines are the same objects."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from robo_arena.envs.heuristics import HEURISTICS, heuristic_for_env
from robo_arena.errors import UserError

BASELINE_NAMES = {
    "baselines.bbr.race": ("robo_arena.envs.race.heuristic", ["RaceBBR", "RaceBBRParams"]),
    "baselines.bbr.predator_prey": ("robo_arena.envs.predator_prey.heuristic",
                                    ["PredatorBBR", "PreyBBR", "TeamPolicy", "play_epochs", "pixel_bearings"]),
    "baselines.bbr.rover": ("robo_arena.envs.rover.heuristic", ["RoverBBR", "RoverParams"]),
    "baselines.bbr.phototaxis": ("robo_arena.envs.phototaxis.heuristic", ["PhototaxisBBR", "PhototaxisParams"]),
}


@pytest.mark.parametrize("baseline", sorted(BASELINE_NAMES))
def test_the_bbr_baselines_are_the_environments_heuristics(baseline):
    home, names = BASELINE_NAMES[baseline]
    for name in names:
        assert getattr(importlib.import_module(baseline), name) is getattr(importlib.import_module(home), name)


@pytest.mark.parametrize("env_name", sorted(HEURISTICS))
def test_every_environment_has_its_heuristic(env_name):
    from baselines.bbr import BBR_CONTROLLERS, bbr_for_env

    env = importlib.import_module(f"robo_arena.{env_name}").parallel_env()
    policy = heuristic_for_env(env_name, env)
    assert type(policy).__module__ == f"robo_arena.envs.{env_name.removesuffix('_v0')}.heuristic"
    assert type(bbr_for_env(env_name, env)) is type(policy) and BBR_CONTROLLERS is HEURISTICS
    observations, _ = env.reset(seed=0)
    if hasattr(policy, "reset"):
        policy.reset()
    actions = policy(observations)
    assert set(actions) == set(env.agents)
    for agent, action in actions.items():
        space = env.action_space(agent)
        assert space.contains(np.asarray(action, dtype=space.dtype)), (agent, action)


def test_an_environment_without_a_heuristic_is_named():
    with pytest.raises(UserError, match="no heuristic policy for environment 'pong_v3'"):
        heuristic_for_env("pong_v3", None)


@pytest.mark.parametrize("side", ["PredatorBBR", "PreyBBR"])
def test_predator_prey_bbrs_take_only_bright_rod_pixels_for_an_opponent(side):
    """Rod pixels are 0 or 1; faint readings (noise) below half change nothing, a lit pixel does."""
    from robo_arena.envs.predator_prey import heuristic

    rng = np.random.default_rng(3)
    clean = np.zeros((6, 18))
    clean[:, heuristic.IR] = rng.uniform(0.0, 0.5, (6, 8))
    clean[1, 8 + 2] = clean[4, 8 + 7] = 1.0  # an opponent left of centre / right of centre
    faint = clean.copy()
    faint[:, heuristic.ROD] += rng.uniform(0.0, 0.45, (6, 10)) * (clean[:, heuristic.ROD] == 0)
    actions = [getattr(heuristic, side)().act(obs) for obs in (clean, faint)]
    np.testing.assert_array_equal(actions[0], actions[1])
    unseen = clean.copy()
    unseen[:, heuristic.ROD] = 0.0
    assert not np.array_equal(getattr(heuristic, side)().act(unseen)[[1, 4]], actions[0][[1, 4]])
