"""PettingZoo's own tests that take an env module or constructor, on all four envs, and the
time-limit argument they rely on: ``max_cycles`` everywhere, the older names as aliases."""

import importlib

import numpy as np
import pytest
from pettingzoo.test import max_cycles_test, performance_benchmark, seed_test

from robo_arena import phototaxis_v0, predator_prey_v0, race_v0, rover_v0
from robo_arena.errors import UserError

MODULES = {"race_v0": race_v0, "predator_prey_v0": predator_prey_v0, "rover_v0": rover_v0,
           "phototaxis_v0": phototaxis_v0}
# the name each env had for its time limit before max_cycles, and a value of it worth 16 steps
ALIASES = {"race_v0": ("max_steps", 16), "rover_v0": ("max_seconds", 16 * 0.064), "phototaxis_v0": ("max_steps", 16)}


@pytest.mark.parametrize("name", MODULES)
def test_max_cycles_test(name):
    max_cycles_test(MODULES[name])


@pytest.mark.parametrize("name", MODULES)
def test_seed_test(name):
    seed_test(MODULES[name].env, num_cycles=60)


class _FastClock:
    """Stands in for the ``time`` module in pettingzoo's benchmark: each reading is 1 s later,
    so its 5-second loop ends after a few cycles (a smoke run, not a measurement)."""

    def __init__(self):
        self.now = 0.0

    def time(self) -> float:
        self.now += 1.0
        return self.now


@pytest.mark.parametrize("name", MODULES)
def test_performance_benchmark_runs(name, monkeypatch, capsys):
    monkeypatch.setattr(importlib.import_module("pettingzoo.test.performance_benchmark"), "time", _FastClock())
    performance_benchmark(MODULES[name].env())
    out = capsys.readouterr().out
    assert "turns per second" in out and "Finished performance benchmark" in out


@pytest.mark.parametrize("name", MODULES)
def test_episode_is_truncated_after_max_cycles(name):
    env = MODULES[name].parallel_env(max_cycles=7)
    env.reset(seed=0)
    zero = np.zeros(env.action_space(env.possible_agents[0]).shape, np.float32)
    for step in range(1, 8):
        live = list(env.agents)
        _, _, terminations, truncations, _ = env.step({agent: zero for agent in live})
        assert any(truncations.values()) == (step == 7), step
    assert env.agents == []
    assert env.config.max_cycles == 7


@pytest.mark.parametrize("name", ALIASES)
def test_the_old_name_is_an_alias_of_max_cycles(name):
    alias, value = ALIASES[name]
    by_alias, by_name = MODULES[name].parallel_env(**{alias: value}), MODULES[name].parallel_env(max_cycles=16)
    assert by_alias.config == by_name.config
    assert by_alias.config.max_cycles == 16 and getattr(by_name.config, alias) == pytest.approx(value)
    for env in (by_alias, by_name):
        env.reset(seed=1)
        steps = 0
        while env.agents:
            env.step({agent: env.action_space(agent).sample() for agent in env.agents})
            steps += 1
        assert steps <= 16


@pytest.mark.parametrize("name", ALIASES)
def test_passing_max_cycles_and_its_alias_is_an_error_naming_both(name):
    alias, value = ALIASES[name]
    with pytest.raises(UserError, match=rf"max_cycles.*{alias}"):
        MODULES[name].parallel_env(max_cycles=16, **{alias: value})
    with pytest.raises(UserError, match=rf"max_cycles.*{alias}"):
        MODULES[name].env(max_cycles=16, **{alias: value})


@pytest.mark.parametrize("name", ALIASES)
def test_the_defaults_are_unchanged(name):
    config = MODULES[name].parallel_env().config
    expected = {"race_v0": (3000, 3000), "rover_v0": (938, 60.0), "phototaxis_v0": (200, 200)}[name]
    assert (config.max_cycles, getattr(config, ALIASES[name][0])) == expected


def test_a_config_built_again_from_its_fields_is_the_same():
    import dataclasses

    for name in MODULES:
        config = MODULES[name].parallel_env(max_cycles=9).config
        assert dataclasses.replace(config) == config
