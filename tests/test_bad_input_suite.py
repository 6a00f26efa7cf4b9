"""One bad-input suite for every environment and the batched race (issue 27): seeds, reset
options and actions of a wrong dtype, shape or value get a ValueError (UserError) that names what
was wrong and what is allowed. A new environment joins by one line in ENVS."""

import numpy as np
import pytest

from baselines.ppo.race_vec_env import RaceVecEnv
from robo_arena import phototaxis_v0, predator_prey_v0, race_v0, rover_v0
from robo_arena.errors import UserError

DISCRETE_RACE = dict(n_cars=2, sensors="lasers7", action_type="discrete", car_collisions=False, max_steps=40)

# name -> env factory (PettingZoo parallel envs)
ENVS = {
    "race_v0": lambda: race_v0.parallel_env(n_cars=2),
    "race_v0-discrete": lambda: race_v0.parallel_env(**DISCRETE_RACE),
    "predator_prey_v0": lambda: predator_prey_v0.parallel_env(),
    "rover_v0": lambda: rover_v0.parallel_env(),
    "phototaxis_v0": lambda: phototaxis_v0.parallel_env(),
}

BAD_SEEDS = [True, False, -1, 1.5, "abc", "3", np.float64(2.0), [1]]
BAD_DTYPE_VALUES = {"bool": True, "complex": 1 + 0j, "string": "1", "object": None}


def _env(name):
    env = ENVS[name]()
    env.reset(seed=0)
    return env


def _action_like(env, value):
    """An action of the env's shape filled with ``value`` (numpy picks the dtype)."""
    shape = env.action_space(env.possible_agents[0]).shape
    return np.full(shape, value)


@pytest.mark.parametrize("name", ENVS)
@pytest.mark.parametrize("seed", BAD_SEEDS, ids=repr)
def test_bad_seed_is_refused_naming_seed(name, seed):
    env = ENVS[name]()
    with pytest.raises(UserError, match=r"seed=.*allowed: None or a whole number >= 0"):
        env.reset(seed=seed)


@pytest.mark.parametrize("name", ENVS)
def test_numpy_integer_seed_is_the_same_as_the_int(name):
    env = ENVS[name]()
    a, _ = env.reset(seed=np.int64(3))
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=np.uint8(3))
    for agent in a:
        np.testing.assert_array_equal(a[agent], b[agent])
        np.testing.assert_array_equal(a[agent], c[agent])


@pytest.mark.parametrize("name", ENVS)
@pytest.mark.parametrize("options", ["garbage", 3, ["start"]], ids=repr)
def test_options_that_are_not_a_dict_are_refused(name, options):
    env = ENVS[name]()
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("name", ENVS)
@pytest.mark.parametrize("kind", BAD_DTYPE_VALUES)
def test_action_of_a_wrong_dtype_is_refused_naming_the_agent(name, kind):
    env = _env(name)
    action = _action_like(env, BAD_DTYPE_VALUES[kind])
    agent = env.agents[0]
    with pytest.raises(UserError, match=f"action for agent '{agent}'.*real numbers"):
        env.step({a: action for a in env.agents})


@pytest.mark.parametrize("name", ENVS)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=repr)
def test_action_with_nan_or_infinity_is_refused(name, value):
    env = _env(name)
    action = _action_like(env, 0.0)
    action[-1] = value
    with pytest.raises(UserError, match=f"agent '{env.agents[-1]}' contains NaN or infinity"):
        env.step({a: (action if a == env.agents[-1] else _action_like(env, 0.0)) for a in env.agents})


@pytest.mark.parametrize("name", ENVS)
def test_action_of_a_wrong_shape_is_refused(name):
    env = _env(name)
    n = env.action_space(env.agents[0]).shape[0]
    with pytest.raises(UserError, match="has shape"):
        env.step({a: np.zeros(n + 1) for a in env.agents})


# --- the batched race: the same rules, slots instead of agents ---------------------------------

def _venv(**kwargs):
    venv = RaceVecEnv(DISCRETE_RACE, n_races=2, **kwargs)
    venv.seed(0)
    venv.reset()
    return venv


@pytest.mark.parametrize("seed", BAD_SEEDS, ids=repr)
def test_batched_race_refuses_a_bad_seed(seed):
    venv = RaceVecEnv(DISCRETE_RACE, n_races=1)
    with pytest.raises(UserError, match="seed=.*allowed"):
        venv.seed(seed)


@pytest.mark.parametrize("actions, message", [
    (np.full((4, 2), np.nan), "slot 0 contains NaN"),
    (np.array([[0, 0], [0, 0], [0, np.nan], [0, 0]]), r"slot 2 contains NaN or infinity: \[0.0, nan\]"),
    (np.full((4, 2), True), "real numbers"),
    (np.full((4, 2), 1 + 0j), "real numbers"),
    (np.full((4, 2), "1"), "real numbers"),
    (np.zeros((4, 3)), "shape"),
    (np.zeros((3, 2)), "shape"),
])
def test_batched_race_refuses_bad_actions(actions, message):
    venv = _venv()
    with pytest.raises(UserError, match=message):
        venv.step_async(actions)
        venv.step_wait()


@pytest.mark.parametrize("n_races", [0, -1, True, 2.0, "2", 10**6])
def test_batched_race_bounds_n_races(n_races):
    with pytest.raises(UserError, match="n_races"):
        RaceVecEnv(DISCRETE_RACE, n_races=n_races)


def test_batched_race_rounds_discrete_actions_as_race_v0_does():
    """0.6 is "accelerate" (1) in both, 2.5 rounds to 2 (halves to even), -3 clips to 0 and 7 to 2."""
    raw = np.array([[0.0, 0.6], [1.4, 2.5], [-3.0, 7.0], [2.0, 1.0]])
    batched = _venv()._controls(raw, np.ones(4, bool))
    env = race_v0.parallel_env(**DISCRETE_RACE)
    env.reset(seed=0)
    single = []
    for row in raw:  # one step of race_v0 per row, every car driving it
        env.reset(seed=0)
        seen = []
        env.unwrapped.sim.step = lambda controls: seen.append(controls.copy()) or _stop()
        with pytest.raises(_Stop):
            env.step({agent: row for agent in env.agents})
        single.append(seen[0][0])
    np.testing.assert_array_equal(batched, np.array(single))
    assert batched[0, 1] == 1.0  # throttle 0.6 -> 1, accelerate


class _Stop(Exception):
    pass


def _stop():
    raise _Stop
