"""Bad input gets a clear error naming what was wrong and what is allowed (SPEC 8)."""

import numpy as np
import pytest


from robo_arena import phototaxis_v0
from robo_arena.errors import UserError
from tests.env_suite import assert_error_names


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(n_robots=0), ValueError, ["n_robots", "0", "1", "4"]),
        (dict(n_robots=5), ValueError, ["n_robots", "5", "4"]),
        (dict(n_robots=1.5), TypeError, ["n_robots"]),
        (dict(action_type="torque"), ValueError, ["action_type", "torque", "angle", "wheels"]),
        (dict(n_obstacles=21), ValueError, ["n_obstacles", "21", "0", "20"]),
        (dict(n_obstacles=-1), ValueError, ["n_obstacles", "-1"]),
        (dict(max_steps=0), ValueError, ["max_steps", "0"]),
        (dict(reward="win"), ValueError, ["reward", "win", "fitness", "progress"]),
        (dict(arena_width=float("nan")), ValueError, ["arena_width", "finite"]),
        (dict(arena_height=0.1), ValueError, ["arena_height", "0.1", "0.5"]),
        (dict(sensor_range=0.0), ValueError, ["sensor_range", "0.01"]),
        (dict(max_deviation_deg=270), ValueError, ["max_deviation_deg", "270", "180"]),
        (dict(light_radius=1.0), ValueError, ["light_radius", "0.2"]),
        (dict(render_mode="ansi"), ValueError, ["render_mode", "ansi", "rgb_array"]),
        (dict(n_cars=3), TypeError, ["n_cars", "n_robots", "action_type"]),
    ],
)
def test_bad_constructor_arguments(kwargs, error, words):
    assert_error_names(error, words, phototaxis_v0.parallel_env, **kwargs)


def _ready_env(**kwargs):
    env = phototaxis_v0.parallel_env(**dict(dict(n_robots=2), **kwargs))
    env.reset(seed=0)
    return env


def _actions(env, **overrides):
    actions = {agent: np.zeros(env.sim.action_dim, np.float32) for agent in env.agents}
    actions.update(overrides)
    return actions


@pytest.mark.parametrize("action_type", ["angle", "wheels"])
@pytest.mark.parametrize(
    "bad", [np.nan, np.inf, -np.inf, "short", "long", "text"],
)
def test_bad_actions_name_the_agent(action_type, bad):
    env = _ready_env(action_type=action_type)
    dim = env.sim.action_dim
    if bad == "short":
        value = np.zeros(dim - 1) if dim > 1 else np.zeros(0)
    elif bad == "long":
        value = np.zeros((dim, 2))
    elif bad == "text":
        value = "left"
    else:
        value = np.full(dim, bad)
    with pytest.raises(ValueError, match="robot_1"):
        env.step(_actions(env, robot_1=value))


@pytest.mark.parametrize("action_type, action, clipped", [
    ("angle", [7.0], [1.0]), ("angle", [-3.0], [-1.0]), ("wheels", [5.0, -9.0], [1.0, -1.0]),
])
def test_out_of_range_finite_actions_are_clipped(action_type, action, clipped):
    env = _ready_env(action_type=action_type)
    env.step(_actions(env, robot_0=np.array(action)))
    np.testing.assert_array_equal(env.sim.commands[0], clipped)


def test_clipped_angle_turns_by_the_maximum_deviation():
    env = phototaxis_v0.parallel_env(n_obstacles=0, max_deviation_deg=30)
    env.reset(seed=0, options={"start": {"robot_0": (0.5, 0.4, 0.0)}, "light": (0.9, 0.7)})
    env.step({"robot_0": np.array([50.0])})
    assert env.sim.heading[0] == pytest.approx(np.deg2rad(30.0))


