"""phototaxis_v0 passes PettingZoo's API, seed and render tests for 1 and 4 robots and both
action types; spaces, infos, frames and layouts behave as documented."""

import numpy as np
import pytest

from robo_arena import phototaxis_v0
from tests.env_suite import PETTINGZOO_CHECKS

CONFIGS = [dict(n_robots=n, action_type=action) for n in (1, 4) for action in ("angle", "wheels")]


def _id(config):
    return f"{config['n_robots']}robots-{config['action_type']}"


@pytest.mark.parametrize("check", PETTINGZOO_CHECKS.values(), ids=list(PETTINGZOO_CHECKS))
@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_passes_the_pettingzoo_test(config, check):
    check(phototaxis_v0, config)


@pytest.mark.parametrize("action_type, shape", [("angle", (1,)), ("wheels", (2,))])
def test_spaces_agents_and_infos(action_type, shape):
    env = phototaxis_v0.parallel_env(n_robots=3, action_type=action_type)
    assert env.metadata["name"] == "phototaxis_v0"
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2"]
    assert env.action_space("robot_2").shape == shape
    observations, infos = env.reset(seed=3)
    assert set(observations) == set(infos) == set(env.possible_agents)
    for agent, obs in observations.items():
        assert obs.shape == (7,) and obs.dtype == np.float32
        assert env.observation_space(agent).contains(obs)
        assert {"reached_light", "distance_to_light", "stuck_steps", "fitness", "elapsed_steps"} <= set(infos[agent])
        assert infos[agent]["fitness"] == 0.0 and infos[agent]["elapsed_steps"] == 0
    assert env.state().shape == (14,)


def test_new_seed_new_layout_same_seed_same_layout():
    env = phototaxis_v0.parallel_env(n_robots=2)
    env.reset(seed=1)
    boxes, light, starts = env.sim.layout.boxes.copy(), env.sim.layout.light.copy(), env.sim.position.copy()
    assert boxes.shape == (10, 4)
    env.reset(seed=1)
    np.testing.assert_array_equal(env.sim.layout.boxes, boxes)
    np.testing.assert_array_equal(env.sim.position, starts)
    env.reset(seed=2)
    assert not np.array_equal(env.sim.layout.boxes, boxes)
    assert not np.array_equal(env.sim.layout.light, light)
    env.reset()  # no seed: the generator goes on, so a new layout again
    assert not np.array_equal(env.sim.layout.boxes, boxes)


@pytest.mark.parametrize("n_obstacles", [0, 10, 20])
def test_layouts_are_valid(n_obstacles):
    """Obstacles inside the walls and apart, light and robots on free floor, robots apart."""
    env = phototaxis_v0.parallel_env(n_robots=4, n_obstacles=n_obstacles)
    r = env.sim.spec.radius
    for seed in range(15):
        env.reset(seed=seed)
        layout, position = env.sim.layout, env.sim.position
        boxes = layout.boxes
        assert boxes.shape == (n_obstacles, 4)
        if n_obstacles:
            assert (boxes[:, :2] >= 2.2 * r).all() and (boxes[:, 2] <= layout.width - 2.2 * r).all()
            assert (boxes[:, 3] <= layout.height - 2.2 * r).all()
        assert layout.clearance(layout.light)[0] >= r
        assert (layout.clearance(position) > r).all()
        gaps = np.hypot(*(position[:, None] - position[None]).transpose(2, 0, 1)) + np.eye(4)
        assert gaps.min() > 2 * r
        assert (np.hypot(*(position - layout.light).T) >= 0.3).all()


def test_rgb_frame_shows_obstacles_light_and_robots():
    env = phototaxis_v0.parallel_env(n_robots=2, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step({agent: np.array([0.0], np.float32) for agent in env.agents})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    from robo_arena.envs.phototaxis.rendering import BOX_COLOUR, LIGHT_COLOUR
    from robo_arena.sim.render import agent_colour

    for colour in (BOX_COLOUR, LIGHT_COLOUR, agent_colour(0), agent_colour(1)):
        assert (frame == np.array(colour, np.uint8)).all(axis=2).any()
    env.close()


def test_docstring_example_runs():
    import doctest

    from robo_arena.envs.phototaxis import env as env_module

    result = doctest.testmod(env_module, extraglobs={"np": np})
    assert result.attempted >= 4 and result.failed == 0
