"""Sensors by scripted placement: ground sensors over and off the line, the light sensor and the
beacon, proximity against a box, another rover and the walls, and the ray caster's geometry."""

import numpy as np
import pytest

from robo_arena import rover_v0
from robo_arena.envs.rover import sensors
from robo_arena.envs.rover.arena import LINE_WIDTH
from robo_arena.sim.drive import EPUCK
from robo_arena.sim.raycast import cast_rays

R = EPUCK.radius
GROUND, PROX, LIGHT = slice(0, 3), slice(3, 11), 11
NORTH = np.pi / 2
LINE_X = 0.65  # the start segment


def _observe(poses, beacon=True, **kwargs):
    """Observations of rovers placed at ``poses`` (x, y, heading), in order."""
    env = rover_v0.parallel_env(**dict(dict(n_rovers=len(poses)), **kwargs))
    start = {f"rover_{i}": pose for i, pose in enumerate(poses)}
    observations, _ = env.reset(seed=0, options={"beacon": beacon, "start": start})
    return [observations[f"rover_{i}"] for i in range(len(poses))]


def test_ground_sensors_read_low_over_the_line_and_high_off_it():
    (centred,) = _observe([(LINE_X, 0.3, NORTH)])
    np.testing.assert_array_equal(centred[GROUND], [0.0, 0.0, 0.0])
    (off,) = _observe([(LINE_X + 0.1, 0.3, NORTH)])
    np.testing.assert_array_equal(off[GROUND], [1.0, 1.0, 1.0])


@pytest.mark.parametrize("left_mm, expected", [
    (0.0, [0, 0, 0]),  # centred: all three on black
    (7.0, [1, 0, 0]),  # 7 mm left of the middle: gs0 (1 cm further left) is 17 mm out, past the 15 mm edge
    (-7.0, [0, 0, 1]),  # 7 mm right: gs2 off
    (20.0, [1, 1, 0]),  # 2 cm left: only gs2 (1 cm right of the axis, 1 cm left of the middle) on black
])
def test_ground_sensors_see_the_line_edge_on_the_correct_side(left_mm, expected):
    x = LINE_X - left_mm / 1000.0  # heading north, left is -x
    (obs,) = _observe([(x, 0.3, NORTH)])
    np.testing.assert_array_equal(np.round(obs[GROUND]), expected)


def test_ground_reading_ramps_over_the_sensor_spot_at_the_edge():
    readings = []
    for gap_mm in np.linspace(-3.0, 3.0, 13):  # gs1 from 3 mm inside to 3 mm outside the edge
        x = LINE_X + 0.5 * LINE_WIDTH + gap_mm / 1000.0
        readings.append(_observe([(x, 0.3, NORTH)])[0][1])
    assert readings[0] == 0.0 and readings[-1] == 1.0
    assert np.all(np.diff(readings) >= 0) and readings[6] == pytest.approx(0.5, abs=1e-6)


def test_light_sensor_sees_the_beacon_only_when_lit_and_falls_with_distance():
    poses = [(0.3, 0.3, 0.0), (0.65, 0.7, 0.0), (1.2, 1.5, 0.0)]
    lit = [obs[LIGHT] for obs in _observe(poses, beacon=True, boxes="none")]
    unlit = [obs[LIGHT] for obs in _observe(poses, beacon=False, boxes="none")]
    assert unlit == [0.0, 0.0, 0.0]
    assert lit[0] > lit[1] > lit[2] > 0.0
    d = np.hypot(0.3 - 0.45, 0.0)
    assert lit[0] == pytest.approx(1.0 / (1.0 + (d / sensors.LIGHT_HALF_DISTANCE) ** 2), rel=1e-6)
    # The light sensor is the last entry in both layouts.
    (front,) = _observe(poses[:1], beacon=True, sensors="front6", boxes="none")
    assert front[9] == pytest.approx(lit[0], rel=1e-6)


