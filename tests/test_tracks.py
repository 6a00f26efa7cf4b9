"""Tests for robo_arena.envs.race.tracks: geometry, walls, projection, builders, validation."""

import math

import numpy as np
import pytest

from robo_arena.envs.race.a_speedway import a_speedway
from robo_arena.envs.race.kth_circuit import kth_circuit
from robo_arena.envs.race.tracks import (
    TRACK_NAMES,
    Track,
    TrackProjection,
    circuit,
    make_track,
    oval,
    random_track,
)


def circle_points(radius=50.0, n=64, centre=(0.0, 0.0)):
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1)


def random_tracks(seeds=range(3)):
    return [random_track(np.random.default_rng(s)) for s in seeds]


@pytest.fixture(scope="module", params=["circuit", "oval", "random0", "random1"])
def track(request):
    if request.param == "circuit":
        return circuit()
    if request.param == "oval":
        return oval()
    return random_track(np.random.default_rng(int(request.param[-1])))


# ----------------------------------------------------------------- lap lengths
def test_circuit_lap_and_width():
    t = circuit()
    assert 300.0 <= t.length <= 500.0
    assert t.width == 10.0
    assert t.name == "circuit"


def test_oval_lap_and_width():
    t = oval()
    assert abs(t.length - 1900.0) <= 5.0
    assert t.width == 15.0
    # start line in the middle of a straight: heading +x, no curvature nearby
    assert abs(t.start_heading) < 1e-9
    near = np.abs(t.cumulative[:-1] - 0.0) < 100.0
    near |= np.abs(t.cumulative[:-1] - t.length) < 100.0
    assert np.all(np.abs(t.curvature[near]) < 1e-9)


def test_random_lap_and_width():
    for t in random_tracks(range(5)):
        assert 400.0 - 1e-6 <= t.length <= 1200.0 + 1e-6
        assert 10.0 <= t.width <= 12.0


# ----------------------------------------------------------------- derived data
def test_derived_shapes_and_invariants(track):
    n = len(track.centreline)
    assert track.cumulative.shape == (n + 1,)
    assert track.cumulative[0] == 0.0
    assert track.cumulative[-1] == pytest.approx(track.length)
    assert np.all(np.diff(track.cumulative) > 0)
    assert track.tangent.shape == (n, 2)
    assert np.allclose(np.linalg.norm(track.tangent, axis=1), 1.0)
    assert track.edge_heading.shape == (n,)
    edges = np.roll(track.centreline, -1, axis=0) - track.centreline
    assert np.allclose(np.arctan2(edges[:, 1], edges[:, 0]), track.edge_heading)
    assert track.left_wall.shape == (n, 2) and track.right_wall.shape == (n, 2)
    assert np.array_equal(track.start_point, track.centreline[0])
    assert track.start_heading == track.edge_heading[0]
    # read-only arrays
    for arr in (track.centreline, track.cumulative, track.tangent, track.left_wall, track.right_wall):
        with pytest.raises(ValueError):
            arr[0] = 0.0


def test_closed_ccw_not_repeated(track):
    c = track.centreline
    assert np.linalg.norm(c[-1] - c[0]) > 1e-6  # last point is not a repeat
    edges = np.roll(c, -1, axis=0) - c
    area = 0.5 * np.sum(c[:, 0] * edges[:, 1] - c[:, 1] * edges[:, 0])
    assert area > 0.0


def test_walls_are_half_width_from_centreline(track):
    half = track.width / 2
    for wall, sign in ((track.left_wall, 1.0), (track.right_wall, -1.0)):
        p = track.project(wall)
        assert np.allclose(np.abs(p.lateral), half, rtol=0.01)
        assert np.all(np.sign(p.lateral) == sign)  # left wall is left of travel
    # left wall of a CCW track is inside: for the circle check explicitly below too


