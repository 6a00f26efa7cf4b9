"""The compiled (numba) kernels of phototaxis_v0 give the numpy reference's floats and draws, bit
for bit: kernel by kernel on thousands of random layouts and states, and over whole rollouts."""

import copy

import numpy as np
import pytest

from robo_arena import phototaxis_v0
from robo_arena.envs.phototaxis import layout
from robo_arena.sim import compiled
from tests.test_phototaxis_determinism import rollout_digest

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

STATES = 3000
SIM_ARRAYS = ("commands", "alive", "position", "heading", "distance", "reached", "reach_step", "stuck",
              "stuck_steps", "progress_steps", "elapsed", "distance_obs", "_light_obs")


def _assert_same(fast, reference, what=""):
    fast, reference = np.asarray(fast), np.asarray(reference)
    assert fast.dtype == reference.dtype, what
    np.testing.assert_array_equal(fast, reference, err_msg=what)


def _generator_pair(seed):
    """Two generators in the same state, with a buffered 32-bit half (as after ``integers(2)``)."""
    pair = [np.random.default_rng(seed) for _ in range(2)]
    for rng in pair:
        rng.integers(2)
    return pair


def _both(function, seed):
    """``function(rng)`` with the compiled kernels on and off, from the same generator state; the
    results (or the exception types) and the generators' states afterwards."""
    outcomes = []
    for on, rng in zip((True, False), _generator_pair(seed)):
        with compiled.use_compiled(on):
            try:
                result = function(rng)
            except layout.NoRoom as error:
                result = type(error)
        outcomes.append((result, rng.bit_generator.state))
    return outcomes


