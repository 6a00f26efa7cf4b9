"""race_v0(dynamics="kinematic"): seed 003's motion controller, action sets, raw lasers and circuit."""

import functools
import hashlib
import math
import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

from robo_arena import race_v0
from robo_arena.envs.race.actions import threshold_indices
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.simulation import RaceSimulation
from robo_arena.envs.race.kth_circuit import U_CURVE_RADIUS, U_CURVE_S
from robo_arena.envs.race.tracks import make_track
from tests.rollout_hash import hash_step

KINEMATIC = dict(dynamics="kinematic", track="kth_circuit", sensors="lasers7_raw")


@pytest.mark.parametrize("action_type", ["discrete", "thresholds", "continuous"])
@pytest.mark.parametrize("n_cars", [1, 4])
def test_parallel_api(action_type, n_cars):
    env = race_v0.parallel_env(n_cars=n_cars, action_type=action_type, **KINEMATIC)
    parallel_api_test(env, num_cycles=300)
    env.close()


def test_parallel_api_with_torcs_sensors():
    env = race_v0.parallel_env(n_cars=3, dynamics="kinematic", action_type="discrete")
    parallel_api_test(env, num_cycles=200)
    env.close()


def test_parallel_seed_test_passes():
    parallel_seed_test(functools.partial(race_v0.parallel_env, n_cars=4, sensor_noise=0.1, **KINEMATIC),
                       num_cycles=100)


def _rollout_digest(seed: int, steps: int = 600) -> str:
    env = race_v0.parallel_env(n_cars=4, action_type="thresholds", max_steps=200, **KINEMATIC)
    action_rng = np.random.default_rng(seed + 1000)
    digest = hashlib.sha256()
    env.reset(seed=seed)
    for _ in range(steps):
        if not env.agents:
            env.reset()
        actions = {agent: action_rng.uniform(0.0, 1.0, 2) for agent in env.agents}
        hash_step(digest, *env.step(actions))
    env.close()
    return digest.hexdigest()


def test_same_seed_same_trajectory():
    assert _rollout_digest(5) == _rollout_digest(5)
    assert _rollout_digest(5, steps=100) != _rollout_digest(6, steps=100)


def test_reset_with_a_seed_restores_the_start():
    env = race_v0.parallel_env(n_cars=2, start="spread", **KINEMATIC)
    first, _ = env.reset(seed=3)
    for _ in range(30):
        if env.agents:
            env.step({agent: np.array([0.3, 1.0, 0.0]) for agent in env.agents})
    assert env.sim.kinematic.speed.any() or env.sim.crashed.any()
    again, _ = env.reset(seed=3)
    for agent in first:
        np.testing.assert_array_equal(first[agent], again[agent])
    np.testing.assert_array_equal(env.sim.kinematic.speed, 0.0)


# Discrete heads: (steer, throttle) indices; 1 = right / accelerate, 2 = left / decelerate.
@pytest.mark.parametrize("turn_step_deg, speed_step", [(5.0, 0.5), (2.0, 1.25)])
def test_heading_and_speed_change_by_exactly_the_increments(turn_step_deg, speed_step):
    env = race_v0.parallel_env(n_cars=1, action_type="discrete", turn_step_deg=turn_step_deg,
                               speed_step=speed_step, **KINEMATIC)
    env.reset(seed=0)
    sim = env.sim
    increment = math.radians(turn_step_deg)
    plan = [(0, 1)] * 6 + [(2, 1)] * 3 + [(1, 0)] * 4 + [(0, 2)] * 2 + [(1, 2)] * 2 + [(0, 0)] * 2
    expected_sign = {0: 0.0, 1: -1.0, 2: 1.0}  # steer: right turns clockwise (heading decreases)
    speed_sign = {0: 0.0, 1: 1.0, 2: -1.0}
    for steer, throttle in plan:
        heading, speed, position = float(sim.heading[0]), float(sim.kinematic.speed[0]), sim.position[0].copy()
        env.step({"car_0": np.array([steer, throttle])})
        new_heading = heading + expected_sign[steer] * increment
        new_speed = speed + speed_sign[throttle] * speed_step
        assert sim.heading[0] == new_heading  # bit for bit: one addition of the increment
        assert sim.kinematic.speed[0] == new_speed
        # The car then moves along its new heading at its new speed for the whole step.
        moved = sim.position[0] - position
        np.testing.assert_allclose(moved, new_speed * sim.dt * np.array([math.cos(new_heading), math.sin(new_heading)]),
                                   atol=1e-9)
        np.testing.assert_allclose(np.hypot(*sim.velocity[0]), new_speed, atol=1e-9)


