"""Sensor geometry: distance sensors respond only within range and only in their direction,
see walls, obstacles and robots; light sensors peak toward the light and fall with distance;
the slab ray caster agrees with the shared segment ray caster."""

import numpy as np
import pytest

from robo_arena import phototaxis_v0
from robo_arena.envs.phototaxis import sensors
from robo_arena.sim.drive import KHEPERA
from robo_arena.sim.raycast import cast_fans

R = KHEPERA.radius
W, H = 1.0, 0.8  # default arena
FAR = (0.9, 0.7)  # a light position out of the way


def _observe(start, light=FAR, **kwargs):
    env = phototaxis_v0.parallel_env(**dict(dict(n_obstacles=0), **kwargs))
    observations, _ = env.reset(seed=0, options={"start": start, "light": light})
    return observations, env


@pytest.mark.parametrize("gap", [0.0005, 0.01, 0.05, 0.1, 0.149, 0.151, 0.2, 0.4])
def test_front_distance_sensor_against_a_wall_reads_within_range_only(gap):
    x = W - R - gap  # facing the right-hand wall, the rim ``gap`` metres from it
    observations, _ = _observe({"robot_0": (x, 0.4, 0.0)})
    front = observations["robot_0"][1]
    expected = max(0.0, 1.0 - gap / 0.15)
    assert front == pytest.approx(expected, abs=1e-6)
    assert (front > 0) == (gap < 0.15)
    # the side sensors look at 45 degrees: the wall is sqrt(2) x gap away along them
    side = observations["robot_0"][[0, 2]]
    d_side = (gap + R) * np.sqrt(2.0) - R
    np.testing.assert_allclose(side, max(0.0, 1.0 - d_side / 0.15), atol=1e-6)


def test_sensor_range_argument_sets_the_range():
    observations, _ = _observe({"robot_0": (W - R - 0.1, 0.4, 0.0)}, sensor_range=0.05)
    assert observations["robot_0"][1] == 0.0
    observations, _ = _observe({"robot_0": (W - R - 0.1, 0.4, 0.0)}, sensor_range=0.3)
    assert observations["robot_0"][1] == pytest.approx(1.0 - 0.1 / 0.3, abs=1e-6)


@pytest.mark.parametrize("index, heading_deg", [(0, -45.0), (1, 0.0), (2, 45.0)])
def test_each_distance_sensor_sees_only_its_direction(index, heading_deg):
    """With the robot 5 cm from the right-hand wall, turn so that sensor ``index`` points at it."""
    heading = np.deg2rad(heading_deg)
    observations, _ = _observe({"robot_0": (W - R - 0.05, 0.4, heading)})
    reading = observations["robot_0"][:3]
    assert reading[index] == pytest.approx(1.0 - 0.05 / 0.15, abs=1e-6)
    others = np.delete(reading, index)
    assert (others < reading[index]).all()


def _free_spot_facing_a_box(gap):
    """(seed, start pose) of a robot whose rim is ``gap`` m in front of an obstacle's left face,
    with nothing else nearer."""
    env = phototaxis_v0.parallel_env()
    for seed in range(20):
        env.reset(seed=seed)
        layout = env.sim.layout
        for xmin, ymin, xmax, ymax in layout.boxes:
            spot = np.array([xmin - R - gap, 0.5 * (ymin + ymax)])
            if layout.clearance(spot)[0] >= R + gap - 1e-9 and np.hypot(*(spot - layout.light)) > 0.1:
                return seed, (float(spot[0]), float(spot[1]), 0.0)
    raise AssertionError("no layout with a free spot in front of an obstacle")


def test_distance_sensors_see_obstacles():
    seed, pose = _free_spot_facing_a_box(0.06)
    env = phototaxis_v0.parallel_env()
    env.reset(seed=seed)
    observations, _ = env.reset(seed=seed, options={"start": {"robot_0": pose}})
    assert observations["robot_0"][1] == pytest.approx(1.0 - 0.06 / 0.15, abs=1e-6)