def test_left_wall_is_left_of_travel():
    t = Track("circle", circle_points(50.0, 64), 10.0)  # CCW circle, travel CCW
    r_left = np.linalg.norm(t.left_wall, axis=1)
    r_right = np.linalg.norm(t.right_wall, axis=1)
    assert np.all(r_left < 50.0) and np.all(r_right > 50.0)
    # miter offset keeps edges parallel at exactly width/2
    apothem_c = 50.0 * math.cos(math.pi / 64)
    apothem_l = np.linalg.norm(t.left_wall[0] + t.left_wall[1]) / 2
    assert apothem_c - apothem_l == pytest.approx(5.0, abs=1e-9)


def test_wall_segments_layout(track):
    n = len(track.centreline)
    a, b = track.wall_segments()
    assert a.shape == b.shape == (2 * n, 2)
    assert np.array_equal(a[:n], track.left_wall)
    assert np.array_equal(a[n:], track.right_wall)
    assert np.array_equal(b[n - 1], track.left_wall[0])  # closed
    assert np.array_equal(b[-1], track.right_wall[0])
    assert np.array_equal(b[: n - 1], track.left_wall[1:])


def test_bounds_contain_walls(track):
    xmin, ymin, xmax, ymax = track.bounds
    walls = np.concatenate([track.left_wall, track.right_wall])
    assert xmin == walls[:, 0].min() and xmax == walls[:, 0].max()
    assert ymin == walls[:, 1].min() and ymax == walls[:, 1].max()
    assert np.all((track.centreline >= [xmin, ymin]) & (track.centreline <= [xmax, ymax]))


def test_key_hashable_and_geometry_sensitive():
    c1 = Track("c", circle_points(50.0), 10.0)
    c2 = Track("c", circle_points(50.0), 10.0)
    c3 = Track("c", circle_points(50.0), 11.0)
    c4 = Track("c", circle_points(51.0), 10.0)
    assert isinstance(c1.key, str)
    assert c1.key == c2.key and c1 == c2 and hash(c1) == hash(c2)
    assert len({c1.key, c3.key, c4.key}) == 3
    assert {c1: 1}[c2] == 1
    assert circuit().key != oval().key


def test_builders_cached():
    assert circuit() is circuit()
    assert oval() is oval()


# ----------------------------------------------------------------- projection
def test_project_centreline_points(track):
    p = track.project(track.centreline)
    assert isinstance(p, TrackProjection)
    assert np.allclose(p.lateral, 0.0, atol=1e-9)
    assert np.allclose(p.track_pos, 0.0, atol=1e-9)
    ds = np.abs(p.s - track.cumulative[:-1])
    ds = np.minimum(ds, track.length - ds)  # s is mod length
    assert np.all(ds < 1e-6)
    assert np.all((p.s >= 0.0) & (p.s < track.length))


def test_project_midpoints_and_heading(track):
    mid = track.centreline + 0.5 * (np.roll(track.centreline, -1, axis=0) - track.centreline)
    p = track.project(mid)
    n = len(track.centreline)
    assert np.array_equal(p.index, np.arange(n))
    assert np.allclose(p.s, track.cumulative[:-1] + 0.5 * track.edge_length)
    # heading is interpolated between vertex headings (each the mean of its two edges),
    # so mid-edge it is within a quarter of the two vertex turns of the edge heading
    dh = np.angle(np.exp(1j * (p.heading - track.edge_heading)))
    turn = np.abs(np.angle(np.exp(1j * (track.edge_heading - np.roll(track.edge_heading, 1)))))
    assert np.all(np.abs(dh) <= (turn + np.roll(turn, -1)) / 4 + 1e-9)


def test_project_left_offset(track):
    rng = np.random.default_rng(1)
    s = rng.uniform(0.0, track.length, 50)
    pos, heading = track.point_at(s)
    left = np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    for off in (2.0, -3.0):
        p = track.project(pos + off * left)
        assert np.allclose(p.lateral, off, atol=0.05)
        assert np.allclose(p.track_pos, off / (track.width / 2), atol=0.05 / (track.width / 2))
        ds = np.abs(p.s - s)
        ds = np.minimum(ds, track.length - ds)
        assert np.all(ds < 0.5)


