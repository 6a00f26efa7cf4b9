"""Wall rangefinders on a track, with per-track culling tables.

A :class:`TrackSensing` is built once per track geometry (cached by ``Track.key``): it holds
the wall segments and a :class:`~robo_arena.sim.raycast.SegmentCuller` whose stations are
stretches of the track. A car's station is found from its nearest centreline edge (which the
simulation knows from the track projection), so each fan of rays is tested against the few
dozen wall segments visible from that stretch instead of all of them.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from robo_arena.envs.race.tracks import Track
from robo_arena.sim.raycast import SegmentCuller

STATION_LENGTH = 8.0  # m of centreline per culling station
LATERAL_SAMPLES = 5  # sample points across the track
ALONG_SAMPLES = 3  # sampled centreline points per station (neighbour stations are added too)
CAR_HALF_WIDTH = 0.95  # m, car centres stay this far inside the walls (or closer to the axis)
CULL_RANGE = 200.0  # m, the longest rangefinder


class TrackSensing:
    """Rangefinder fans against one track's walls."""

    def __init__(self, track: Track):
        self.track = track
        self.seg_a, self.seg_b = track.simplified_wall_segments()
        n = track.num_points
        edges_per_station = max(1, int(round(STATION_LENGTH / (track.length / n))))
        self.station_of_edge = np.minimum(np.arange(n) // edges_per_station, (n - 1) // edges_per_station)
        n_stations = int(self.station_of_edge.max()) + 1
        half = 0.5 * track.width - CAR_HALF_WIDTH
        across = np.linspace(-half, half, LATERAL_SAMPLES)
        normals = np.stack([-np.sin(track.edge_heading), np.cos(track.edge_heading)], axis=1)
        # Sample points: a few centreline vertices of each station, each across the track.
        stations = np.empty((n_stations, ALONG_SAMPLES * LATERAL_SAMPLES, 2))
        for station in range(n_stations):
            edges = np.flatnonzero(self.station_of_edge == station)
            picked = edges[np.linspace(0, len(edges) - 1, ALONG_SAMPLES).round().astype(int)]
            points = track.centreline[picked, None, :] + across[None, :, None] * normals[picked, None, :]
            stations[station] = points.reshape(-1, 2)
        self._stations = stations
        self.culler = SegmentCuller(self.seg_a, self.seg_b, stations, CULL_RANGE)

    def rangefinders(
        self,
        positions: np.ndarray,
        headings: np.ndarray,
        edge_index: np.ndarray,
        ray_angles: np.ndarray,
        max_range: float,
    ) -> np.ndarray:
        """(n, A) distances (m) to the walls along ``ray_angles`` (rad, left positive)."""
        stations = self.station_of_edge[edge_index]
        distances, _ = self.culler.cast_fans(positions, headings, ray_angles, stations, max_range, return_index=False)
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
        if max_range > CULL_RANGE:
            raise ValueError(f"max_range {max_range} exceeds the culling range {CULL_RANGE}")
        return self.culler.fan_distances(positions, headings, ray_angles, self.station_of_edge[edge_index], max_range)


@lru_cache(maxsize=32)
def _cached(track: Track) -> TrackSensing:
    return TrackSensing(track)


def track_sensing(track: Track) -> TrackSensing:
    """The (cached) sensing tables of a track; tracks hash by geometry."""
    return _cached(track)