def test_distance_sensors_see_other_robots_but_not_robots_out_of_the_run():
    # two robots face to face, 4 cm between the rims, in an empty arena
    start = {"robot_0": (0.3, 0.4, 0.0), "robot_1": (0.3 + 2 * R + 0.04, 0.4, np.pi)}
    observations, env = _observe(start, n_robots=2, light=(0.3 + 2 * R + 0.04 - 0.016, 0.44))
    for agent in ("robot_0", "robot_1"):
        assert observations[agent][1] == pytest.approx(1.0 - 0.04 / 0.15, abs=1e-6)
    # robot_1 is next to the light: it reaches it in the first step and leaves the run
    observations, _, terminations, _, _ = env.step({"robot_0": np.array([0.0]), "robot_1": np.array([0.0])})
    assert terminations["robot_1"] and not terminations["robot_0"]
    assert observations["robot_0"][1] == 0.0


def test_slab_ray_caster_matches_the_segment_ray_caster():
    rng = np.random.default_rng(0)
    for seed in range(10):
        env = phototaxis_v0.parallel_env(n_obstacles=15)
        env.reset(seed=seed)
        layout = env.sim.layout
        points = rng.uniform((R, R), (W - R, H - R), size=(300, 2))
        points = points[layout.clearance(points) >= R]
        headings = rng.uniform(-np.pi, np.pi, len(points))
        angles = headings[:, None] + sensors.DISTANCE_ANGLES
        directions = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        mine = sensors.ray_box_distance(points, directions, layout)
        seg_a, seg_b = layout.segments()
        reference, _ = cast_fans(points, headings, sensors.DISTANCE_ANGLES, seg_a, seg_b, 5.0)
        np.testing.assert_allclose(mine, reference, atol=1e-9)


@pytest.mark.parametrize("sensor", range(4))
def test_each_light_sensor_peaks_when_it_points_at_the_light(sensor):
    """Turn the robot through a full circle: sensor k reads most when its axis points at the light."""
    centre, light = np.array([0.3, 0.4]), np.array([0.7, 0.4])  # the light 0.4 m to the east
    headings = np.deg2rad(np.arange(-180.0, 180.0, 1.0))
    readings = sensors.light_readings(np.tile(centre, (len(headings), 1)), headings, light, R)[:, sensor]
    best = headings[np.argmax(readings)]
    aligned = -sensors.LIGHT_DIRECTIONS[sensor]  # heading at which the sensor's axis points east
    assert abs(np.angle(np.exp(1j * (best - aligned)))) <= np.deg2rad(6.0)
    # falls away from the peak and is 0 when the light is behind the sensor
    off = np.abs(np.angle(np.exp(1j * (headings - aligned))))
    assert readings[off > np.deg2rad(100)].max() == 0.0
    assert readings[np.argmin(np.abs(off - np.deg2rad(45)))] < readings.max()


def test_light_sensors_in_the_observation_follow_the_bearing():
    # light straight ahead: the front pair read the same and most, the side pair the same and less
    obs, _ = _observe({"robot_0": (0.3, 0.4, 0.0)}, light=(0.7, 0.4))
    light = obs["robot_0"][3:]
    assert light[1] == pytest.approx(light[2], abs=1e-6) and light[1] > 0.3
    assert light[0] == pytest.approx(light[3], abs=1e-6) and light[0] < light[1]
    # light to the left: the left sensor reads most, the right one 0
    obs, _ = _observe({"robot_0": (0.3, 0.4, 0.0)}, light=(0.3, 0.75))
    light = obs["robot_0"][3:]
    assert np.argmax(light) == 0 and light[3] == 0.0
    # light behind: no sensor sees it
    obs, _ = _observe({"robot_0": (0.6, 0.4, 0.0)}, light=(0.2, 0.4))
    assert obs["robot_0"][3:].max() == 0.0


def test_light_readings_fall_with_distance():
    readings = []
    for x in (0.5, 0.6, 0.7, 0.8, 0.95):
        obs, _ = _observe({"robot_0": (0.1, 0.4, 0.0)}, light=(x, 0.4))
        readings.append(obs["robot_0"][4])
    assert all(a > b for a, b in zip(readings, readings[1:])) and readings[-1] > 0
