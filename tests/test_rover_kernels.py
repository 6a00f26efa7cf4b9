"""The compiled (numba) kernels of the rover step give the numpy reference's floats, bit for bit:
kernel by kernel on thousands of random states, and over whole seeded rollouts."""

import copy

import numpy as np
import pytest

from robo_arena import rover_v0
from robo_arena.envs.rover import kernels, sensors
from robo_arena.envs.rover.arena import GOAL
from robo_arena.sim import compiled, drive
from tests.test_rover_determinism import rollout_digest

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

STATES = 3000
SIM_ARRAYS = ("alive", "reached", "route", "elapsed", "time_on_line", "object_min", "phi_sum", "phi_steps",
              "potential", "_fitness", "_proximity", "_ground", "_branch", "_progress_m", "_light", "commands")
BOX_LAYOUTS = {
    "default": "default",
    "none": "none",
    "eight": tuple((x, y) for x in (0.2, 1.2) for y in (0.3, 0.7, 1.1, 1.4)),  # 9 objects: numpy's pairwise sum
}


def _assert_same(fast, reference, what=""):
    assert fast.dtype == reference.dtype, what
    np.testing.assert_array_equal(fast, reference, err_msg=what)


def test_numpy_sum_is_numpys_sum():
    rng = np.random.default_rng(0)
    for _ in range(STATES):
        values = rng.random(int(rng.integers(1, 40))) * rng.choice([1.0, 1e-9, 1e9], 1)
        assert kernels.numpy_sum(values) == values.sum()


def test_numpy_interp_is_numpys_interp():
    rng = np.random.default_rng(1)
    xp, fp = sensors.PROXIMITY_TABLE_DISTANCE, sensors.PROXIMITY_TABLE_RAW / 4095.0
    x = np.concatenate([rng.uniform(-0.01, 0.09, STATES), xp, [np.inf, -np.inf, np.nan]])
    got = np.array([kernels.numpy_interp(v, xp, fp) for v in x])
    np.testing.assert_array_equal(got, np.interp(x, xp, fp))


def test_drive_kernel_equals_numpy():
    rng = np.random.default_rng(2)
    spec = drive.EPUCK
    for n in (1, 2, 4):
        commands = rng.uniform(-1.5, 1.5, (STATES, n, 2))
        alive = rng.random((STATES, n)) < 0.8
        for c, a in zip(commands, alive):
            clipped, speed, turn = np.empty((n, 2)), np.empty(n), np.empty(n)
            kernels.drive_kernel(c, a, spec.max_wheel_speed, spec.axle, clipped, speed, turn)
            reference = np.where(a[:, None], np.clip(c, -1.0, 1.0), 0.0)
            v, omega = drive.body_twist(*drive.wheel_speeds(reference, spec.max_wheel_speed), spec.axle)
            _assert_same(clipped, reference)
            _assert_same(speed, v)
            _assert_same(turn, omega)


def _random_state(sim, rng):
    """Put ``sim`` (after a reset) in a random state after a step's physics: poses anywhere on the
    floor (many near a wall, a box, the line, the zone or another rover), headings, wheel commands,
    parked rovers and every running sum."""
    n, (w, h) = sim.n, sim.floor.size
    kind = rng.integers(5)
    if kind == 0:  # anywhere
        position = rng.uniform([0.0, 0.0], [w, h], (n, 2))
    elif kind == 1:  # near a wall
        position = rng.uniform([0.0, 0.0], [w, h], (n, 2))
        axis = int(rng.integers(2))
        position[:, axis] = rng.choice([0.0, (w, h)[axis]], n) + rng.normal(0.0, 0.05, n)
    elif kind == 2:  # near a box
        centres = sim.floor.box_centres if len(sim.floor.box_centres) else np.array([[0.7, 0.9]])
        position = centres[rng.integers(len(centres), size=n)] + rng.normal(0.0, 0.08, (n, 2))
    elif kind == 3:  # on the line, close together
        points = np.concatenate([sim.floor.routes["A"].points, sim.floor.routes["B"].points])
        position = points[rng.integers(len(points))] + rng.normal(0.0, 0.05, (n, 2))
    else:  # at the zone
        position = np.array(GOAL) + rng.normal(0.0, 0.06, (n, 2))
    heading = rng.uniform(-4.0, 4.0, n)
    if rng.random() < 0.1:
        heading = rng.choice([0.0, 0.5 * np.pi, np.pi, -0.5 * np.pi], n)
    state = np.column_stack([heading, position])
    sim.heading, sim.position = state[:, 0], state[:, 1:3]  # strided, as after a physics step
    sim.reached = rng.random(n) < 0.2
    sim.alive = ~sim.reached
    sim.commands = np.where(sim.alive[:, None], rng.uniform(-1.0, 1.0, (n, 2)), 0.0)
    sim.route = rng.integers(0, 3, n)
    m = len(sim.objects)
    sim.object_start = np.maximum(rng.uniform(0.0, 1.5, (n, m)), 1e-6)
    sim.object_min = sim.object_start * rng.uniform(0.0, 1.2, (n, m))
    sim.phi_sum = rng.normal(0.0, 50.0, n)
    sim.phi_steps = rng.integers(0, 900, n)
    sim.potential = rng.uniform(-0.1, 1.0, n)
    sim.elapsed, sim.time_on_line = rng.uniform(0.0, 60.0, n), rng.uniform(0.0, 30.0, n)
    sim.steps = sim.max_steps - int(rng.integers(0, 2))
    sim._fitness = np.zeros(n)
    return sim.alive.copy(), rng.integers(0, 3, n)