def test_speed_stays_between_zero_and_the_cap():
    env = race_v0.parallel_env(n_cars=1, action_type="discrete", max_speed=2.0, speed_step=0.75, **KINEMATIC)
    env.reset(seed=0)
    speeds = []
    for throttle in [1] * 5 + [2] * 5:
        env.step({"car_0": np.array([0, throttle])})
        speeds.append(float(env.sim.kinematic.speed[0]))
    assert speeds == [0.75, 1.5, 2.0, 2.0, 2.0, 1.25, 0.5, 0.0, 0.0, 0.0]


def test_thresholds_follow_the_papers_ranges():
    outputs = np.array([[0.0, 0.2], [0.205, 0.21], [0.4, 0.6], [0.605, 0.61], [0.8, 1.0]])
    np.testing.assert_array_equal(threshold_indices(outputs), [[0, 0], [1, 1], [1, 1], [2, 2], [2, 2]])
    # float32 outputs (the action space's type; what a network gives) read the same, 0.2 included
    np.testing.assert_array_equal(threshold_indices(outputs.astype(np.float32).astype(np.float64)),
                                  [[0, 0], [1, 1], [1, 1], [2, 2], [2, 2]])


@pytest.mark.parametrize("outputs, turn, accel", [
    ([0.1, 0.1], 0.0, 0.0), ([0.5, 0.5], -1.0, 1.0), ([0.9, 0.9], 1.0, -1.0), ([0.3, 0.7], -1.0, -1.0),
])
def test_threshold_actions_drive_the_car(outputs, turn, accel):
    env = race_v0.parallel_env(n_cars=1, action_type="thresholds", **KINEMATIC)
    env.reset(seed=0)
    sim = env.sim
    env.step({"car_0": np.array([0.1, 0.5])})  # some speed first
    env.step({"car_0": np.array([0.1, 0.5])})
    heading, speed = float(sim.heading[0]), float(sim.kinematic.speed[0])
    env.step({"car_0": np.array(outputs, np.float32)})
    assert sim.heading[0] == heading + turn * math.radians(5.0)
    assert sim.kinematic.speed[0] == speed + accel * 0.5


OUTER_CENTRE = np.array([40.0, 15.0])  # centre of kth_circuit's first curve (radius 15 m, outer wall at 20 m)


@pytest.mark.parametrize("max_speed, speed_step, control_hz",
                         [(15.0, 0.5, 20.0), (100.0, 100.0, 20.0), (100.0, 100.0, 2.0)])
def test_a_car_at_top_speed_crashes_into_the_wall_and_never_passes_it(max_speed, speed_step, control_hz):
    """Straight on at the first curve's outer wall: at the default cap (15 m/s) and at the
    largest allowed (100 m/s: 5 m a step at 20 Hz, 50 m at 2 Hz, far more than the car's length)."""
    env = race_v0.parallel_env(n_cars=1, action_type="discrete", max_speed=max_speed, speed_step=speed_step,
                               control_hz=control_hz, max_steps=1000, **KINEMATIC)
    env.reset(seed=0)
    sim = env.sim
    speeds, wall_radius = [], 20.0 - 0.1  # the outer wall's inner face
    while env.agents:
        _, _, terminations, _, infos = env.step({"car_0": np.array([0, 1])})
        speeds.append(float(sim.kinematic.speed[0]))
        # The car's centre stays inside the wall by at least half its width.
        if sim.position[0, 0] > OUTER_CENTRE[0]:
            assert np.hypot(*(sim.position[0] - OUTER_CENTRE)) < wall_radius - 0.9
    assert infos["car_0"]["crashed"] and terminations["car_0"]
    assert speeds[-1] == max_speed  # it hit the wall at top speed
    assert sim.position[0, 0] > OUTER_CENTRE[0]  # ... in the curve, not somewhere else


