"""Wall rangefinders on a track, with per-track culling tables.

A :class:`TrackSensing` is built once per track geometry (cached by ``Track.key``): it holds
the wall segments and :class:`~robo_arena.sim.raycast.SegmentCuller` tables whose stations are
stretches of the track. A car's station is found from its nearest centreline edge (which the
simulation knows from the track projection), so each fan of rays is tested against the few
dozen wall segments visible from that stretch instead of all of them.

There are two tables, each built on first use: one for rays of up to 200 m (the torcs
rangefinders; 8 m stations, 16 heading bins) and one for rays of up to 50 m (the lasers7
lasers; 6 m stations, 32 heading bins). The short one holds fewer candidates a fan (35 against
47 on ``circuit``), so the lasers cost about a fifth less; the distances are the same, since
both tables hold every segment a ray can hit first.

The culling tables are built once per machine: :func:`robo_arena.sim.table_cache.segment_culler`
keeps them in a file cache (``ROBO_ARENA_CACHE``, else the user's cache directory), so the
workers of a process pool or a Dask cluster read the file instead of each building the table.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from robo_arena.envs.race.tracks import Track
from robo_arena.sim.raycast import SegmentCuller
from robo_arena.sim.table_cache import segment_culler

LATERAL_SAMPLES = 5  # sample points across the track
ALONG_SAMPLES = 3  # sampled centreline points per station (neighbour stations are added too)
CAR_HALF_WIDTH = 0.95  # m, car centres stay this far inside the walls (or closer to the axis)


class CullingTable(NamedTuple):
    """One culling table: rays of up to ``max_range`` from stations of ``station_length`` m."""

    max_range: float  # m
    station_length: float  # m of centreline per culling station
    n_heading_bins: int


LONG_RANGE = CullingTable(200.0, 8.0, 16)  # the torcs rangefinders (200 m)
SHORT_RANGE = CullingTable(50.0, 6.0, 32)  # the lasers7 lasers (50 m)
CULL_RANGE = LONG_RANGE.max_range  # m, the longest ray any table serves


class TrackSensing:
    """Rangefinder fans against one track's walls."""

    def __init__(self, track: Track):
        self.track = track
        self.seg_a, self.seg_b = track.simplified_wall_segments()
        self._built: dict[CullingTable, tuple[np.ndarray, SegmentCuller]] = {}

    def tables(self, max_range: float) -> tuple[np.ndarray, SegmentCuller]:
        """``(station_of_edge, culler)`` of the smallest table that serves rays of ``max_range``
        m (built on first use): ``station_of_edge[i]`` is the station of centreline edge i."""
        if max_range > CULL_RANGE:
            raise ValueError(f"max_range {max_range} exceeds the culling range {CULL_RANGE}")
        table = SHORT_RANGE if max_range <= SHORT_RANGE.max_range else LONG_RANGE
        built = self._built.get(table)
        if built is None:
            built = self._built[table] = self._build(table)
        return built

    @property
    def station_of_edge(self) -> np.ndarray:
        """The 200 m table's station of each centreline edge."""
        return self.tables(CULL_RANGE)[0]

    @property
    def culler(self) -> SegmentCuller:
        """The 200 m table's culler."""
        return self.tables(CULL_RANGE)[1]

    def _build(self, table: CullingTable) -> tuple[np.ndarray, SegmentCuller]:
        track = self.track
        n = track.num_points
        edges_per_station = max(1, int(round(table.station_length / (track.length / n))))
        station_of_edge = np.minimum(np.arange(n) // edges_per_station, (n - 1) // edges_per_station)
        n_stations = int(station_of_edge.max()) + 1
        half = 0.5 * track.width - CAR_HALF_WIDTH
        across = np.linspace(-half, half, LATERAL_SAMPLES)
        normals = np.stack([-np.sin(track.edge_heading), np.cos(track.edge_heading)], axis=1)
        # Sample points: a few centreline vertices of each station, each across the track.
        stations = np.empty((n_stations, ALONG_SAMPLES * LATERAL_SAMPLES, 2))
        for station in range(n_stations):
            edges = np.flatnonzero(station_of_edge == station)
            picked = edges[np.linspace(0, len(edges) - 1, ALONG_SAMPLES).round().astype(int)]
            points = track.centreline[picked, None, :] + across[None, :, None] * normals[picked, None, :]
            stations[station] = points.reshape(-1, 2)
        culler = segment_culler(self.seg_a, self.seg_b, stations, table.max_range, n_heading_bins=table.n_heading_bins)
        return station_of_edge, culler

    def rangefinders(
        self,
        positions: np.ndarray,
        headings: np.ndarray,
        edge_index: np.ndarray,
        ray_angles: np.ndarray,
        max_range: float,
    ) -> np.ndarray:
        """(n, A) distances (m) to the walls along ``ray_angles`` (rad, left positive)."""
        station_of_edge, culler = self.tables(max_range)
        distances, _ = culler.cast_fans(positions, headings, ray_angles, station_of_edge[edge_index], max_range,
                                        return_index=False)
        return distances

    def rangefinders_unchecked(
        self,
        positions: np.ndarray,
        headings: np.ndarray,
        edge_index: np.ndarray,
        ray_angles: np.ndarray,
        max_range: float,
    ) -> np.ndarray:
        """:meth:`rangefinders` for the simulation's own float64 arrays, without the argument checks."""
        station_of_edge, culler = self.tables(max_range)
        return culler.fan_distances(positions, headings, ray_angles, station_of_edge[edge_index], max_range)


@lru_cache(maxsize=32)
def _cached(track: Track) -> TrackSensing:
    return TrackSensing(track)


def track_sensing(track: Track) -> TrackSensing:
    """The (cached) sensing tables of a track; tracks hash by geometry."""
    return _cached(track)
