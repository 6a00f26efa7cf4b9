"""The compiled (numba) kernels of the race step give the numpy reference's floats, bit for bit:
kernel by kernel on thousands of random poses, and over whole seeded rollouts."""

import hashlib

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.envs.race import kernels, sensors
from robo_arena.envs.race.car_dynamics import CarSpec, steer_yaw_gain, substep_from_state, substep_velocities
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.env import car_infos
from robo_arena.envs.race.simulation import RaceSimulation
from robo_arena.envs.race.track_sensing import track_sensing
from robo_arena.envs.race.tracks import make_track
from robo_arena.sim import compiled
from robo_arena.envs.race.heuristic import RaceBBR
from tests.rollout_hash import hash_step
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


def _random_states(rng, n):
    """(n, 6) states ``angle, x, y, vx, vy, omega`` as a read gives them, a tenth near standstill."""
    state = rng.normal(0.0, 30.0, (n, 6))
    state[:, 0] = rng.uniform(-4.0, 4.0, n)
    state[:, 5] = rng.normal(0.0, 1.0, n)
    state[: n // 10, 3:5] *= 1e-3
    return state


def _random_controls(rng, n):
    return np.stack([rng.uniform(-1, 1, n), rng.uniform(0, 1, n), rng.uniform(0, 1, n) * (rng.random(n) < 0.3),
                     rng.integers(-1, 7, n)], axis=1)


def test_step_start_kernel_equals_numpy():
    rng = np.random.default_rng(11)
    spec = CarSpec()
    for n in (POSES, 8, 1):
        for racing_share in (0.8, 1.0, 0.0):
            controls = _random_controls(rng, n)
            alive = rng.random(n) < racing_share
            velocity = _random_states(rng, n)[:, 3:5]  # strided, as the simulation's
            masked, steer_tan = np.empty((n, 4)), np.empty(n)
            top = kernels.step_controls_kernel(controls, alive, velocity, spec.max_steer, masked, steer_tan)
            reference = np.where(alive[:, None], controls, 0.0)
            np.testing.assert_array_equal(masked, reference)
            yaw_gain = np.tan(steer_tan) * (1.0 / spec.wheelbase)
            np.testing.assert_array_equal(yaw_gain, steer_yaw_gain(spec, reference[:, 0]))
            speed = np.hypot(velocity[:, 0], velocity[:, 1])
            assert top == float(speed.max(where=alive, initial=0.0))
    velocity[0] = np.nan  # numpy's max propagates NaN, and so does the kernel
    assert np.isnan(kernels.step_controls_kernel(controls, np.ones(1, bool), velocity, 1.0, masked, steer_tan))


@pytest.mark.parametrize("gearbox", ["automatic", "manual"])
def test_substep_from_a_state_read_equals_numpy(gearbox):
    """The simulation's compiled sub-step (car frame, yaw gain and parking in the kernel) gives
    numpy's tyre model, with the rows of parked cars zeroed."""
    rng = np.random.default_rng(12)
    spec = CarSpec()
    for n in (POSES, 8, 3, 1):
        state = _random_states(rng, n)
        controls = np.where((rng.random(n) < 0.9)[:, None], _random_controls(rng, n), 0.0)
        racing = rng.random(n) < 0.85
        gear = None if gearbox == "automatic" else np.rint(controls[:, 3]).astype(np.int64)
        steer_tan = np.tan(controls[:, 0] * spec.max_steer)
        for dt in (0.025, 1.0 / 60.0, 0.1):
            out, gear_out = np.empty((n, 3)), np.empty(n, np.int64)
            substep_from_state(spec, state, steer_tan, controls, gear, racing, dt, out, gear_out, np.empty(n))
            with compiled.use_compiled(False):
                velocity = state[:, 3:5].view(np.complex128)[:, 0]
                reference, reference_gear = substep_velocities(
                    spec, state[:, 0], velocity, state[:, 5], steer_yaw_gain(spec, controls[:, 0]), controls[:, 1],
                    controls[:, 2], gear, dt)
            reference[~racing] = 0.0
            np.testing.assert_array_equal(out, reference)
            np.testing.assert_array_equal(gear_out, reference_gear)


@pytest.mark.parametrize("reward", ["progress", "kth"])
def test_end_of_step_kernel_equals_numpy_progress_laps_and_reward(reward):
    """Projection, progress, laps (timers, clean laps, finishing) and reward of a control step's
    end: the compiled kernel against the numpy path, on many cars moved by up to a few edges
    (hints on the projection window's rim included) around the start line and lap ends."""
    rng = np.random.default_rng(13)
    fast, reference = (RaceSimulation(RaceConfig(n_cars=16, reward=reward, max_laps=2), n_races=40) for _ in range(2))
    for sim in (fast, reference):
        sim.reset(np.random.default_rng(13))
    n, track = fast.n, fast.track
    for shift in (0, 1, fast.projection_window + 2):
        position, _ = _poses(track, rng, n, off_axis=1.2)
        exact = track.project(position)
        lap = rng.integers(0, 2, n)
        alive_before = rng.random(n) < 0.9
        crashed = alive_before & (rng.random(n) < 0.1)
        contact = rng.random(n) < 0.2
        state = {
            "position": position,
            "track_index": (exact.index + rng.integers(-shift, shift + 1, n)) % track.num_points,
            "s": np.mod(exact.s - rng.uniform(-1.0, 4.0, n), track.length),
            "lap": lap,
            # around the start line (net 0) or a lap's end, metres behind or past it
            "net_distance": np.where(rng.random(n) < 0.3, 0.0, (lap + 1) * track.length) - rng.uniform(-3, 6, n),
            "car_steps": rng.integers(1, 5000, n),
            "lap_dirty": rng.random(n) < 0.3,
            "alive": alive_before & ~crashed,
        }
        for sim in (fast, reference):
            for name, value in state.items():
                setattr(sim, name, value.copy())
        with compiled.use_compiled(True):
            finished, rewards = fast._advance_compiled(alive_before, crashed, contact)
            if rewards is None:
                rewards = fast._reward(alive_before, crashed)
        with compiled.use_compiled(False):
            reference_finished = reference._update_progress(alive_before & ~crashed, contact)
            reference_rewards = reference._reward(alive_before, crashed)
        assert reference_finished.any() and (reference.lap > lap).sum() > 10  # laps were booked
        np.testing.assert_array_equal(finished, reference_finished)
        np.testing.assert_array_equal(rewards, reference_rewards)
        for name in ("s", "track_index", "progress", "net_distance", "lap", "clean_laps", "lap_dirty",
                     "lap_start_time", "alive", "finished"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(reference, name), err_msg=name)
        _assert_same(tuple(fast.projection), tuple(reference.projection))
        assert fast.lap_times == reference.lap_times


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


@pytest.mark.parametrize("stall_distance", [None, 5.0])
def test_info_dicts_are_the_same_compiled_or_not(stall_distance):
    """Keys, values and their types, with tied distances (positions shared) across races."""
    rng = np.random.default_rng(14)
    sim = RaceSimulation(RaceConfig(n_cars=5, stall_distance=stall_distance), n_races=30)
    sim.reset(np.random.default_rng(14))
    sim.net_distance = np.round(rng.normal(0.0, 30.0, sim.n) / 10) * 10  # ties
    sim.lap = rng.integers(0, 3, sim.n)
    sim.clean_laps = rng.integers(0, 3, sim.n)
    sim.damage = rng.uniform(0, 100, sim.n)
    sim.crashed, sim.finished, sim.stalled = (rng.random((3, sim.n)) < 0.2)
    sim.lap_times = [list(rng.uniform(20, 30, lap)) for lap in sim.lap]
    for rows in (list(range(sim.n)), rng.choice(sim.n, 40).tolist(), [], [0, -1, -7]):
        fast, reference = _both(lambda: car_infos(sim, rows))
        assert repr(fast) == repr(reference)
        assert [list(info) for info in fast] == [list(info) for info in reference]  # key order too
        assert all(info["race_position"] == position for info, position in zip(fast, sim.race_positions(rows)))
    with pytest.raises(IndexError), compiled.use_compiled(True):
        car_infos(sim, [sim.n])


def _driving_rollout(config, seed=5, steps=300):
    """SHA-256 of a seeded rollout of random driving (full-ish throttle, so that cars crash),
    resets included, and the count of each way an agent's episode ended."""
    env = race_v0.parallel_env(**config)
    space = env.action_space(env.possible_agents[0])
    rng = np.random.default_rng(seed)
    digest = hashlib.sha256()
    ends = {"crashed": 0, "finished": 0, "stalled": 0, "truncated": 0}
    env.reset(seed=seed)
    for _ in range(steps):
        if not env.agents:
            env.reset()
        if hasattr(space, "nvec"):
            actions = {agent: rng.integers(0, space.nvec) for agent in env.agents}
        else:
            actions = {agent: np.array([rng.uniform(-1, 1), rng.uniform(0.5, 1), rng.uniform(0, 0.1),
                                        rng.uniform(-1, 6)][: space.shape[0]]) for agent in env.agents}
        step = env.step(actions)
        hash_step(digest, *step)
        digest.update(env.state().tobytes())
        for agent, info in step[4].items():
            for key in ("crashed", "finished", "stalled"):
                ends[key] += bool(info.get(key)) and (step[2][agent] or step[3][agent])
            ends["truncated"] += step[3][agent]
    return digest.hexdigest(), ends


@pytest.mark.parametrize("config", [
    dict(n_cars=1),
    dict(n_cars=8),
    dict(n_cars=3, gearbox="manual", crash="damage", damage_model="impulse", max_steps=120),
    dict(n_cars=4, start="spread", reward="kth", stall_distance=20.0, stall_seconds=2.0),
    dict(n_cars=2, track="kth_circuit", action_type="discrete", max_steps=100),
], ids=["1car", "8cars", "manual-damage", "kth-stall", "discrete"])
def test_env_rollouts_of_the_default_sensors_are_the_same_compiled_or_not(config):
    """Whole episodes (observations, rewards, flags, infos, state) of the compiled step and
    observation against numpy's, with crashes, damage, stalls and resets."""
    fast, reference = _both(lambda: _driving_rollout(config))
    assert reference[1]["crashed"] + reference[1]["truncated"] > 0  # episodes ended
    assert fast == reference


def test_laps_of_the_bbr_driver_are_the_same_compiled_or_not():
    def laps():
        env = race_v0.parallel_env(n_cars=2, max_laps=1, car_collisions=False, max_steps=1200)
        driver = RaceBBR.for_env(env)
        observations, _ = env.reset(seed=2)
        digest = hashlib.sha256()
        while env.agents:
            step = env.step(driver({agent: observations[agent] for agent in env.agents}))
            hash_step(digest, *step)
            observations = step[0]
        return digest.hexdigest(), env.sim.lap.tolist(), [len(times) for times in env.sim.lap_times]

    fast, reference = _both(laps)
    assert reference[1] == [1, 1]  # both cars finished their lap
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