def _follow_centreline(env, direction: float, steps: int, speed: float = 8.0, turn_round_speed: float = 1.0,
                       may_crash: bool = False):
    """Drive car_0 with continuous actions toward the centreline point 8 m ahead (direction +1)
    or behind (-1) along the track at ``speed`` (``turn_round_speed`` while the heading is more
    than 0.5 rad off, as when it turns round); returns the last info."""
    sim = env.sim
    turn_step = math.radians(env.config.turn_step_deg)
    for _ in range(steps):
        target, _ = sim.track.point_at(np.array([sim.s[0] + direction * 8.0]) % sim.track.length)
        offset = target[0] - sim.position[0]
        error = (math.atan2(offset[1], offset[0]) - sim.heading[0] + math.pi) % (2 * math.pi) - math.pi
        steer = float(np.clip(error / turn_step, -1.0, 1.0))
        target_speed = speed if abs(error) < 0.5 else turn_round_speed
        accel = float(np.clip((target_speed - sim.kinematic.speed[0]) / env.config.speed_step, -1.0, 1.0))
        _, _, _, _, infos = env.step({"car_0": np.array([steer, max(accel, 0.0), max(-accel, 0.0)])})
        assert may_crash or not infos["car_0"]["crashed"]
        if not env.agents:
            break
    return infos["car_0"]


def test_the_u_curve_is_where_full_speed_fails():
    """The same centreline follower laps at 12 m/s but crashes in the U-curve at the 15 m/s cap
    (the U needs v <= 12.2 m/s on its axis; the gentler curves before and after take 15 m/s)."""
    for speed, crashes in ((12.0, False), (15.0, True)):
        env = race_v0.parallel_env(n_cars=1, max_laps=1, max_steps=3000, **KINEMATIC)
        env.reset(seed=0)
        info = _follow_centreline(env, +1.0, 3000, speed=speed, turn_round_speed=speed, may_crash=True)
        assert info["crashed"] == crashes and info["lap"] == (0 if crashes else 1)
        if crashes:
            s = float(env.sim.s[0])
            assert U_CURVE_S < s < U_CURVE_S + math.pi * U_CURVE_RADIUS + 5.0  # in the U (or just out of it)


def test_laps_count_forward():
    env = race_v0.parallel_env(n_cars=1, max_laps=2, max_steps=5000, **KINEMATIC)
    env.reset(seed=0)
    info = _follow_centreline(env, +1.0, 5000)
    assert info["finished"] and info["lap"] == 2 and info["clean_laps"] == 2
    length = env.sim.track.length
    assert abs(info["distance"] - (2 * length + 6.0)) < 2.0  # the grid gap + two laps


def test_driving_the_lap_backwards_counts_no_lap():
    env = race_v0.parallel_env(n_cars=1, max_laps=1, max_steps=5000, **KINEMATIC)
    env.reset(seed=0)
    length = env.sim.track.length
    info = _follow_centreline(env, -1.0, int(2.3 * length / (8.0 * env.sim.dt)))
    assert info["lap"] == 0 and not info["finished"]
    assert info["distance"] < -2 * length  # it did drive two laps the wrong way


def test_raw_lasers_are_metres_up_to_the_range():
    env = race_v0.parallel_env(n_cars=1, **KINEMATIC)
    observations, _ = env.reset(seed=0)
    obs = observations["car_0"]
    assert obs.shape == (7,) and env.observation_space("car_0").high.tolist() == [8.0] * 7
    # On the grid, 2.5 m left of the axis of a 10 m wide straight, facing along it.
    # +90 deg (left) and -90 deg (right); the walls are merged within 5 cm
    np.testing.assert_allclose(obs[[0, 6]], [2.5, 7.5], atol=0.05)
    assert obs[3] == obs[4] == 8.0  # ahead and 30 deg right: no wall within 8 m
    wide = race_v0.parallel_env(n_cars=1, laser_range=30.0, **KINEMATIC)
    observations, _ = wide.reset(seed=0)
    assert wide.observation_space("car_0").high.tolist() == [30.0] * 7
    np.testing.assert_allclose(observations["car_0"][4], 7.5 / math.sin(math.radians(30.0)), atol=0.1)