def test_project_wall_track_pos_signs():
    t = circuit()
    assert np.allclose(t.project(t.left_wall).track_pos, 1.0, rtol=0.01)
    assert np.allclose(t.project(t.right_wall).track_pos, -1.0, rtol=0.01)


def test_project_hint_matches_full_search(track):
    rng = np.random.default_rng(2)
    n = len(track.centreline)
    idx = rng.integers(0, n, 16)
    pts = track.centreline[idx] + rng.uniform(-track.width / 2, track.width / 2, (16, 2)) * 0.9
    full = track.project(pts)
    # hint a few edges off, including across the wrap-around (index 0 / N-1)
    for shift in (0, 3, -5):
        hinted = track.project(pts, hint=(full.index + shift) % n, window=20)
        for a, b in zip(full, hinted):
            assert np.allclose(a, b)
    wrap_pts = track.centreline[[0, n - 1, 1]] + 0.1
    for h in (np.array([n - 1, 0, n - 2]), np.array([2, 3, 0])):
        assert np.array_equal(track.project(wrap_pts, hint=h).index, track.project(wrap_pts).index)


def test_project_single_point_and_scalar_hint():
    t = circuit()
    p = t.project(t.centreline[5])
    assert p.index.shape == (1,) and p.index[0] == 5
    q = t.project(t.centreline[5:7], hint=5)
    assert np.array_equal(q.index, [5, 6])


def test_project_bad_inputs():
    t = circuit()
    with pytest.raises(ValueError, match="points"):
        t.project(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="hint"):
        t.project(np.zeros((3, 2)), hint=np.array([1, 2]))
    with pytest.raises(ValueError, match="window"):
        t.project(np.zeros((1, 2)), hint=np.array([1]), window=-1)
    with pytest.raises(ValueError, match="finite"):
        t.project(np.array([[np.nan, 0.0]]))


# ----------------------------------------------------------------- point_at
def test_point_at(track):
    pos, heading = track.point_at(track.cumulative[:-1])
    assert np.allclose(pos, track.centreline, atol=1e-9)
    pos2, heading2 = track.point_at(track.cumulative[:-1] + 3 * track.length)  # mod length
    assert np.allclose(pos2, pos, atol=1e-6)
    assert np.allclose(np.angle(np.exp(1j * (heading2 - heading))), 0.0, atol=1e-6)
    p0, h0 = track.point_at(0.0)
    assert p0.shape == (1, 2) and h0.shape == (1,)
    assert np.allclose(p0[0], track.start_point)
    # on an edge's middle, position is the midpoint; negative s wraps
    s_mid = track.cumulative[3] + 0.5 * track.edge_length[3]
    pm, _ = track.point_at(np.array([s_mid, s_mid - track.length]))
    assert np.allclose(pm, 0.5 * (track.centreline[3] + track.centreline[4]))
    # round trip point_at -> project
    s = np.linspace(0.0, track.length, 37, endpoint=False)
    pos, heading = track.point_at(s)
    p = track.project(pos)
    assert np.allclose(p.s, s, atol=1e-6)
    assert np.allclose(np.angle(np.exp(1j * (p.heading - heading))), 0.0, atol=1e-9)


# ----------------------------------------------------------------- circuit design
def test_circuit_hairpin():
    """A >= 170 deg turn within 60 m of arc, with radius < 15 m, away from the start line."""
    t = circuit()
    h = np.unwrap(t.edge_heading)
    mid = t.cumulative[:-1] + 0.5 * t.edge_length
    target = math.radians(170.0)
    best = None  # shortest arc achieving a >= 170 deg left or right turn
    for i in range(len(h)):
        turn = np.abs(h[i:] - h[i])
        j = np.flatnonzero(turn >= target)
        if j.size:
            arc = mid[i + j[0]] - mid[i]
            if best is None or arc < best[0]:
                best = (arc, turn[j[0]], mid[i])
    assert best is not None
    arc, angle, s_entry = best
    assert arc <= 60.0
    assert arc / angle < 15.0  # mean radius of the turn
    assert np.max(np.abs(t.curvature)) > 1.0 / 15.0
    # the hairpin is well ahead of the start line, and behind the start line
    # (where the grid is) there are >= 70 m without a tight corner
    assert 50.0 < s_entry < t.length - 100.0
    grid = t.cumulative[:-1] > t.length - 75.0
    assert np.all(np.abs(t.curvature[grid]) < 1.0 / 25.0)


