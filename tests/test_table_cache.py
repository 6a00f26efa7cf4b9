"""The file cache of culling tables: a cached table is the built one, a bad file is rebuilt, the
directory is honoured, and nothing is unpickled."""

import multiprocessing
import pickle
from pathlib import Path

import numpy as np
import pytest

from robo_arena.envs.race import sensors
from robo_arena.envs.race.track_sensing import LONG_RANGE, SHORT_RANGE, TrackSensing
from robo_arena.envs.race.tracks import circuit
from robo_arena.sim import table_cache
from robo_arena.sim.raycast import SegmentCuller

BUILD_ONLY = {"_pid", "_pstart", "_plen", "_pclosed"}  # polyline bookkeeping of the build


def _ring(n: int = 24):
    """A ring corridor (outer and inner polygons) and stations of 5 points across it."""
    phi = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    walls = []
    for radius in (30.0, 20.0):
        points = radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        walls.append((points, np.roll(points, -1, axis=0)))
    seg_a = np.concatenate([w[0] for w in walls])
    seg_b = np.concatenate([w[1] for w in walls])
    stations_phi = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    across = np.linspace(21.0, 29.0, 5)
    stations = across[None, :, None] * np.stack([np.cos(stations_phi), np.sin(stations_phi)], axis=1)[:, None, :]
    return seg_a, seg_b, stations


RING = _ring()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(table_cache.ENV_VAR, str(tmp_path))
    return tmp_path


def _assert_same(loaded: SegmentCuller, built: SegmentCuller):
    assert set(vars(loaded)) - BUILD_ONLY == set(vars(built)) - BUILD_ONLY
    for name in ("seg_a", "seg_b", "table", "counts"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(built, name))
        assert getattr(loaded, name).dtype == getattr(built, name).dtype
    for name in ("max_range", "n_heading_bins", "fan_half_angle", "pad_neighbours", "closed_stations",
                 "bin_scale", "n_stations", "counts_positive"):
        assert getattr(loaded, name) == getattr(built, name), name
    rng = np.random.default_rng(1)
    n = 400
    station = rng.integers(0, built.n_stations, n)
    phi = station * 2.0 * np.pi / built.n_stations + rng.uniform(-0.2, 0.2, n)
    origins = rng.uniform(21.5, 28.5, n)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    headings = phi + np.pi / 2 + rng.uniform(-1.0, 1.0, n)
    angles = np.linspace(-np.pi / 2, np.pi / 2, 9)
    for return_index in (False, True):
        d_loaded, i_loaded = loaded.cast_fans(origins, headings, angles, station, return_index=return_index)
        d_built, i_built = built.cast_fans(origins, headings, angles, station, return_index=return_index)
        np.testing.assert_array_equal(d_loaded, d_built)
        if return_index:
            np.testing.assert_array_equal(i_loaded, i_built)


def _only_file(directory: Path) -> Path:
    files = list(directory.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz", files
    return files[0]


def test_save_load_round_trip(tmp_path):
    built = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    built.save(tmp_path / "c.npz")
    _assert_same(SegmentCuller.load(tmp_path / "c.npz"), built)


def test_cached_table_equals_a_fresh_build(cache, monkeypatch):
    built = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    first = table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    _assert_same(first, built)
    _only_file(cache)

    def no_build(*args, **kwargs):
        raise AssertionError("built again although the cache holds the table")

    monkeypatch.setattr(SegmentCuller, "__init__", no_build)
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8), built)


def test_track_sensing_reads_the_cache(cache, monkeypatch):
    """A second TrackSensing of the track (another worker) reads both tables from the files and
    measures the same distances as the built ones."""
    track = circuit()
    first = TrackSensing(track)
    built = {table: first.tables(table.max_range) for table in (LONG_RANGE, SHORT_RANGE)}
    assert len(list(cache.iterdir())) == 2
    monkeypatch.setattr(SegmentCuller, "__init__", lambda *a, **k: pytest.fail("table built again"))
    second = TrackSensing(track)
    rng = np.random.default_rng(0)
    s = rng.uniform(0, track.length, 300)
    points, headings = track.point_at(s)
    edges = track.project(points).index
    for table, (station_of_edge, culler) in built.items():
        station_again, loaded = second.tables(table.max_range)
        np.testing.assert_array_equal(station_again, station_of_edge)
        np.testing.assert_array_equal(loaded.table, culler.table)
    for angles, max_range in ((sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE),
                              (sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE)):
        np.testing.assert_array_equal(second.rangefinders(points, headings, edges, angles, max_range),
                                      first.rangefinders(points, headings, edges, angles, max_range))