def test_kth_circuit_puts_the_u_curve_after_a_gentler_curve():
    track = make_track("kth_circuit")
    assert track.width == 10.0 and 300.0 < track.length < 350.0
    s = track.cumulative[:-1] if len(track.cumulative) > track.num_points else track.cumulative
    sharp = np.abs(track.curvature) > 1.0 / 8.0
    first_sharp = float(s[np.argmax(sharp)])
    assert abs(first_sharp - U_CURVE_S) < 2.0
    curved_before = np.abs(track.curvature[s < U_CURVE_S - 1.0]) > 1.0 / 20.0
    assert curved_before.any()  # a curve comes first
    assert 1.0 / np.abs(track.curvature).max() == pytest.approx(U_CURVE_RADIUS, rel=0.05)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(dynamics="hover"), ["dynamics", "hover", "single_track", "kinematic"]),
        (dict(turn_step_deg=-1.0), ["turn_step_deg", "-1.0", "0.0", "90"]),
        (dict(speed_step=-0.5), ["speed_step", "-0.5", "0.0"]),
        (dict(max_speed=0.0), ["max_speed", "0.0", "> 0"]),
        (dict(sensors="lasers7_raw", laser_range=0.0), ["laser_range", "0.0", "> 0"]),
        (dict(sensors="lasers7", laser_range=-3.0), ["laser_range", "-3.0", "> 0"]),
        (dict(sensors="lasers7_raw", laser_range=float("inf")), ["laser_range", "finite"]),
        (dict(laser_range=8.0), ["laser_range", "torcs", "lasers7_raw"]),
        (dict(dynamics="kinematic", gearbox="manual"), ["gearbox", "kinematic"]),
        (dict(action_type="thresholds", gearbox="manual"), ["gearbox", "thresholds"]),
        (dict(action_type="wheel"), ["action_type", "thresholds"]),
        (dict(sensors="sonar"), ["sensors", "lasers7_raw"]),
    ],
)
def test_bad_arguments_name_the_argument_and_what_is_allowed(kwargs, words):
    with pytest.raises(ValueError) as excinfo:
        race_v0.parallel_env(**kwargs)
    message = str(excinfo.value)
    for word in words:
        assert word in message, f"{word!r} missing from {message!r}"


def test_kth_reward_uses_the_safe_distance_on_the_circuit():
    """+1 a step for a centred car (its sides 4.05 m from the walls), -5 r for a grid car 2.5 m off
    the axis (1.55 m from the wall, inside the 2.5 m safe distance), -100 r at the crash."""
    centred = race_v0.parallel_env(n_cars=1, reward="kth", start="spread", action_type="discrete", **KINEMATIC)
    centred.reset(seed=0)
    _, rewards, *_ = centred.step({"car_0": np.array([0, 0])})
    assert rewards["car_0"] == 1.0
    grid = race_v0.parallel_env(n_cars=1, reward="kth", action_type="discrete", **KINEMATIC)
    grid.reset(seed=0)
    _, rewards, *_ = grid.step({"car_0": np.array([0, 0])})
    assert rewards["car_0"] == pytest.approx(-5 * 0.1)
    while grid.agents:
        _, rewards, terminations, _, _ = grid.step({"car_0": np.array([2, 1])})  # full left into the wall
    assert terminations["car_0"] and rewards["car_0"] == pytest.approx(-100 * 0.1)


def test_aec_api():
    env = race_v0.env(n_cars=2, action_type="thresholds", **KINEMATIC)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        api_test(env, num_cycles=100)
    env.close()


def test_a_batch_of_races_drives_each_race_alike():
    """RaceSimulation(n_races=2): the kinematic speeds live per car, restarts clear them race by race."""
    config = RaceConfig(n_cars=2, **KINEMATIC)
    sim = RaceSimulation(config, n_races=2)
    sim.reset(np.random.default_rng(0))
    controls = np.zeros((4, 4))
    controls[:, 1] = 1.0  # accelerate
    controls[:, 0] = [0.0, 0.5, 0.0, 0.5]
    for _ in range(20):
        sim.step(controls)
    np.testing.assert_array_equal(sim.position[:2], sim.position[2:])
    np.testing.assert_array_equal(sim.kinematic.speed, [10.0] * 4)
    sim.reset_races([1], np.random.default_rng(1))
    np.testing.assert_array_equal(sim.kinematic.speed, [10.0, 10.0, 0.0, 0.0])