def test_obstacle_draws_equal_numpy():
    rng = np.random.default_rng(0)
    placed = 0
    for seed in range(STATES // 10):
        width, height = rng.uniform(0.5, 2.0, 2)
        n, gap = int(rng.integers(0, 21)), float(rng.uniform(0.02, 0.15))
        (fast, fast_state), (reference, reference_state) = _both(
            lambda g: layout._try_obstacles(width, height, n, gap, g), seed)
        _assert_same(fast, reference)
        assert fast_state == reference_state
        placed += len(fast)
    assert placed > 1000


def test_free_point_draws_equal_numpy():
    rng = np.random.default_rng(1)
    outcomes = set()
    for seed in range(STATES):
        width, height = rng.uniform(0.5, 1.5, 2)
        boxes = layout._try_obstacles(width, height, int(rng.integers(0, 15)), 0.066, np.random.default_rng(seed))
        arena = layout.Layout(width, height, boxes, rng.uniform(0.0, 1.0, 2))
        clearance = float(rng.uniform(0.0, 0.2))
        keep_off = [(rng.uniform(0.0, 1.0, 2), float(rng.uniform(0.0, 0.8))) for _ in range(int(rng.integers(0, 4)))]
        (fast, fast_state), (reference, reference_state) = _both(
            lambda g: layout._free_point(arena, clearance, g, "a robot", keep_off), seed)
        if fast is layout.NoRoom or reference is layout.NoRoom:
            assert fast is reference
            outcomes.add("no room")
        else:
            _assert_same(fast, reference)
            outcomes.add("found")
        assert fast_state == reference_state
    assert outcomes == {"found", "no room"}


def _random_state(sim, rng):
    """Put ``sim`` (after a reset) in a random state: poses anywhere (often crowded together, at
    the walls, at obstacles or at the light), headings, robots out of the run and every count."""
    n, lay = sim.n, sim.layout
    kind = rng.integers(4)
    if kind == 0:
        position = rng.uniform([0.0, 0.0], [lay.width, lay.height], (n, 2))
    elif kind == 1:  # crowded: robots block each other
        position = rng.uniform([0.1, 0.1], [lay.width - 0.1, lay.height - 0.1]) + rng.normal(0.0, 0.04, (n, 2))
    elif kind == 2 and len(lay.boxes):  # at an obstacle
        box = lay.boxes[rng.integers(len(lay.boxes))]
        position = rng.uniform(box[:2] - 0.05, box[2:] + 0.05, (n, 2))
    else:  # at the light or a wall
        position = lay.light + rng.normal(0.0, 0.06, (n, 2))
        position[rng.random(n) < 0.3, 0] = rng.choice([0.03, lay.width - 0.03])
    sim.position = position
    sim.heading = rng.uniform(-np.pi, np.pi, n)
    if rng.random() < 0.1:
        sim.heading = rng.choice([0.0, 0.5 * np.pi, -np.pi, -0.5 * np.pi], n)
    sim.reached = rng.random(n) < 0.2
    sim.alive = ~sim.reached & (rng.random(n) < 0.9)
    sim.distance = sim._light_distance() + rng.choice([0.0, 0.01], n)
    sim.start_distance = rng.uniform(0.05, 1.0, n)
    sim.reach_step = rng.integers(0, 100, n)
    sim.stuck_steps, sim.progress_steps, sim.elapsed = (rng.integers(0, 100, n) for _ in range(3))
    sim.steps = sim.config.max_steps - int(rng.integers(1, 3))
    return rng.uniform(-1.5, 1.5, (n, sim.action_dim))


@pytest.mark.parametrize("n_robots", [1, 4])
@pytest.mark.parametrize("reward", ["fitness", "progress"])
@pytest.mark.parametrize("action_type", ["angle", "wheels"])
def test_step_equals_numpy_on_random_states(action_type, reward, n_robots):
    env = phototaxis_v0.parallel_env(n_robots=n_robots, action_type=action_type, reward=reward)
    rng = np.random.default_rng(5 + n_robots)
    counts = {"blocked": 0, "reached": 0}
    for trial in range(STATES // 8):
        if trial % 50 == 0:
            env.reset(seed=trial)
        actions = _random_state(env.sim, rng)
        results = []
        for on in (True, False):
            twin = copy.deepcopy(env.sim)
            with compiled.use_compiled(on):
                events = twin.step(actions.copy())
                observation, fitness = twin.observe(), twin.fitness()
            results.append((twin, events, observation, fitness))
        (fast, fast_events, *fast_rest), (reference, reference_events, *reference_rest) = results
        for name in SIM_ARRAYS:
            _assert_same(getattr(fast, name), getattr(reference, name), name)
        for field in ("reward", "reached"):
            _assert_same(getattr(fast_events, field), getattr(reference_events, field), field)
        assert fast_events.episode_over == reference_events.episode_over
        for a, b in zip(fast_rest, reference_rest):
            _assert_same(a, b)
        counts["blocked"] += int(fast.stuck.sum())
        counts["reached"] += int(fast_events.reached.sum())
    assert min(counts.values()) > 0


@pytest.mark.parametrize("n_robots", [1, 3])
def test_sensors_equal_numpy_on_random_poses(n_robots):
    env = phototaxis_v0.parallel_env(n_robots=n_robots)
    rng = np.random.default_rng(9)
    for trial in range(STATES // n_robots):
        if trial % 100 == 0:
            env.reset(seed=trial)
        _random_state(env.sim, rng)
        readings = []
        for on in (True, False):
            with compiled.use_compiled(on):
                env.sim._sense()
                readings.append((env.sim.distance_obs, env.sim._light_obs, env.sim.observe()))
        for fast, reference in zip(*readings):
            _assert_same(fast, reference)


@pytest.mark.parametrize("action_type", ["angle", "wheels"])
def test_rollouts_are_the_same_with_and_without_the_kernels(action_type):
    with compiled.use_compiled(True):
        fast = rollout_digest(3, action_type, steps=300)
    with compiled.use_compiled(False):
        reference = rollout_digest(3, action_type, steps=300)
    assert fast == reference
