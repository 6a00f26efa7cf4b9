"""The compiled (numba) kernels of the race step give the numpy reference's floats, bit for bit:
kernel by kernel on thousands of random poses, and over whole seeded rollouts."""

import hashlib

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.envs.race import kernels, sensors
from robo_arena.envs.race.car_dynamics import CarSpec, steer_yaw_gain, substep_velocities
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.simulation import RaceSimulation
from robo_arena.envs.race.track_sensing import track_sensing
from robo_arena.envs.race.tracks import make_track
from robo_arena.sim import compiled
from tests.test_race_determinism import rollout_digest

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

POSES = 3000


def _both(function):
    """``function()`` with the compiled kernels on, then off."""
    with compiled.use_compiled(True):
        fast = function()
    with compiled.use_compiled(False):
        reference = function()
    return fast, reference


def _assert_same(fast, reference):
    for a, b in zip(np.atleast_1d(fast) if not isinstance(fast, tuple) else fast,
                    np.atleast_1d(reference) if not isinstance(reference, tuple) else reference):
        np.testing.assert_array_equal(a, b)


def _poses(track, rng, n, off_axis=1.0, heading_noise=0.6):
    """n positions on the track (up to ``off_axis`` of the half width from the axis), headings
    near the track direction."""
    s = rng.uniform(0.0, track.length, n)
    points, headings = track.point_at(s)
    normals = np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    lateral = rng.uniform(-1.0, 1.0, n) * off_axis * (0.5 * track.width - 1.0)
    return points + lateral[:, None] * normals, headings + rng.normal(0.0, heading_noise, n)


def test_compiled_kernels_are_on_by_default_where_numba_is_installed():
    assert compiled.enabled()


