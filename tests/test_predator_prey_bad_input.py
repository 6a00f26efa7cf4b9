"""Bad input gets a clear error naming what was wrong and what is allowed (SPEC 8)."""

import numpy as np
import pytest


from robo_arena import predator_prey_v0
from robo_arena.errors import UserError
from tests.env_suite import BAD_WHEEL_ACTIONS, assert_error_names


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(n_predators=0), ValueError, ["n_predators", "0", "1", "4"]),
        (dict(n_prey=5), ValueError, ["n_prey", "5", "4"]),
        (dict(n_prey=1.5), TypeError, ["n_prey"]),
        (dict(arena="maze"), ValueError, ["arena", "maze", "empty", "obstacles", "random"]),
        (dict(reward="win"), ValueError, ["reward", "fitness", "avoidance", "shaped"]),
        (dict(max_cycles=0), ValueError, ["max_cycles"]),
        (dict(arena_size=float("nan")), ValueError, ["arena_size"]),
        (dict(arena_size=0.1), ValueError, ["arena_size", "0.4"]),
        (dict(light_sensors="yes"), TypeError, ["light_sensors", "bool"]),
        (dict(rod_fov_deg=360), ValueError, ["rod_fov_deg", "180"]),
        (dict(n_boxes=-1), ValueError, ["n_boxes"]),
        (dict(render_mode="ansi"), ValueError, ["render_mode", "ansi", "rgb_array"]),
        (dict(wheels=3), TypeError, ["wheels", "n_predators", "arena"]),
    ],
)
def test_bad_constructor_arguments(kwargs, error, words):
    assert_error_names(error, words, predator_prey_v0.parallel_env, **kwargs)


def _ready_env(**kwargs):
    env = predator_prey_v0.parallel_env(**kwargs)
    env.reset(seed=0)
    return env


def _actions(**overrides):
    actions = {"predator_0": np.array([0.5, 0.5]), "prey_0": np.array([0.5, 0.5])}
    actions.update(overrides)
    return actions


@pytest.mark.parametrize("bad", BAD_WHEEL_ACTIONS.values(), ids=list(BAD_WHEEL_ACTIONS))
def test_bad_actions_name_the_agent(bad):
    env = _ready_env()
    with pytest.raises(ValueError, match="prey_0"):
        env.step(_actions(prey_0=bad))


def test_out_of_range_finite_actions_are_clipped():
    env = _ready_env()
    env.step(_actions(predator_0=np.array([5.0, -9.0])))
    np.testing.assert_array_equal(env.sim.commands[0], [1.0, -1.0])


def test_unknown_agent_raises():
    env = _ready_env()
    with pytest.raises(KeyError, match="prey_7"):
        env.step(_actions(prey_7=np.zeros(2)))


def test_missing_action_raises():
    env = _ready_env()
    with pytest.raises(ValueError, match="prey_0"):
        env.step({"predator_0": np.zeros(2)})


def test_step_before_reset_raises():
    env = predator_prey_v0.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_actions())


def test_step_after_the_epoch_ended_raises():
    env = _ready_env(max_cycles=2)
    env.step(_actions())
    env.step(_actions())
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_actions())


@pytest.mark.parametrize(
    "options, error, words",
    [
        ({"start": {"predator_0": (0.01, 0.3, 0.0), "prey_0": (0.5, 0.3, 0.0)}}, ValueError, ["predator_0", "wall"]),
        ({"start": {"predator_0": (0.3, 0.3, 0.0), "prey_0": (0.32, 0.3, 0.0)}}, ValueError, ["predator_0", "prey_0"]),
        ({"start": {"predator_0": (0.3, 0.3, 0.0)}}, ValueError, ["prey_0", "missing"]),
        ({"start": {"predator_0": (0.3, 0.3), "prey_0": (0.5, 0.3, 0.0)}}, ValueError, ["predator_0", "heading"]),
        ({"start": {"predator_0": (0.3, np.nan, 0), "prey_0": (0.5, 0.3, 0.0)}}, ValueError, ["predator_0"]),
        ({"start": {"predator_0": "here", "prey_0": (0.5, 0.3, 0.0)}}, ValueError, ["predator_0", "heading"]),
        ({"swap_start": True}, ValueError, ["swap_start", "swap_starts"]),
        ({"swap_starts": "yes"}, TypeError, ["swap_starts"]),
    ],
)
def test_bad_reset_options(options, error, words):
    env = predator_prey_v0.parallel_env()
    assert_error_names(error, words, env.reset, seed=0, options=options)


def test_start_inside_a_box_is_rejected():
    env = predator_prey_v0.parallel_env(arena="obstacles")
    with pytest.raises(ValueError, match="predator_0.*box"):
        env.reset(seed=0, options={"start": {"predator_0": (0.3, 0.162, 0.0), "prey_0": (0.5, 0.3, 0.0)}})


def test_impossible_random_arena_raises_a_clear_error_at_construction():
    with pytest.raises(UserError, match="n_boxes=12.*arena_size"):
        predator_prey_v0.parallel_env(arena="random", n_boxes=12, arena_size=0.4, n_predators=4, n_prey=4)