def _both_after_physics(sim, alive_before, new_collisions):
    """The compiled and the numpy book-keeping of one step, from copies of the same state."""
    results = []
    for on in (True, False):
        twin = copy.deepcopy(sim)
        with compiled.use_compiled(on):
            events = twin._step_compiled(alive_before, new_collisions) if on else twin._step_numpy(alive_before, new_collisions)
        results.append((twin, events))
    return results


@pytest.mark.parametrize("boxes", list(BOX_LAYOUTS))
@pytest.mark.parametrize("n_rovers", [1, 4])
def test_sensors_equal_numpy_on_random_poses(boxes, n_rovers):
    env = rover_v0.parallel_env(n_rovers=n_rovers, boxes=BOX_LAYOUTS[boxes])
    env.reset(seed=0)
    sim = env.sim
    rng = np.random.default_rng(3 + n_rovers)
    seen = 0
    for _ in range(STATES // n_rovers):
        _random_state(sim, rng)
        sim.beacon = bool(rng.random() < 0.5)
        sim.route_name = "A" if rng.random() < 0.5 else "B"
        readings = []
        for on in (True, False):
            with compiled.use_compiled(on):
                sim._sense()
                readings.append([np.array(getattr(sim, name)) for name in ("_proximity", "_ground", "_branch",
                                                                           "_progress_m", "_light")]
                                + [sim.observe()])
        for fast, reference in zip(*readings):
            _assert_same(fast, reference)
        seen += bool(readings[0][0].any())
    assert seen > STATES // n_rovers // 5  # many poses were within reach of something


@pytest.mark.parametrize("reward", ["fitness", "progress"])
@pytest.mark.parametrize("n_rovers", [1, 3])
def test_book_keeping_equals_numpy_on_random_states(reward, n_rovers):
    env = rover_v0.parallel_env(n_rovers=n_rovers, reward=reward, boxes=BOX_LAYOUTS["eight" if n_rovers == 3 else "default"])
    env.reset(seed=0)
    rng = np.random.default_rng(11 + n_rovers)
    arrivals = 0
    for _ in range(STATES // 6):
        alive_before, new_collisions = _random_state(env.sim, rng)
        (fast, fast_events), (reference, reference_events) = _both_after_physics(env.sim, alive_before, new_collisions)
        for name in SIM_ARRAYS:
            _assert_same(np.asarray(getattr(fast, name)), np.asarray(getattr(reference, name)), name)
        for field in ("reward", "reached"):
            _assert_same(getattr(fast_events, field), getattr(reference_events, field), field)
        assert fast_events.truncated == reference_events.truncated
        arrivals += int(fast_events.reached.sum())
    assert arrivals > 0  # the zone was reached in some of them


@pytest.mark.parametrize("seed", [7, 8])
def test_rollouts_are_the_same_with_and_without_the_kernels(seed):
    with compiled.use_compiled(True):
        fast = rollout_digest(seed, steps=300)
    with compiled.use_compiled(False):
        reference = rollout_digest(seed, steps=300)
    assert fast == reference


def test_action_fast_path_equals_the_shared_checks():
    from gymnasium import spaces

    from robo_arena.sim.box_actions import BoxBounds, box_actions_into
    from robo_arena.sim.validation import check_action_batch

    rng = np.random.default_rng(4)
    agents = [f"rover_{i}" for i in range(4)]
    for shape in ((1,), (2,)):
        space = spaces.Box(-1.0, 1.0, shape, dtype=np.float32)
        bounds = BoxBounds(space)
        for _ in range(STATES // 2):
            live = [agent for agent in agents if rng.random() < 0.7] or agents[:1]
            rows = [agents.index(agent) for agent in live]
            dtype = rng.choice([np.float32, np.float64])
            actions = {agent: rng.uniform(-1.5, 1.5, shape).astype(dtype) for agent in live}
            out = np.zeros((4, shape[0]))
            assert box_actions_into(actions, live, rows, bounds, out)
            _assert_same(out[rows], check_action_batch(actions, live, agents, space))
    space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    bounds, out = BoxBounds(space), np.zeros((1, 2))
    for bad in ({"rover_0": np.array([np.nan, 0.0])}, {"rover_0": np.array([1, 0])}, {"rover_0": [0.5, 0.5]},
                {"rover_0": np.zeros(3)}, {"rover_0": np.zeros(2), "rover_1": np.zeros(2)}, {}):
        assert not box_actions_into(bad, ["rover_0"], [0], bounds, out)  # left to the shared checks
