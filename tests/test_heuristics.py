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