def _damage(path: Path, how: str) -> None:
    data = bytearray(path.read_bytes())
    if how == "flipped byte":
        start = data.find(b"table.npy")  # the table's member: flip a byte of its array data
        at = start + 400
        data[at] ^= 0x5A
    elif how == "truncated":
        data = data[: len(data) // 2]
    elif how == "not a zip":
        data = b"garbage" * 10
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("how", ["flipped byte", "truncated", "not a zip", "empty"])
def test_damaged_file_is_rebuilt(cache, how):
    built = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    path = _only_file(cache)
    if how == "empty":
        path.write_bytes(b"")
    else:
        _damage(path, how)
    with pytest.raises(Exception):
        SegmentCuller.load(path)  # the damage is seen
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8), built)
    _assert_same(SegmentCuller.load(_only_file(cache)), built)  # and the file is whole again


def test_file_of_other_walls_is_rebuilt(cache):
    """A valid table under the wrong name (other walls, other parameters) is not trusted."""
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    path = _only_file(cache)
    other = SegmentCuller(*_ring(16), 40.0, n_heading_bins=8)
    other.save(path, key=np.array(table_cache.culler_key(*RING, 40.0, n_heading_bins=8)))
    built = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8), built)


def test_key_covers_what_decides_the_table():
    key = table_cache.culler_key(*RING, 40.0, n_heading_bins=8)
    assert key == table_cache.culler_key(RING[0].copy(), RING[1], RING[2], 40.0, 8)  # defaults, positional
    seg_a = RING[0].copy()
    seg_a[3, 0] += 1e-12
    assert table_cache.culler_key(seg_a, RING[1], RING[2], 40.0, n_heading_bins=8) != key
    assert table_cache.culler_key(*RING, 40.0, n_heading_bins=16) != key
    assert table_cache.culler_key(*RING, 40.0, n_heading_bins=8, pad_neighbours=1) != key
    assert table_cache.culler_key(*RING, 40.0000001, n_heading_bins=8) != key


def test_cache_directory_is_honoured(tmp_path, monkeypatch):
    monkeypatch.setenv(table_cache.ENV_VAR, str(tmp_path / "mine"))
    assert table_cache.cache_dir() == tmp_path / "mine"
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    _only_file(tmp_path / "mine")
    monkeypatch.setenv(table_cache.ENV_VAR, "off")
    assert table_cache.cache_dir() is None
    monkeypatch.setenv(table_cache.ENV_VAR, "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if table_cache.sys.platform.startswith("linux"):
        assert table_cache.cache_dir() == tmp_path / "xdg" / "robo_arena"


def test_cache_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(table_cache.ENV_VAR, "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("HOME", str(tmp_path))
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8),
                 SegmentCuller(*RING, 40.0, n_heading_bins=8))
    assert list(tmp_path.iterdir()) == []


def test_unwritable_directory_still_gives_the_table(tmp_path, monkeypatch):
    blocker = tmp_path / "a file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(table_cache.ENV_VAR, str(blocker / "cache"))
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8),
                 SegmentCuller(*RING, 40.0, n_heading_bins=8))


def test_failed_write_leaves_no_file(cache, monkeypatch):
    """A writer that dies half-way leaves neither a final file nor its temporary one."""
    def half_save(self, file, **extra):
        file.write(b"PK\x03\x04 half a table")
        raise OSError("disk full")

    monkeypatch.setattr(SegmentCuller, "save", half_save)
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    assert list(cache.iterdir()) == []


