"""The compiled (numba) kernels of predator_prey_v0 give the numpy reference's floats, bit for bit:
sensors, camera, opponent distances and drive on thousands of random poses, and whole seeded
rollouts with the kernels on and off."""

import numpy as np
import pytest

from robo_arena.envs.predator_prey import kernels, sensors
from robo_arena.envs.predator_prey.arenas import make_arena
from robo_arena.sim import compiled, drive, robot_kernels
from robo_arena.sim.raycast import EPS_T, cast_rays, ray_circle_distance, segment_table
from tests.test_predator_prey_determinism import rollout_digest

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

R = drive.KHEPERA.radius
SCENES = 400  # random scenes of 2-8 robots: about 2,000 robot poses, 48,000 IR rays


def _both(function):
    """``function()`` with the compiled kernels on, then off."""
    with compiled.use_compiled(True):
        fast = function()
    with compiled.use_compiled(False):
        reference = function()
    return fast, reference


def _scenes(seed):
    """Random arenas with robots anywhere on the floor (touching walls, boxes and each other
    included), random headings and a random set of sensed robots."""
    rng = np.random.default_rng(seed)
    for k in range(SCENES):
        n = int(rng.integers(2, 9))
        size = float(rng.uniform(0.4, 1.0))
        arena = make_arena(("empty", "obstacles", "random")[k % 3], size, int(rng.integers(0, 8)), R,
                           np.full((1, 2), -1.0), rng)
        position = rng.uniform(-0.01, size + 0.01, (n, 2))
        if k % 4 == 0:  # robots in a cluster, so that the IR rays see bodies
            position = position[:1] + rng.normal(0.0, 0.04, (n, 2))
        heading = rng.uniform(-7.0, 7.0, n)
        sensed = rng.random(n) < 0.8
        yield arena, position, heading, sensed, rng


def test_ir_and_light_kernels_equal_numpy_on_random_poses():
    seen_robot = seen_wall = seen_lamp = 0
    for arena, position, heading, sensed, rng in _scenes(1):
        seg_a, seg_b = arena.segments()
        n = len(position)
        lamps = (rng.random((n, n)) < 0.5) & ~np.eye(n, dtype=bool)
        for lamp in (None, lamps):
            (ir, light), (ir_ref, light_ref) = _both(
                lambda: sensors.sense(position, heading, sensed, lamp, R, seg_a, seg_b))
            np.testing.assert_array_equal(ir, ir_ref)
            if lamp is not None:
                np.testing.assert_array_equal(light, light_ref)
                seen_lamp += int((light_ref > 0).sum())
        with compiled.use_compiled(False):
            seen_wall += int((sensors.ir_readings(position, heading, np.zeros(n, bool), R, seg_a, seg_b) > 0).sum())
            seen_robot += int((ir_ref > 0).sum())
    assert seen_wall > 1000 and seen_robot > seen_wall  # the rays hit walls, boxes and bodies
    assert seen_lamp > 1000


def test_sense_with_a_kept_segment_table_equals_sense_without():
    for arena, position, heading, sensed, _ in list(_scenes(2))[:50]:
        seg_a, seg_b = arena.segments()
        walls = segment_table(seg_a, seg_b)
        with compiled.use_compiled(False):
            kept = sensors.sense(position, heading, sensed, None, R, seg_a, seg_b, walls)[0]
            fresh = sensors.sense(position, heading, sensed, None, R, seg_a, seg_b)[0]
        np.testing.assert_array_equal(kept, fresh)


def test_ray_kernels_equal_the_ray_casts_on_random_rays():
    rng = np.random.default_rng(3)
    n_rays, n_segments = 4000, 30
    origins = rng.uniform(-1.0, 1.0, (n_rays, 2))
    angle = rng.uniform(-4.0, 4.0, n_rays)
    directions = np.column_stack([np.cos(angle), np.sin(angle)])
    seg_a = rng.uniform(-1.0, 1.0, (n_segments, 2))
    seg_b = seg_a + rng.normal(0.0, 0.4, (n_segments, 2))
    seg_a[:4] = origins[:4]  # rays that start on a segment's end point
    seg_b[4] = seg_a[4] + directions[4]  # a segment along a ray
    table = segment_table(seg_a, seg_b).full
    centres = rng.uniform(-1.0, 1.0, (5, 2))
    for max_range in (0.05, 0.7, 5.0):
        expected, _ = cast_rays(origins, directions, seg_a, seg_b, max_range)
        got = np.array([robot_kernels.ray_segment_table_distance(o[0], o[1], d[0], d[1], table, max_range, EPS_T,
                                                                 0.5 + 1e-9) for o, d in zip(origins, directions)])
        np.testing.assert_array_equal(got, expected)
        assert 0 < (expected < max_range).sum() < n_rays
    expected = ray_circle_distance(origins, directions, centres, 0.2)
    got = np.array([[robot_kernels.ray_circle_hit(o[0], o[1], d[0], d[1], c[0], c[1], 0.2 * 0.2) for c in centres]
                    for o, d in zip(origins, directions)])
    np.testing.assert_array_equal(got, expected)
    assert np.isinf(expected).any() and (expected == 0.0).any() and np.isfinite(expected[expected > 0]).any()


