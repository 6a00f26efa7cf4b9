"""The race's sensors: culled rangefinders equal brute force; opponents and layout."""

import math

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.envs.race import sensors
from robo_arena.envs.race.track_sensing import track_sensing
from robo_arena.envs.race.tracks import make_track
from robo_arena.sim.raycast import cast_fans


@pytest.mark.parametrize("track_name", ["circuit", "oval", "random"])
def test_rangefinders_equal_brute_force(track_name):
    track = make_track(track_name, np.random.default_rng(5))
    sensing = track_sensing(track)
    rng = np.random.default_rng(0)
    n = 1500
    s = rng.uniform(0, track.length, n)
    points, headings = track.point_at(s)
    lateral = rng.uniform(-1, 1, n) * (track.width / 2 - 0.95)
    points = points + lateral[:, None] * np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    headings = headings + rng.uniform(-1.3, 1.3, n)
    edges = track.project(points).index
    for angles, max_range in (
        (sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE),
        (sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE),
    ):
        culled = sensing.rangefinders(points, headings, edges, angles, max_range)
        brute, _ = cast_fans(points, headings, angles, sensing.seg_a, sensing.seg_b, max_range)
        np.testing.assert_allclose(culled, brute, atol=0.01)


def test_opponent_sectors():
    # Car 0 at the origin facing +x; car 1 straight ahead 10 m, car 2 to the left 5 m,
    # car 3 behind 20 m (retired, so not seen).
    positions = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 5.0], [-20.0, 0.0]])
    headings = np.zeros(4)
    present = np.array([True, True, True, False])
    sectors = sensors.opponent_distances(positions, headings, present)
    row = sectors[0]
    # Sector k covers bearings (180 - 10 (k + 1), 180 - 10 k]: straight ahead (0 deg) is k = 17
    # (covers (0, 10]] or 18 (covers (-10, 0]); 0 falls in k = 18; left (90 deg) is k = 9.
    assert row[18] == pytest.approx(10.0)
    assert row[9] == pytest.approx(5.0)
    assert np.isinf(np.delete(row, [9, 18])).all()
    # Car 1 sees car 0 straight behind it (180 deg: sector 0) and car 2 behind-left.
    assert sectors[1][0] == pytest.approx(10.0)


def test_observation_layout_and_signs():
    env = race_v0.parallel_env(n_cars=1)
    env.reset(seed=0)
    sim = env.sim
    body = sim.bodies[0]
    point, heading = sim.track.point_at(np.array([20.0]))
    normal = np.array([-math.sin(heading[0]), math.cos(heading[0])])
    body.position = tuple(point[0] + 2.0 * normal)  # 2 m left of the axis
    body.angle = float(heading[0]) - 0.2  # pointing 0.2 rad right of the track direction
    body.velocity = (10.0 * math.cos(body.angle), 10.0 * math.sin(body.angle))
    observations, *_ = env.step({"car_0": np.array([0.0, 0.0, 0.0])})
    obs = observations["car_0"]
    assert obs[0] * math.pi == pytest.approx(0.2, abs=0.02)  # the track turns left of the car
    assert obs[1] == pytest.approx(2.0 / (sim.track.width / 2), abs=0.03)
    assert 0.09 < obs[21] < 0.1  # about 10 m/s forward, / 100
    assert obs[23] == pytest.approx(1 / 6)  # first gear
    # Rangefinders: the left one (index 2, +90 deg) is shorter than the right one (index 20).
    assert obs[2] < obs[20]
    assert np.all(obs[24:60] == 1.0)  # no opponents


def test_sensor_noise_is_seeded_and_bounded():
    env = race_v0.parallel_env(n_cars=2, sensor_noise=1.0)
    first, _ = env.reset(seed=4)
    again, _ = env.reset(seed=4)
    other, _ = env.reset(seed=5)
    np.testing.assert_array_equal(first["car_0"], again["car_0"])
    assert not np.array_equal(first["car_0"], other["car_0"])
    assert env.observation_space("car_0").contains(first["car_0"])