class _Payload:
    """Unpickling this sets a flag file: the test fails if any load unpickles."""

    def __init__(self, flag):
        self.flag = flag

    def __reduce__(self):
        return (Path.touch, (Path(self.flag),))


def test_nothing_is_unpickled(cache, monkeypatch):
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    path = _only_file(cache)
    flag = cache / "unpickled"
    payload = np.empty(1, dtype=object)
    payload[0] = _Payload(str(flag))
    culler = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    arrays = dict(np.load(path, allow_pickle=False))
    arrays["table"] = payload
    with open(path, "wb") as file:
        np.savez(file, **arrays)
    assert pickle.loads(pickle.dumps(payload[0])) is None and flag.exists()  # the payload works
    flag.unlink()

    def no_unpickling(*args, **kwargs):
        raise AssertionError("something was unpickled")

    monkeypatch.setattr(pickle, "loads", no_unpickling)
    monkeypatch.setattr(pickle, "load", no_unpickling)
    monkeypatch.setattr(pickle, "Unpickler", no_unpickling)
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8), culler)
    assert not flag.exists()
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8), culler)  # read from the file


def _build_in_child(directory, barrier, queue):
    import os

    os.environ[table_cache.ENV_VAR] = directory
    barrier.wait()
    queue.put(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8).table)


def test_two_processes_building_at_once(cache):
    context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    barrier, queue = context.Barrier(2), context.Queue()
    children = [context.Process(target=_build_in_child, args=(str(cache), barrier, queue)) for _ in range(2)]
    for child in children:
        child.start()
    tables = [queue.get(timeout=120) for _ in children]
    for child in children:
        child.join(timeout=60)
        assert child.exitcode == 0
    built = SegmentCuller(*RING, 40.0, n_heading_bins=8)
    for table in tables:
        np.testing.assert_array_equal(table, built.table)
    _assert_same(SegmentCuller.load(_only_file(cache)), built)


def test_cache_keeps_the_most_recently_used_tables(cache, monkeypatch):
    monkeypatch.setattr(table_cache, "MAX_FILES", 2)
    rings = [_ring(n) for n in (12, 13, 14)]
    for ring in rings[:2]:
        table_cache.segment_culler(*ring, 40.0, n_heading_bins=4)
    first = table_cache._path(cache, table_cache.culler_key(*rings[0], 40.0, n_heading_bins=4))
    second = table_cache._path(cache, table_cache.culler_key(*rings[1], 40.0, n_heading_bins=4))
    import os

    os.utime(second, (1.0, 1.0))  # long unused
    table_cache.segment_culler(*rings[0], 40.0, n_heading_bins=4)  # a read touches the first
    stale = cache / "segment-culler-dead-writer.tmp"
    stale.write_bytes(b"half")
    os.utime(stale, (1.0, 1.0))
    table_cache.segment_culler(*rings[2], 40.0, n_heading_bins=4)
    third = table_cache._path(cache, table_cache.culler_key(*rings[2], 40.0, n_heading_bins=4))
    assert sorted(cache.iterdir()) == sorted([first, third])


@pytest.mark.parametrize("change", [
    {"format": np.array(2)},  # another file format version
    {"format": np.array([1, 1])},  # not a scalar
    {"table": np.zeros((3, 3), dtype=np.int64)},  # not (S, bins, K)
    {"table": np.full((12, 8, 4), 999, dtype=np.int64)},  # indices past the walls
    {"n_heading_bins": np.array(5)},  # does not match the table
])
def test_file_with_wrong_contents_is_rebuilt(cache, change):
    table_cache.segment_culler(*RING, 40.0, n_heading_bins=8)
    path = _only_file(cache)
    arrays = dict(np.load(path, allow_pickle=False))
    arrays.update(change)
    with open(path, "wb") as file:
        np.savez(file, **arrays)
    with pytest.raises((ValueError, TypeError)):
        SegmentCuller.load(path)
    _assert_same(table_cache.segment_culler(*RING, 40.0, n_heading_bins=8),
                 SegmentCuller(*RING, 40.0, n_heading_bins=8))