def test_circuit_start_on_straight():
    t = circuit()
    assert t.start_heading == pytest.approx(0.0)
    near = (t.cumulative[:-1] < 20.0) | (t.cumulative[:-1] > t.length - 20.0)
    assert np.all(np.abs(t.curvature[near]) < 1e-9)


# ----------------------------------------------------------------- random tracks
def test_random_track_deterministic():
    a = random_track(np.random.default_rng(123))
    b = random_track(np.random.default_rng(123))
    c = random_track(np.random.default_rng(124))
    assert np.array_equal(a.centreline, b.centreline) and a.width == b.width and a.key == b.key
    assert a.centreline.shape != c.centreline.shape or not np.allclose(a.centreline, c.centreline)
    assert a.key != c.key


def test_random_track_twenty_seeds_validate():
    keys = set()
    for seed in range(20):
        t = random_track(np.random.default_rng(seed))
        assert isinstance(t, Track)
        assert 400.0 - 1e-6 <= t.length <= 1200.0 + 1e-6
        assert np.max(np.abs(t.curvature)) <= 1.0 / 15.0
        # spacing ~2 m
        assert np.all(np.abs(t.edge_length - 2.0) < 0.5)
        keys.add(t.key)
    assert len(keys) == 20


def test_random_track_retry_cap():
    # an impossible design radius: every attempt is rejected
    with pytest.raises(RuntimeError, match="max_tries=3"):
        random_track(np.random.default_rng(0), min_radius=1e6, max_tries=3)


def test_random_track_bad_args():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="max_tries"):
        random_track(rng, max_tries=0)
    with pytest.raises(ValueError, match="spacing"):
        random_track(rng, spacing=-1.0)
    with pytest.raises(ValueError, match="lap"):
        random_track(rng, lap=(500.0, 400.0))
    with pytest.raises(TypeError, match="rng"):
        random_track("seed")


# ----------------------------------------------------------------- make_track
def test_make_track():
    assert TRACK_NAMES == ("circuit", "oval", "random", "kth_circuit", "a_speedway")
    assert make_track("circuit", None) is circuit()
    assert make_track("a_speedway", None) is a_speedway()
    assert make_track("kth_circuit", None) is kth_circuit()
    assert make_track("oval", np.random.default_rng(0)) is oval()
    r1 = make_track("random", np.random.default_rng(5))
    r2 = random_track(np.random.default_rng(5))
    assert r1 == r2
    custom = Track("mine", circle_points(40.0), 8.0)
    assert make_track(custom, None) is custom


def test_kth_circuit_is_a_valid_closed_track():
    track = kth_circuit()
    assert track.name == "kth_circuit" and track.width == 10.0
    assert abs(track.length - 322.35) < 0.01
    np.testing.assert_array_equal(track.centreline[0], [0.0, 0.0])  # the start line heads +x at the origin


def test_make_track_unknown_name():
    with pytest.raises(ValueError, match="unknown track name 'monaco'.*circuit, oval, random"):
        make_track("monaco", None)
    with pytest.raises(ValueError, match="rng"):
        make_track("random", None)


# ----------------------------------------------------------------- validation
def test_bad_width():
    for w in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="width"):
            Track("c", circle_points(), w)


def test_nan_point():
    pts = circle_points()
    pts[7, 1] = np.nan
    with pytest.raises(ValueError, match="point 7 is not finite"):
        Track("c", pts, 10.0)


def test_too_few_points():
    with pytest.raises(ValueError, match="at least 8 points, got 7"):
        Track("c", circle_points(50.0, 7), 10.0)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        Track("c", np.zeros((10, 3)), 10.0)


def test_zero_length_edge_and_repeated_end():
    pts = circle_points()
    with pytest.raises(ValueError, match="do not repeat the first point"):
        Track("c", np.vstack([pts, pts[:1]]), 10.0)
    dup = np.insert(pts, 5, pts[5], axis=0)
    with pytest.raises(ValueError, match="edge 5 .*length"):
        Track("c", dup, 10.0)


