"""Every environment and RaceVecEnv pickles and deep-copies at any point, and a copy goes on
exactly as the original: same observations, rewards, terminations, truncations, infos and state,
for the rest of the episode and into the next one (reset without a seed, which draws from the
env's own generator). An env that was never copied, driven with the same seed and actions, is
the reference for both, so copying must not disturb the original either."""

import copy
import pickle

import numpy as np
import pytest

from baselines.ppo.race_vec_env import RaceVecEnv
from robo_arena import phototaxis_v0, predator_prey_v0, race_v0, rover_v0

ENVS = {
    "race_v0": lambda **kw: race_v0.parallel_env(n_cars=3, max_cycles=60, **kw),
    "predator_prey_v0": lambda **kw: predator_prey_v0.parallel_env(n_predators=2, n_prey=2, max_cycles=60, **kw),
    "rover_v0": lambda **kw: rover_v0.parallel_env(n_rovers=2, max_cycles=60, **kw),
    "phototaxis_v0": lambda **kw: phototaxis_v0.parallel_env(n_robots=2, max_cycles=60, **kw),
}
COPIES = {"pickle": lambda env: pickle.loads(pickle.dumps(env)), "deepcopy": copy.deepcopy}
STAGES = {"before_reset": None, "after_reset": 0, "mid_episode": 17}  # steps taken before the copy


def assert_same(a, b, where="") -> None:
    """``a`` and ``b`` equal all the way down (dicts, lists, arrays, numbers), bit for bit."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for key in a:
            assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{where}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), f"{where}: arrays differ"
    else:
        assert a == b or (a != a and b != b), f"{where}: {a!r} != {b!r}"


def random_actions(env, rng) -> dict:
    space = env.action_space(env.possible_agents[0])
    return {agent: rng.uniform(space.low, space.high).astype(space.dtype) for agent in env.agents}


def step_together(envs, rng, where: str) -> None:
    """One step of every env with the same actions; results, state and live agents must match."""
    actions = random_actions(envs[0], rng)
    results = [env.step(actions) for env in envs]
    for env, result in zip(envs[1:], results[1:]):
        assert_same(results[0], result, where)
        assert_same(envs[0].state(), env.state(), f"state {where}")
        assert env.agents == envs[0].agents, where


def drive_together(envs, rng) -> int:
    """Step ``envs`` with the same actions to the end of the episode, then reset them without a
    seed and step 10 more times, comparing everything. Returns the steps of the first episode."""
    steps = 0
    while envs[0].agents:
        step_together(envs, rng, f"at step {steps}")
        steps += 1
    results = [env.reset() for env in envs]
    for result in results[1:]:
        assert_same(results[0], result, "reset")
    for step in range(10):
        step_together(envs, rng, f"at step {step} of the next episode")
    return steps


@pytest.mark.parametrize("stage", STAGES)
@pytest.mark.parametrize("how", COPIES)
@pytest.mark.parametrize("name", ENVS)
def test_a_copy_continues_the_trajectory(name, how, stage):
    seed, before = 5, STAGES[stage]
    reference, original = ENVS[name](), ENVS[name]()
    rng = np.random.default_rng(seed)
    if before is None:
        copied = COPIES[how](original)
        for env in (reference, original, copied):
            env.reset(seed=seed)
    else:
        for env in (reference, original):
            env.reset(seed=seed)
        for _ in range(before):
            actions = random_actions(reference, rng)
            reference.step(actions)
            original.step(actions)
        copied = COPIES[how](original)
    assert copied.sim is not original.sim
    steps = drive_together([reference, original, copied], rng)
    assert steps > 10  # the copy was compared over a good part of the episode


@pytest.mark.parametrize("name", ENVS)
def test_a_copy_of_a_rendering_env_draws_the_same_frames(name):
    original = ENVS[name](render_mode="rgb_array")
    rng = np.random.default_rng(1)
    original.reset(seed=1)
    for _ in range(8):
        original.step(random_actions(original, rng))
    first = original.render()  # builds the renderer (pygame surface) that is then copied
    copies = [copy.deepcopy(original), pickle.loads(pickle.dumps(original))]
    for _ in range(5):
        actions = random_actions(original, rng)
        for env in [original, *copies]:
            env.step(actions)
    frames = [env.render() for env in [original, *copies]]
    assert not np.array_equal(first, frames[0])  # the scene moved
    for frame in frames[1:]:
        np.testing.assert_array_equal(frames[0], frame)
    for env in [original, *copies]:
        env.close()


def without_wall_times(value):
    """``value`` less the wall-clock times ``"t"`` of the episodes it reports (at any depth), which
    no copy can share."""
    if isinstance(value, dict):
        return {key: ({k: without_wall_times(v) for k, v in item.items() if k != "t"} if key == "episode"
                      else without_wall_times(item)) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(without_wall_times(item) for item in value)
    return value


def vec_actions(vec, rng) -> np.ndarray:
    space = vec.action_space
    return rng.uniform(space.low, space.high, (vec.num_envs, *space.shape)).astype(space.dtype)


@pytest.mark.parametrize("stage", STAGES)
@pytest.mark.parametrize("how", COPIES)
def test_a_copy_of_race_vec_env_continues_the_trajectory(how, stage):
    make = lambda: RaceVecEnv(dict(n_cars=2, sensors="lasers7", max_cycles=40), n_races=2)  # noqa: E731
    reference, original = make(), make()
    rng = np.random.default_rng(2)
    for env in (reference, original):
        env.seed(3)
    copied = None
    if STAGES[stage] is None:
        copied = COPIES[how](original)
    observations = [env.reset() for env in (reference, original) + ((copied,) if copied is not None else ())]
    for _ in range(STAGES[stage] or 0):
        actions = vec_actions(reference, rng)
        for env in (reference, original):
            env.step(actions)
    if copied is None:
        copied = COPIES[how](original)
    else:
        for obs in observations[1:]:
            assert_same(observations[0], obs, "reset")
    envs = [reference, original, copied]
    ended = 0
    for step in range(90):  # past the end of the first races, so that races restart in the copies too
        actions = vec_actions(reference, rng)
        results = [without_wall_times(env.step(actions)) for env in envs]
        for result in results[1:]:
            assert_same(results[0], result, f"step {step}")
        ended += int(results[0][2].sum())
    assert ended >= reference.num_envs  # every slot's car ended at least once