@pytest.mark.parametrize("gearbox", ["automatic", "manual"])
def test_tyre_model_kernel_equals_numpy(gearbox):
    rng = np.random.default_rng(1)
    spec = CarSpec()
    n = POSES
    heading = rng.uniform(-4.0, 4.0, n)
    # strided like the simulation's state rows
    state = rng.normal(0.0, 30.0, (n, 6))
    state[:, 5] = rng.normal(0.0, 1.0, n)
    state[: n // 10, 3:5] *= 1e-3  # near standstill (tanh, the 1e-3 floor)
    velocity = state[:, 3:5].view(np.complex128)[:, 0]
    controls = np.stack([rng.uniform(-1, 1, n), rng.uniform(0, 1, n), rng.uniform(0, 1, n) * (rng.random(n) < 0.3),
                         rng.integers(-1, 7, n)], axis=1)
    steer, throttle, brake, gear_cmd = controls.T
    gear = None if gearbox == "automatic" else np.rint(gear_cmd).astype(np.int64)
    yaw_gain = steer_yaw_gain(spec, steer)
    for dt in (0.025, 1.0 / 60.0, 0.1):
        fast, reference = _both(lambda: substep_velocities(spec, heading, velocity, state[:, 5], yaw_gain, throttle,
                                                           brake, gear, dt))
        _assert_same(fast, reference)


@pytest.mark.parametrize("track_name", ["circuit", "oval", "random"])
def test_rays_kernel_equals_numpy(track_name):
    rng = np.random.default_rng(2)
    track = make_track(track_name, rng)
    sensing = track_sensing(track)
    position, heading = _poses(track, rng, POSES)
    edge = track.project(position).index
    for angles, max_range in ((sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE),
                              (sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE), (sensors.TRACK_RAY_ANGLES, 80.0)):
        fast, reference = _both(lambda: sensing.rangefinders_unchecked(position, heading, edge, angles, max_range))
        assert (reference < max_range).mean() > 0.5  # the rays do hit walls
        _assert_same(fast, reference)
    # the small batches of a race (the SIMD loops' tails), one fan at a time too
    for n in (1, 3, 8):
        fast, reference = _both(lambda: sensing.rangefinders_unchecked(
            position[:n], heading[:n], edge[:n], sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE))
        _assert_same(fast, reference)


@pytest.mark.parametrize("track_name", ["circuit", "random"])
def test_projection_kernel_equals_numpy(track_name):
    rng = np.random.default_rng(3)
    track = make_track(track_name, rng)
    position, _ = _poses(track, rng, POSES, off_axis=1.3)
    exact = track.project(position).index
    for shift, window in ((0, 3), (2, 3), (3, 3), (-4, 6), (5, 4)):
        hint = (exact + shift) % track.num_points  # rim cases included (full search)
        for n in (POSES, 8, 1):
            fast, reference = _both(lambda: kernels.project_near(track, position[:n], hint[:n], window))
            _assert_same(tuple(fast), tuple(reference))


def test_opponents_kernel_equals_numpy_and_the_all_pairs_sensor():
    rng = np.random.default_rng(4)
    for sizes in ((8,) * 40, (1,) * 5, (2, 5, 3, 1, 16), (16,) * 3):
        n = sum(sizes)
        position = rng.normal(0.0, 60.0, (n, 2))
        position[n // 2] = position[0]  # a car on top of another
        heading = rng.uniform(-4.0, 4.0, n)
        present = rng.random(n) < 0.8
        race = np.repeat(np.arange(len(sizes)), sizes)
        fast, reference = _both(lambda: sensors.opponent_distances_by_race(position, heading, present, sizes))
        _assert_same(fast, reference)
        np.testing.assert_array_equal(reference, sensors.opponent_distances(position, heading, present, race))
        rows = rng.choice(n, n // 3, replace=False)
        fast, reference = _both(lambda: sensors.opponent_distances_by_race(position, heading, present, sizes, rows))
        _assert_same(fast, reference)
        np.testing.assert_array_equal(fast, sensors.opponent_distances(position, heading, present, race)[rows])


def test_race_rollout_hash_is_the_same_compiled_or_not():
    fast, reference = _both(lambda: rollout_digest(7, steps=600))
    assert fast == reference


def _batch_digest(n_races, config, steps=150, seed=5):
    """SHA-256 of a batched simulation's observations (all, and some rows), rewards and events."""
    sim = RaceSimulation(config, n_races=n_races)
    rng = np.random.default_rng(seed)
    sim.reset(np.random.default_rng(seed))
    digest = hashlib.sha256()
    for step in range(steps):
        controls = np.column_stack([rng.uniform(-0.4, 0.4, sim.n), rng.uniform(0.3, 1.0, sim.n),
                                    rng.uniform(0.0, 0.2, sim.n), np.ones(sim.n)])
        events = sim.step(controls)
        for array in (sim.observe(), sim.observe(np.arange(1, sim.n, 3)), events.reward, events.crashed,
                      events.finished, sim.lap, sim.net_distance):
            digest.update(np.ascontiguousarray(array).tobytes())
        if step % 50 == 49:
            sim.reset_races(np.arange(0, n_races, 2), rng)
    return digest.hexdigest(), int(sim.crashed.sum())


@pytest.mark.parametrize("sensors_preset", ["torcs", "lasers7"])
def test_batched_race_rollout_is_the_same_compiled_or_not(sensors_preset):
    config = RaceConfig(n_cars=6, sensors=sensors_preset)
    fast, reference = _both(lambda: _batch_digest(5, config))
    assert reference[1] > 0  # cars crashed: the rollout exercises retirements and restarts
    assert fast == reference


def test_env_observations_are_the_same_compiled_or_not_with_parked_cars():
    def rollout():
        env = race_v0.parallel_env(n_cars=8, track="oval", start="spread", reward="kth")
        observations, _ = env.reset(seed=3)
        rng = np.random.default_rng(3)
        seen = []
        for _ in range(200):
            if not env.agents:
                observations, _ = env.reset()
            actions = {agent: np.array([rng.uniform(-1, 1), rng.uniform(0, 1), 0.0]) for agent in env.agents}
            observations, rewards, terminations, truncations, infos = env.step(actions)
            seen.append(hashlib.sha256(repr(sorted((a, o.tobytes(), rewards[a]) for a, o in observations.items()))
                                       .encode()).hexdigest())
        return seen

    fast, reference = _both(rollout)
    assert fast == reference


@pytest.mark.parametrize("preset", ["torcs", "lasers7"])
def test_observations_at_random_poses_are_the_same_compiled_or_not(preset):
    rng = np.random.default_rng(6)
    sim = RaceSimulation(RaceConfig(n_cars=16, sensors=preset), n_races=200)
    sim.reset(np.random.default_rng(6))
    position, heading = _poses(sim.track, rng, sim.n)
    position[0:-1:7] = position[1::7]  # cars on top of each other
    sim.position, sim.heading = position, heading
    sim.velocity = rng.normal(0.0, 40.0, (sim.n, 2))
    sim.projection = sim.track.project(position)
    sim.gear = rng.integers(-1, 7, sim.n)
    sim.alive = rng.random(sim.n) < 0.8
    rows = np.sort(rng.choice(sim.n, 500, replace=False))
    for selection in (None, rows):
        fast, reference = _both(lambda: sim.observe(selection))
        assert np.isfinite(reference).all()
        if preset == "torcs":
            assert (reference[:, 24:] < 1.0).any() and (reference[:, 2:21] < 1.0).all(axis=1).mean() > 0.5
        _assert_same(fast, reference)