def test_clockwise_rejected():
    with pytest.raises(ValueError, match="counter-clockwise"):
        Track("c", circle_points()[::-1], 10.0)


def test_too_tight_corner():
    # radius 5 m is fine for a 4 m wide track but not for a 10 m one (needs > 6 m)
    Track("c", circle_points(5.0, 32), 4.0)
    with pytest.raises(ValueError, match=r"corner too tight at centreline point \d+.*radius of curvature"):
        Track("c", circle_points(5.0, 32), 10.0)
    # a square with sharp 90 deg corners (circumradius 7.07 m): valid at 10 m width, not at 16 m
    square = np.array([[0, 0], [10, 0], [20, 0], [20, 10], [20, 20], [10, 20], [0, 20], [0, 10]], float)
    Track("sq", square, 10.0)
    with pytest.raises(ValueError, match=r"point 0 \[0.0, 0.0\].*7.071 m"):
        Track("sq", square, 16.0)


def pinched_stadium(pinch=25.0, spacing=2.0):
    """A 200 m x 60 m stadium whose straights bow inward by ``pinch`` m at the middle.

    pinch=25 leaves a 10 m waist; pinch > 30 makes the two straights cross.
    """
    x = np.linspace(-100.0, 100.0, int(200 / spacing), endpoint=False)
    y = 30.0 - pinch * np.exp(-((x / 40.0) ** 2))
    a = np.linspace(-np.pi / 2, np.pi / 2, int(30 * np.pi / spacing), endpoint=False)
    bottom = np.stack([x, -y], axis=1)
    right = np.stack([100.0 + 30.0 * np.cos(a), 30.0 * np.sin(a)], axis=1)
    top = np.stack([-x, y], axis=1)
    left = np.stack([-100.0 - 30.0 * np.cos(a), -30.0 * np.sin(a)], axis=1)
    return np.concatenate([bottom, right, top, left])


def test_self_intersecting_walls():
    pts = pinched_stadium(25.0)
    t = Track("wide", pts, 4.0)  # the 10 m waist leaves 6 m between the inner walls
    assert np.max(np.abs(t.curvature)) < 1.0 / (1.2 * 12.0 / 2)  # a 12 m width passes the radius check
    with pytest.raises(ValueError, match="walls intersect"):
        Track("narrow", pts, 12.0)  # ... but its walls overlap at the waist


def test_centreline_crossing_itself():
    pts = pinched_stadium(35.0)  # the straights cross each other at the waist
    with pytest.raises(ValueError, match="walls intersect"):
        Track("crossing", pts, 4.0)


def test_project_stale_hint_falls_back_to_full_search():
    t = oval()
    n = len(t.centreline)
    pts = t.centreline[[10, 300, 600]] + [0.5, -0.5]
    full = t.project(pts)
    far = (full.index + n // 2) % n  # hints half a lap away
    stale = t.project(pts, hint=far, window=5)
    for a, b in zip(full, stale):
        assert np.allclose(a, b)
    mixed = t.project(pts, hint=np.array([far[0], full.index[1], full.index[2]]), window=5)
    for a, b in zip(full, mixed):
        assert np.allclose(a, b)


def test_project_hint_keeps_local_branch_at_hairpin():
    """Between the main straight and the hairpin return straight the hint decides the branch."""
    t = circuit()
    p_main = t.project(np.array([[80.0, 0.0]])).index[0]
    q = np.array([[80.0, 11.5]])  # nearer the return straight (y = 22) than the main one (y = 0)
    no_hint = t.project(q)
    assert no_hint.lateral[0] == pytest.approx(10.5)  # left of the westbound return straight
    assert abs(int(no_hint.index[0]) - int(p_main)) > 20
    with_hint = t.project(q, hint=np.array([p_main]), window=5)
    assert with_hint.index[0] == p_main
    assert with_hint.lateral[0] == pytest.approx(11.5)  # left of the eastbound main straight
