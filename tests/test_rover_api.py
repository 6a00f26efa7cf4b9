"""rover_v0 passes PettingZoo's API, seed and render tests for 1 and 4 rovers and both sensor
layouts, and has the documented spaces, agents and info keys."""

import numpy as np
import pytest

from robo_arena import rover_v0
from robo_arena.envs.rover.rendering import (
    BEACON_LIT,
    BEACON_UNLIT,
    BOX_COLOUR,
    LINE_COLOUR,
    ZONE_COLOUR,
)
from tests.env_suite import PETTINGZOO_CHECKS

CONFIGS = [dict(n_rovers=n, sensors=layout) for n in (1, 4) for layout in ("all8", "front6")]
INFO_KEYS = {"route", "correct_route", "reached_goal", "collisions", "time_on_line", "elapsed_s",
             "beacon", "fitness", "progress"}


def _id(config):
    return f"{config['n_rovers']}rovers-{config['sensors']}"


@pytest.mark.parametrize("check", PETTINGZOO_CHECKS.values(), ids=list(PETTINGZOO_CHECKS))
@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_passes_the_pettingzoo_test(config, check):
    check(rover_v0, config)


@pytest.mark.parametrize("layout, size", [("all8", 12), ("front6", 10)])
def test_spaces_agents_and_infos(layout, size):
    env = rover_v0.parallel_env(n_rovers=3, sensors=layout)
    assert env.metadata["name"] == "rover_v0"
    assert env.possible_agents == ["rover_0", "rover_1", "rover_2"]
    assert env.action_space("rover_1").shape == (2,)
    observations, infos = env.reset(seed=3)
    assert set(observations) == set(infos) == set(env.possible_agents)
    for agent, obs in observations.items():
        assert obs.shape == (size,) and obs.dtype == np.float32
        assert env.observation_space(agent).contains(obs)
        assert set(infos[agent]) == INFO_KEYS
        assert infos[agent]["route"] is None and infos[agent]["collisions"] == 0
    assert env.state().shape == (12,)


def test_front6_is_the_all8_observation_without_ps3_and_ps4():
    full, _ = rover_v0.parallel_env(n_rovers=2).reset(seed=5)
    front, _ = rover_v0.parallel_env(n_rovers=2, sensors="front6").reset(seed=5)
    for agent in full:
        np.testing.assert_array_equal(front[agent], full[agent][[0, 1, 2, 3, 4, 5, 8, 9, 10, 11]])


def test_beacon_option_and_random_beacon_from_the_seed():
    env = rover_v0.parallel_env()
    assert env.reset(seed=0, options={"beacon": True})[1]["rover_0"]["beacon"] is True
    assert env.reset(seed=0, options={"beacon": False})[1]["rover_0"]["beacon"] is False
    states = [env.reset(seed=s)[1]["rover_0"]["beacon"] for s in range(40)]
    assert 5 < sum(states) < 35  # both states occur
    assert states == [env.reset(seed=s)[1]["rover_0"]["beacon"] for s in range(40)]


def test_the_beacon_option_keeps_the_start_of_the_seed():
    env = rover_v0.parallel_env(n_rovers=4)
    env.reset(seed=9, options={"beacon": True})
    lit = env.state().copy()
    env.reset(seed=9, options={"beacon": False})
    np.testing.assert_array_equal(env.state(), lit)


def test_rgb_frame_shows_line_zone_boxes_and_beacon():
    env = rover_v0.parallel_env(n_rovers=2, render_mode="rgb_array")
    for beacon, lamp in ((True, BEACON_LIT), (False, BEACON_UNLIT)):
        env.reset(seed=0, options={"beacon": beacon})
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3
        for colour in (LINE_COLOUR, ZONE_COLOUR, BOX_COLOUR):
            assert (frame == np.array(colour, np.uint8)).all(axis=2).any()
        column, row = env._renderer.renderer.world_to_pixels(env.sim.floor.beacon)[0]
        assert tuple(frame[row, column]) == lamp
    env.close()


def test_truncation_at_max_seconds():
    env = rover_v0.parallel_env(n_rovers=2, max_seconds=1.0)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        _, _, terminations, truncations, infos = env.step({a: np.zeros(2) for a in env.agents})
        steps += 1
    assert steps == int(np.ceil(1.0 / 0.064)) and all(truncations.values()) and not any(terminations.values())
    assert infos["rover_0"]["elapsed_s"] == pytest.approx(steps * 0.064)


def test_docstring_example_runs():
    import doctest

    from robo_arena.envs.rover import env as env_module

    result = doctest.testmod(env_module, extraglobs={"np": np})
    assert result.attempted >= 4 and result.failed == 0


def test_registry_make_once_registered():
    import pettingzoo

    import robo_arena  # noqa: F401  (registers the environments)

    if "robo_arena/Rover-v0" not in pettingzoo.parallel_registry:
        pytest.skip("robo_arena/Rover-v0 is not registered in robo_arena/__init__.py yet")
    env = pettingzoo.make("parallel", "robo_arena/Rover-v0", n_rovers=2)
    assert env.possible_agents == ["rover_0", "rover_1"]