def test_interp_kernel_equals_numpy_interp():
    d = np.concatenate([np.linspace(-0.01, 0.07, 5001), sensors.IR_TABLE_DISTANCE, [np.inf]])
    got = np.array([robot_kernels.interp_clamped(x, sensors.IR_TABLE_DISTANCE, sensors._IR_TABLE_VALUE,
                                                 sensors._IR_TABLE_SLOPES, 0.0) for x in d])
    np.testing.assert_array_equal(got, sensors.ir_response(d))


def _state(position, heading):
    state = np.zeros((len(position), 6))
    state[:, 0] = heading
    state[:, 1:3] = position
    return state


def test_rod_and_opponent_kernels_equal_numpy_on_random_poses():
    for k, (arena, position, heading, alive, rng) in enumerate(_scenes(4)):
        n = len(position)
        opponents = rng.random((n, n)) < 0.6
        fov = float(np.radians(rng.uniform(10.0, 180.0)))
        state = _state(position, heading)
        image = np.empty((n, sensors.N_PIXELS))
        kernels.rod_kernel(state, opponents, alive, 0.5 * fov, fov / sensors.N_PIXELS, image)
        expected = sensors.rod_camera(sensors.bearings(position, heading), opponents & alive[None, :], fov)
        np.testing.assert_array_equal(image, expected)
        gap = np.empty(n)
        kernels.nearest_opponent_kernel(state, opponents, alive, gap)
        d = np.hypot(*(position[:, None, :] - position[None, :, :]).transpose(2, 0, 1))
        d = np.where(opponents & alive[None, :], d, np.inf).min(axis=1)
        np.testing.assert_array_equal(gap, np.where(np.isfinite(d), d, 0.0))


def test_observation_kernel_equals_the_numpy_sensors_on_random_poses():
    for arena, position, heading, alive, rng in _scenes(6):
        n = len(position)
        opponents = rng.random((n, n)) < 0.6
        fov = float(np.radians(rng.uniform(10.0, 180.0)))
        walls = segment_table(*arena.segments())
        obs = np.full((n, sensors.N_IR + sensors.N_PIXELS), np.nan, np.float32)
        ir = sensors.compiled_observation(_state(position, heading), alive, opponents, R, walls, fov, obs)
        with compiled.use_compiled(False):
            ir_ref = sensors.sense(position, heading, alive, None, R, *arena.segments())[0]
        image = sensors.rod_camera(sensors.bearings(position, heading), opponents & alive[None, :], fov)
        np.testing.assert_array_equal(ir, ir_ref)
        np.testing.assert_array_equal(obs, np.concatenate([ir_ref, image], axis=1).astype(np.float32))


def test_wheel_command_kernel_equals_numpy():
    rng = np.random.default_rng(7)
    commands = rng.uniform(-1.5, 1.5, (3000, 2))
    moving = rng.random(3000) < 0.7
    clipped, v_left, v_right = np.empty((3000, 2)), np.empty(3000), np.empty(3000)
    robot_kernels.wheel_commands(commands, moving, drive.KHEPERA.max_wheel_speed, clipped, v_left, v_right)
    expected = np.where(moving[:, None], np.clip(commands, -1.0, 1.0), 0.0)
    np.testing.assert_array_equal(clipped, expected)
    for got, want in zip((v_left, v_right), drive.wheel_speeds(expected, drive.KHEPERA.max_wheel_speed)):
        np.testing.assert_array_equal(got, want)


def test_drive_kernel_equals_numpy():
    rng = np.random.default_rng(5)
    n = 3000
    state = rng.normal(0.0, 3.0, (n, 6))  # headings in a strided column, as the simulations read them
    v_left, v_right = drive.wheel_speeds(rng.uniform(-1.0, 1.0, (n, 2)), drive.KHEPERA.max_wheel_speed)
    moving = rng.random(n) < 0.7
    correction = rng.normal(0.0, 0.01, (n, 3))
    (command, velocity), (command_ref, velocity_ref) = _both(
        lambda: drive.commanded_velocities(state[:, 0], v_left, v_right, drive.KHEPERA.axle, moving, correction))
    np.testing.assert_array_equal(command, command_ref)
    np.testing.assert_array_equal(velocity, velocity_ref)
    np.testing.assert_array_equal(command_ref[~moving], 0.0)


@pytest.mark.parametrize("seed", [7, 8])
def test_rollouts_are_the_same_with_the_kernels_on_and_off(seed):
    fast, reference = _both(lambda: rollout_digest(seed, steps=300))
    assert fast == reference