def test_action_for_an_agent_that_reached_the_light_raises():
    env = phototaxis_v0.parallel_env(n_robots=2, n_obstacles=0)
    start = {"robot_0": (0.5, 0.4, 0.0), "robot_1": (0.2, 0.2, 0.0)}
    env.reset(seed=0, options={"start": start, "light": (0.53, 0.4)})
    _, _, terminations, _, _ = env.step(_actions(env))
    assert terminations == {"robot_0": True, "robot_1": False} and env.agents == ["robot_1"]
    with pytest.raises(ValueError, match="robot_0"):
        env.step({"robot_0": np.zeros(1), "robot_1": np.zeros(1)})


def test_unknown_agent_raises():
    env = _ready_env()
    with pytest.raises(KeyError, match="robot_7"):
        env.step(_actions(env, robot_7=np.zeros(1)))


def test_missing_action_raises():
    env = _ready_env()
    with pytest.raises(ValueError, match="robot_1"):
        env.step({"robot_0": np.zeros(1)})


def test_step_before_reset_raises():
    env = phototaxis_v0.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": np.zeros(1)})


def test_step_after_the_run_ended_raises():
    env = _ready_env(max_steps=2)
    env.step(_actions(env))
    env.step(_actions(env))
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_actions(env, robot_0=np.zeros(1), robot_1=np.zeros(1)))


@pytest.mark.parametrize(
    "options, error, words",
    [
        ({"start": {"robot_0": (0.01, 0.3, 0.0), "robot_1": (0.5, 0.3, 0.0)}}, ValueError, ["robot_0", "wall"]),
        ({"start": {"robot_0": (0.3, 0.3, 0.0), "robot_1": (0.32, 0.3, 0.0)}}, ValueError, ["robot_0", "robot_1"]),
        ({"start": {"robot_0": (0.3, 0.3, 0.0)}}, ValueError, ["robot_1", "missing"]),
        ({"start": {"robot_0": (0.3, 0.3, 0.0), "robot_1": (0.5, 0.3, 0.0), "robot_9": (0, 0, 0)}},
         ValueError, ["robot_9", "unknown"]),
        ({"start": {"robot_0": (0.3, 0.3), "robot_1": (0.5, 0.3, 0.0)}}, ValueError, ["robot_0", "heading"]),
        ({"start": {"robot_0": (0.3, np.nan, 0), "robot_1": (0.5, 0.3, 0.0)}}, ValueError, ["robot_0"]),
        ({"start": [(0.3, 0.3, 0.0)]}, TypeError, ["start", "dict"]),
        ({"light": (0.01, 0.4)}, ValueError, ["light", "wall", "x in"]),
        ({"light": (0.5, np.inf)}, ValueError, ["light", "finite"]),
        ({"light": (0.5,)}, ValueError, ["light", "(x, y)"]),
        ({"ligth": (0.5, 0.4)}, ValueError, ["ligth", "light"]),
        ({"starts": {}}, ValueError, ["starts", "start"]),
        ("light", TypeError, ["options", "dict"]),
    ],
)
def test_bad_reset_options(options, error, words):
    env = phototaxis_v0.parallel_env(n_robots=2, n_obstacles=0)
    assert_error_names(error, words, env.reset, seed=0, options=options)


def test_start_or_light_inside_an_obstacle_is_rejected():
    env = phototaxis_v0.parallel_env()
    env.reset(seed=0)
    xmin, ymin, xmax, ymax = env.sim.layout.boxes[0]
    centre = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))
    with pytest.raises(ValueError, match="robot_0.*obstacle"):
        env.reset(seed=0, options={"start": {"robot_0": (*centre, 0.0)}})
    with pytest.raises(ValueError, match="light.*obstacle"):
        env.reset(seed=0, options={"light": centre})


def test_impossible_layout_raises_a_clear_error_at_construction():
    with pytest.raises(UserError, match="n_obstacles=20.*arena_width"):
        phototaxis_v0.parallel_env(n_obstacles=20, arena_width=0.5, arena_height=0.5)
