"""Bad input gets a clear error naming what was wrong and what is allowed (SPEC 8)."""

import numpy as np
import pytest

from robo_arena import rover_v0
from tests.env_suite import BAD_WHEEL_ACTIONS, assert_error_names


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(n_rovers=0), ValueError, ["n_rovers", "0", "1", "4"]),
        (dict(n_rovers=5), ValueError, ["n_rovers", "5", "4"]),
        (dict(n_rovers=1.5), TypeError, ["n_rovers"]),
        (dict(sensors="all"), ValueError, ["sensors", "all", "all8", "front6"]),
        (dict(reward="win"), ValueError, ["reward", "win", "fitness", "progress"]),
        (dict(max_seconds=0), ValueError, ["max_seconds", "0"]),
        (dict(max_seconds=float("inf")), ValueError, ["max_seconds", "finite"]),
        (dict(boxes="many"), ValueError, ["boxes", "many", "default", "none"]),
        (dict(boxes=((0.5, 0.5, 0.1),)), ValueError, ["boxes", "(x, y)"]),
        (dict(boxes=((0.5, np.nan),)), ValueError, ["boxes"]),
        (dict(boxes=((1.39, 0.9),)), ValueError, ["boxes", "1.39", "does not fit", "allowed"]),
        (dict(boxes=((0.65, 1.65),)), ValueError, ["boxes", "reward zone"]),
        (dict(boxes=((0.65, 0.43),)), ValueError, ["boxes", "start"]),
        (dict(n_rovers=4, boxes=((0.65, 0.2),)), ValueError, ["boxes", "start"]),
        (dict(box_size=1.0), ValueError, ["box_size", "0.2"]),
        (dict(control_step=0.0), ValueError, ["control_step"]),
        (dict(start_jitter=0.5), ValueError, ["start_jitter", "0.01"]),
        (dict(beacon_probability=2), ValueError, ["beacon_probability", "1"]),
        (dict(render_mode="ansi"), ValueError, ["render_mode", "ansi", "rgb_array"]),
        (dict(wheels=3), TypeError, ["wheels", "n_rovers", "sensors"]),
    ],
)
def test_bad_constructor_arguments(kwargs, error, words):
    assert_error_names(error, words, rover_v0.parallel_env, **kwargs)


def _ready_env(**kwargs):
    env = rover_v0.parallel_env(**dict(dict(n_rovers=2), **kwargs))
    env.reset(seed=0)
    return env


def _actions(**overrides):
    actions = {"rover_0": np.array([0.5, 0.5]), "rover_1": np.array([0.5, 0.5])}
    actions.update(overrides)
    return actions


@pytest.mark.parametrize("bad", BAD_WHEEL_ACTIONS.values(), ids=list(BAD_WHEEL_ACTIONS))
def test_bad_actions_name_the_agent(bad):
    env = _ready_env()
    with pytest.raises(ValueError, match="rover_1"):
        env.step(_actions(rover_1=bad))


def test_out_of_range_finite_actions_are_clipped():
    env = _ready_env()
    env.step(_actions(rover_0=np.array([5.0, -9.0])))
    np.testing.assert_array_equal(env.sim.commands[0], [1.0, -1.0])


def test_unknown_agent_raises():
    env = _ready_env()
    with pytest.raises(KeyError, match="rover_7"):
        env.step(_actions(rover_7=np.zeros(2)))


def test_missing_action_raises():
    env = _ready_env()
    with pytest.raises(ValueError, match="rover_1"):
        env.step({"rover_0": np.zeros(2)})


def test_action_for_a_rover_that_reached_the_zone_raises():
    env = rover_v0.parallel_env(n_rovers=2, boxes="none")
    start = {"rover_0": (0.65, 1.565, np.pi / 2), "rover_1": (0.65, 0.3, np.pi / 2)}
    env.reset(seed=0, options={"start": start})
    _, _, terminations, _, _ = env.step(_actions(rover_0=np.array([1.0, 1.0])))
    assert terminations["rover_0"] and env.agents == ["rover_1"]
    with pytest.raises(ValueError, match="rover_0.*no longer alive"):
        env.step(_actions())


def test_step_before_reset_raises():
    env = rover_v0.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"rover_0": np.zeros(2)})


def test_step_after_the_episode_ended_raises():
    env = _ready_env(max_seconds=1.0)
    while env.agents:
        env.step(_actions())
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_actions())


@pytest.mark.parametrize(
    "options, error, words",
    [
        ({"beacon": "yes"}, ValueError, ["beacon", "yes", "True", "False"]),
        ({"beacon": 1}, ValueError, ["beacon", "1"]),
        ({"beacn": True}, ValueError, ["beacn", "beacon"]),
        ({"starts": {}}, ValueError, ["starts", "start"]),
        ({"start": [(0.5, 0.5, 0.0)]}, TypeError, ["start", "dict"]),
        ({"start": {"rover_0": (0.01, 0.3, 0.0), "rover_1": (0.5, 0.3, 0.0)}}, ValueError, ["rover_0", "wall"]),
        ({"start": {"rover_0": (0.3, 0.3, 0.0), "rover_1": (0.32, 0.3, 0.0)}}, ValueError, ["rover_0", "rover_1"]),
        ({"start": {"rover_0": (0.3, 0.3, 0.0)}}, ValueError, ["rover_1", "missing"]),
        ({"start": {"rover_0": (0.3, 0.3, 0.0), "rover_1": (0.5, 0.3, 0.0), "rover_9": (0.9, 0.3, 0)}},
         ValueError, ["rover_9", "unknown"]),
        ({"start": {"rover_0": (0.3, 0.3), "rover_1": (0.5, 0.3, 0.0)}}, ValueError, ["rover_0", "heading"]),
        ({"start": {"rover_0": (0.3, np.nan, 0), "rover_1": (0.5, 0.3, 0.0)}}, ValueError, ["rover_0"]),
        ({"start": {"rover_0": "here", "rover_1": (0.5, 0.3, 0.0)}}, ValueError, ["rover_0"]),
        ({"start": {"rover_0": (0.45, 1.10, 0.0), "rover_1": (0.5, 0.3, 0.0)}}, ValueError, ["rover_0", "box"]),
    ],
)
def test_bad_reset_options(options, error, words):
    env = rover_v0.parallel_env(n_rovers=2)
    assert_error_names(error, words, env.reset, seed=0, options=options)


def test_foreign_reset_options_are_ignored():
    env = rover_v0.parallel_env()
    observations, _ = env.reset(seed=0, options={"something_else": 1})
    assert set(observations) == {"rover_0"}