@pytest.mark.parametrize("track_name", ["circuit", "oval"])
def test_unpadded_distance_kernel_equals_padded_cast(track_name):
    """SegmentCuller.cast_fans(return_index=False) (each fan's own candidates, end-point side
    test) gives the distances of the padded (C, A, K) kernel; so does the simulation's
    unchecked entry point."""
    track = make_track(track_name)
    sensing = track_sensing(track)
    culler = sensing.culler
    rng = np.random.default_rng(11)
    n = 400
    points, headings = track.point_at(rng.uniform(0, track.length, n))
    lateral = rng.uniform(-1, 1, n) * (track.width / 2 - 0.95)
    points = points + lateral[:, None] * np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    headings = headings + rng.uniform(-1.3, 1.3, n)
    edges = track.project(points).index
    stations = sensing.station_of_edge[edges]
    for angles, max_range in (
        (sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE),
        (sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE),
    ):
        fast, index = culler.cast_fans(points, headings, angles, stations, max_range, return_index=False)
        padded, _ = culler.cast_fans(points, headings, angles, stations, max_range, return_index=True)
        assert index is None
        np.testing.assert_allclose(fast, padded, rtol=0, atol=1e-9)
        assert np.array_equal(fast == max_range, padded == max_range)  # misses are exactly max_range
        for size in (1, 8):  # the simulation's call, a car or a race at a time
            unchecked = sensing.rangefinders_unchecked(points[:size], headings[:size], edges[:size], angles, max_range)
            np.testing.assert_allclose(unchecked, padded[:size], rtol=0, atol=1e-9)


@pytest.mark.parametrize("track_name", ["circuit", "oval"])
def test_laser_table_gives_the_long_tables_distances_bit_for_bit(track_name):
    """The lasers (50 m) use their own, smaller culling table; its distances are those of the
    200 m table exactly, for cars pointing any way."""
    track = make_track(track_name)
    sensing = track_sensing(track)
    short_stations, short = sensing.tables(sensors.LASER_RANGE)
    long_stations, long_ = sensing.tables(sensors.TORCS_RANGE)
    assert short is not long_ and long_ is sensing.culler
    assert short.counts.mean() < 0.9 * long_.counts.mean()  # fewer candidates a fan
    rng = np.random.default_rng(12)
    n = 3000
    points, headings = track.point_at(rng.uniform(0, track.length, n))
    lateral = rng.uniform(-1, 1, n) * (track.width / 2 - 0.95)
    points = points + lateral[:, None] * np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    headings = headings + rng.uniform(-np.pi, np.pi, n)
    edges = track.project(points).index
    angles, max_range = sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE
    got = sensing.rangefinders_unchecked(points, headings, edges, angles, max_range)
    expected = long_.fan_distances(points, headings, angles, long_stations[edges], max_range)
    np.testing.assert_array_equal(got, expected)
    assert (got < max_range).mean() > 0.3  # the test sees walls, not only misses
    with pytest.raises(ValueError, match="exceeds the culling range 200"):
        sensing.tables(250.0)


@pytest.mark.parametrize("track_name", ["circuit", "oval", "random"])
def test_project_near_equals_project(track_name):
    """The simulation's unchecked projection gives project()'s result bit for bit, including
    points whose hint is stale (nearest edge on the window's rim: full search)."""
    track = make_track(track_name, np.random.default_rng(2))
    rng = np.random.default_rng(9)
    n = 4000
    points, _ = track.point_at(rng.uniform(0, track.length, n))
    points = points + rng.normal(0.0, 3.0, points.shape)
    hint = (track.project(points).index + rng.integers(-12, 13, n)) % track.num_points
    for window in (0, 1, 7):
        expected = track.project(points, hint, window=window)
        got = track.project_near(points, hint, window)
        for field, a, b in zip(expected._fields, expected, got):
            np.testing.assert_array_equal(a, b, err_msg=field)


def test_observe_races_stacked_equals_one_by_one():
    """Several races on one track, observed in one call, see what each race sees alone."""
    from robo_arena.envs.race.simulation import observe_races

    envs = [race_v0.parallel_env(n_cars=n) for n in (3, 1, 5)]
    for seed, env in enumerate(envs):
        env.reset(seed=seed)
        for _ in range(30):
            env.step({agent: np.array([0.1 * (seed - 1), 0.8, 0.0]) for agent in env.agents})
    sims = [env.sim for env in envs]
    stacked = observe_races(sims)
    alone = np.concatenate([sim.observe() for sim in sims])
    np.testing.assert_allclose(stacked, alone, rtol=0, atol=1e-6)
