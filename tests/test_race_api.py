"""race_v0 passes PettingZoo's API, seed and render tests in every supported configuration."""

import functools
import warnings

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, render_test

import robo_arena  # noqa: F401  (registers the environments)
from robo_arena import race_v0

CONFIGS = [
    dict(n_cars=n, action_type=action_type, sensors=preset)
    for n in (1, 4, 16)
    for action_type in ("continuous", "discrete")
    for preset in ("torcs", "lasers7")
]


def _id(config):
    return f"{config['n_cars']}cars-{config['action_type']}-{config['sensors']}"


@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_parallel_api(config):
    env = race_v0.parallel_env(**config)
    parallel_api_test(env, num_cycles=300)
    env.close()


@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_aec_api(config):
    env = race_v0.env(**config)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(env, num_cycles=200)
    env.close()


@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_render(config):
    render_test(functools.partial(race_v0.env, **config))


def test_parallel_seed_test_passes():
    parallel_seed_test(functools.partial(race_v0.parallel_env, n_cars=4, sensor_noise=0.1), num_cycles=100)


def test_rgb_array_frame_shows_the_cars():
    env = race_v0.parallel_env(n_cars=4, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    # Car colours (the renderer's agent palette) appear in the frame.
    from robo_arena.sim.render import agent_colour

    for i in range(4):
        assert (frame == np.array(agent_colour(i), np.uint8)).all(axis=2).any()
    env.close()


def test_registry_make():
    env = pettingzoo.make("parallel", "robo_arena/Race-v0", n_cars=8)
    assert env.possible_agents == [f"car_{i}" for i in range(8)]
    aec = pettingzoo.make("aec", "robo_arena/Race-v0", n_cars=2)
    aec.reset(seed=1)
    assert aec.agent_selection == "car_0"


def test_spaces_and_agents():
    env = race_v0.parallel_env(n_cars=3, gearbox="manual")
    assert env.metadata["name"] == "race_v0"
    assert env.action_space("car_0").shape == (4,)
    observations, infos = env.reset(seed=3)
    assert set(observations) == set(infos) == {"car_0", "car_1", "car_2"}
    for agent, obs in observations.items():
        assert obs.shape == (60,) and obs.dtype == np.float32
        assert env.observation_space(agent).contains(obs)
        assert set(infos[agent]) == {
            "lap", "lap_times", "clean_laps", "distance", "race_distance", "damage", "crashed", "finished",
            "race_position",
        }
