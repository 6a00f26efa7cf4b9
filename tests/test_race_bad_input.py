"""Bad input gets a clear error naming what was wrong and what is allowed (SPEC 8)."""

import numpy as np
import pytest

from robo_arena import race_v0


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(n_cars=0), ValueError, ["n_cars", "0", "1", "16"]),
        (dict(n_cars=17), ValueError, ["n_cars", "17"]),
        (dict(n_cars=2.5), TypeError, ["n_cars"]),
        (dict(track="nope"), ValueError, ["track", "nope", "circuit", "oval", "random", "a_speedway"]),
        (dict(action_type="joystick"), ValueError, ["action_type", "continuous", "discrete"]),
        (dict(sensors="lidar"), ValueError, ["sensors", "torcs", "lasers7"]),
        (dict(crash="bounce"), ValueError, ["crash", "destroy", "damage"]),
        (dict(damage_model="crumple"), ValueError, ["damage_model", "crumple", "threshold", "impulse", "torcs"]),
        (dict(reward="speed"), ValueError, ["reward", "progress", "kth"]),
        (dict(start="pole"), ValueError, ["start", "grid", "spread"]),
        (dict(max_steps=0), ValueError, ["max_steps"]),
        (dict(sensor_noise=float("nan")), ValueError, ["sensor_noise"]),
        (dict(render_mode="ansi"), ValueError, ["render_mode", "ansi", "rgb_array"]),
        (dict(gearbox="manual", action_type="discrete"), ValueError, ["gearbox", "discrete"]),
        (dict(wheels=3), TypeError, ["wheels", "n_cars", "track"]),
    ],
)
def test_bad_constructor_arguments(kwargs, error, words):
    with pytest.raises(error) as excinfo:
        race_v0.parallel_env(**kwargs)
    message = str(excinfo.value)
    for word in words:
        assert word in message, f"{word!r} missing from {message!r}"


def _ready_env(**kwargs):
    env = race_v0.parallel_env(n_cars=2, **kwargs)
    env.reset(seed=0)
    return env


def _actions(**overrides):
    actions = {"car_0": np.array([0.0, 0.5, 0.0]), "car_1": np.array([0.0, 0.5, 0.0])}
    actions.update(overrides)
    return actions


@pytest.mark.parametrize(
    "bad",
    [np.array([np.nan, 0.5, 0.0]), np.array([0.0, np.inf, 0.0]), np.array([0.0, 0.5]), np.zeros((3, 1)) + 5],
    ids=["nan", "inf", "short", "wrong-shape"],
)
def test_bad_actions_name_the_agent(bad):
    env = _ready_env()
    with pytest.raises(ValueError, match="car_1"):
        env.step(_actions(car_1=bad))


def test_out_of_range_finite_actions_are_clipped():
    env = _ready_env()
    env.step(_actions(car_0=np.array([5.0, 9.0, -3.0])))
    np.testing.assert_array_equal(env.sim.controls[0, :3], [1.0, 1.0, 0.0])


def test_discrete_actions_are_checked_too():
    env = _ready_env(action_type="discrete")
    with pytest.raises(ValueError, match="car_0"):
        env.step({"car_0": np.array([np.nan, 1]), "car_1": np.array([0, 1])})
    env.step({"car_0": np.array([7, -2]), "car_1": np.array([0, 1])})  # clipped to {2, 0}
    np.testing.assert_array_equal(env.sim.controls[0], [1.0, 0.0, 0.0, 0.0])


def test_unknown_agent_raises():
    env = _ready_env()
    with pytest.raises(KeyError, match="car_9"):
        env.step(_actions(car_9=np.array([0.0, 0.5, 0.0])))


def test_missing_action_raises():
    env = _ready_env()
    with pytest.raises(ValueError, match="car_1"):
        env.step({"car_0": np.array([0.0, 0.5, 0.0])})


def test_action_for_a_dead_agent_raises():
    env = race_v0.parallel_env(n_cars=2)
    env.reset(seed=0)
    body = env.sim.bodies[1]
    body.angle += np.pi / 2  # car_1 faces the wall
    while "car_1" in env.agents:
        env.step({agent: np.array([0.0, 1.0, 0.0]) if agent == "car_1" else np.array([0.0, 0.0, 1.0])
                  for agent in env.agents})
    with pytest.raises(ValueError, match="car_1.*no longer alive"):
        env.step(_actions())


def test_step_before_reset_raises():
    env = race_v0.parallel_env(n_cars=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(_actions())


def test_bad_track_object_is_rejected():
    from robo_arena.envs.race.tracks import Track

    with pytest.raises(ValueError, match="width"):
        Track("flat", np.array([[0, 0], [1, 0], [1, 1], [0, 1]] * 3, float), width=-1.0)