def test_proximity_rises_as_a_box_approaches():
    # The default box on route A: centre (0.45, 1.10), side 8 cm; come at it from below.
    bottom = 1.10 - 0.04
    readings = []
    for gap_mm in (80.0, 60.0, 40.0, 25.0, 15.0, 8.0, 3.0, 0.5):
        y = bottom - R - gap_mm / 1000.0
        (obs,) = _observe([(0.45, y, NORTH)])
        readings.append(obs[PROX])
    front = np.array([max(r[0], r[7]) for r in readings])  # ps0, ps7 at -+17 deg
    assert front[0] == 0.0  # 8 cm: out of range
    assert np.all(np.diff(front) > 0)
    assert front[-1] > 0.85  # close to 4095 / 4095 at contact
    np.testing.assert_allclose([r[0] for r in readings], [r[7] for r in readings], atol=1e-9)  # symmetric
    assert all(r[3] == 0.0 and r[4] == 0.0 for r in readings)  # the rear pair sees nothing


def test_proximity_follows_the_e_puck_response_against_a_wall():
    # Turn so that ps0's axis points straight at the left wall (x = 0).
    heading = np.pi - sensors.PROXIMITY_ANGLES[0]  # ps0's axis points straight at the wall x = 0
    for gap in (0.005, 0.01, 0.02, 0.03, 0.04, 0.06):
        sensor_x_offset = R * np.cos(heading + sensors.PROXIMITY_ANGLES[0])  # = -R
        (obs,) = _observe([(gap - sensor_x_offset, 0.8, heading)], boxes="none")
        assert obs[3] == pytest.approx(sensors.proximity_response(gap), abs=1e-9)
    assert sensors.proximity_response(0.01) == pytest.approx(1466 / 4095)
    assert sensors.proximity_response(0.0) == 1.0 and sensors.proximity_response(0.0701) == 0.0


def test_proximity_inverse_recovers_the_distance():
    d = np.linspace(0.0, 0.069, 50)
    np.testing.assert_allclose(sensors.proximity_distance(sensors.proximity_response(d)), d, atol=1e-9)


def test_proximity_sees_another_rover_but_not_itself():
    ahead = 0.3 + 2 * R + 0.01
    first, second = _observe([(LINE_X, 0.3, NORTH), (LINE_X, ahead, NORTH)], boxes="none")
    assert min(first[3], first[10]) > 0.2  # ps0, ps7 see the rover 1 cm ahead
    assert min(second[6], second[7]) > 0.05  # its rear sensors ps3, ps4 see the first
    (alone,) = _observe([(LINE_X, 0.3, NORTH)], boxes="none")
    np.testing.assert_array_equal(alone[PROX], np.zeros(8))


def test_slab_ray_caster_matches_the_shared_segment_caster():
    env = rover_v0.parallel_env()
    env.reset(seed=0)
    floor = env.sim.floor
    rng = np.random.default_rng(0)
    points = rng.uniform((0.0, 0.0), floor.size, size=(4000, 2))
    points = points[floor.clearance(points) > 0.0]  # on the floor, outside the boxes
    angles = rng.uniform(-np.pi, np.pi, len(points))
    angles[:8] = [0.0, np.pi / 2, np.pi, -np.pi / 2, 0.0, np.pi / 2, np.pi, -np.pi / 2]  # axis-parallel rays
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    lo, hi = sensors.rectangles((0.0, 0.0, *floor.size), floor.boxes)
    seg_a, seg_b = floor.wall_segments()
    for max_range in (0.07, 2.5):
        ours = sensors.cast_in_boxes(points, directions, lo, hi, max_range)
        shared, _ = cast_rays(points, directions, seg_a, seg_b, max_range)
        np.testing.assert_allclose(ours, shared, atol=1e-9)
        assert (ours < max_range).any()


def test_skipping_the_rays_far_from_everything_changes_no_reading():
    env = rover_v0.parallel_env(n_rovers=3)
    env.reset(seed=0)
    rays = env.sim.rays
    rng = np.random.default_rng(1)
    skipped = 0
    for _ in range(400):
        position = rng.uniform((0.04, 0.04), (1.36, 1.76), (3, 2))
        heading = rng.uniform(-np.pi, np.pi, 3)
        sensed = rng.random(3) < 0.7
        culled = rays.read(position, heading, sensed)
        skipped += not rays._anything_near(position, sensed)
        rays._anything_near = lambda *args: True
        try:
            full = rays.read(position, heading, sensed)
        finally:
            del rays._anything_near
        np.testing.assert_array_equal(culled, full)
    assert skipped > 10  # the shortcut was taken
