"""Observation presets of race_v0, computed for all cars at once.

``torcs`` (60 values, seed 000 Table 2, TORCS SCR manual conventions):

==========  =====================================================  ==============
index       value                                                  normalisation
==========  =====================================================  ==============
0           angle between the car heading and the track axis       / pi -> [-1, 1]
1           track position: 0 on the axis, +1 left wall, -1 right  [-1, 1]
2-20        19 track rangefinders, +90 deg (left) to -90 deg       / range -> [0, 1]
            (right) every 10 deg, distance to the wall
21          speed along the car's axis (speedX)                    / 100 m/s
22          speed across the car's axis, left positive (speedY)    / 100 m/s
23          gear, -1 (reverse), 0 (neutral), 1-6                   / 6
24-59       36 opponent sectors, each 10 deg, clockwise from       / range -> [0, 1]
            +180 deg to -180 deg: distance to the nearest other
            car's centre in that sector (range if none)
==========  =====================================================  ==============

``lasers7`` (8 values, seed 003): 7 wall distances 30 deg apart from +90 deg to -90 deg
(/ laser range, [0, 1]) and the forward speed (/ 100 m/s).

``lasers7_raw`` (7 values, seed 003 sections 3.2.3 and 3.4.1): the same 7 lasers as raw
distances in metres, up to the laser range (8 m by default, the paper's "8.0"), no speed.

Angles are positive to the left (counter-clockwise), as in the track geometry. Optional
Gaussian noise (SPEC 9): i.i.d. with a standard deviation of ``noise`` x 10 % of the range
for wall distances and ``noise`` x 2 % for opponents, drawn from the environment's
generator and clipped back into range.
"""

from __future__ import annotations

import functools

import numpy as np

from robo_arena.sim import compiled

SPEED_SCALE = 100.0  # m/s mapped to 1.0
TORCS_RANGE = 200.0  # m, track rangefinders and opponent sensors
LASER_RANGE = 50.0  # m, seed 003's lasers
RAW_LASER_RANGE = 8.0  # m, seed 003's laser length ("the vector is set to be the length of 8.0")
TRACK_RAY_ANGLES = np.deg2rad(np.arange(90.0, -90.5, -10.0))  # 19 angles, left to right
LASER_RAY_ANGLES = np.deg2rad(np.arange(90.0, -90.5, -30.0))  # 7 angles, left to right
OPPONENT_SECTORS = 36
SECTOR_WIDTH = 2 * np.pi / OPPONENT_SECTORS
WALL_NOISE = 0.10  # fraction of range, TORCS SCR
OPPONENT_NOISE = 0.02  # fraction of range, TORCS SCR

SENSOR_PRESETS = ("torcs", "lasers7", "lasers7_raw")
OBSERVATION_SIZE = {"torcs": 60, "lasers7": 8, "lasers7_raw": 7}
LASER_PRESETS = ("lasers7", "lasers7_raw")  # the presets that take a laser_range
DEFAULT_LASER_RANGE = {"lasers7": LASER_RANGE, "lasers7_raw": RAW_LASER_RANGE}


def preset_laser_range(preset: str, given: float | None) -> float:
    """The laser range (m) of a laser preset: ``given``, or the preset's default."""
    return DEFAULT_LASER_RANGE[preset] if given is None else float(given)


def observation_bounds(preset: str, laser_range: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (float32) of each observation entry (``laser_range``, m: the
    upper bound of ``lasers7_raw``; None: its default, 8 m)."""
    if preset == "lasers7_raw":
        return np.zeros(7, np.float32), np.full(7, preset_laser_range(preset, laser_range), np.float32)
    if preset == "torcs":
        low = np.zeros(60, np.float32)
        high = np.ones(60, np.float32)
        low[[0, 1, 21, 22]] = -1.0
        low[23] = -1.0 / 6.0
        return low, high
    low = np.zeros(8, np.float32)
    high = np.ones(8, np.float32)
    low[7] = -1.0
    return low, high


@functools.lru_cache(maxsize=None)
def _off_diagonal(n: int) -> np.ndarray:
    mask = ~np.eye(n, dtype=bool)
    mask.setflags(write=False)
    return mask


@functools.lru_cache(maxsize=None)
def _row_starts(n: int) -> np.ndarray:
    starts = (np.arange(n) * OPPONENT_SECTORS)[:, None]
    starts.setflags(write=False)
    return starts


def opponent_distances(
    positions: np.ndarray, headings: np.ndarray, present: np.ndarray, race: np.ndarray | None = None
) -> np.ndarray:
    """(n, 36) distance to the nearest other present car per 10-degree sector (inf if none).

    Sector k covers bearings (180 - 10 (k + 1), 180 - 10 k] degrees in the car's frame,
    i.e. clockwise from straight behind (left side first). ``race`` (n,) ints: cars of
    several races stacked together see only the cars of their own race.
    """
    n = len(positions)
    if n < 2:
        return np.full((n, OPPONENT_SECTORS), np.inf)
    offsets = positions[None, :, :] - positions[:, None, :]  # (i, j, 2): j seen from i
    dx, dy = offsets[..., 0], offsets[..., 1]
    distance = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx) - headings[:, None]
    clockwise_from_behind = np.mod(np.pi - bearing, 2 * np.pi)  # 0 = straight behind (+180 deg)
    sector = np.minimum((clockwise_from_behind // SECTOR_WIDTH).astype(np.int64), OPPONENT_SECTORS - 1)
    valid = present[None, :] & _off_diagonal(n)
    if race is not None:
        valid &= race[None, :] == race[:, None]
    sector += _row_starts(n)  # index into the flat (n * 36) result
    result = np.full(n * OPPONENT_SECTORS, np.inf)
    np.minimum.at(result, sector[valid], distance[valid])  # (1-D ufunc.at has a fast path)
    return result.reshape(n, OPPONENT_SECTORS)


@functools.lru_cache(maxsize=64)
def race_bounds(race_sizes: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Per car, the first and one-past-last car index of its race (races stacked in order)."""
    sizes = np.asarray(race_sizes, dtype=np.int64)
    stop = np.cumsum(sizes)
    first = stop - sizes
    bounds = np.repeat(first, sizes), np.repeat(stop, sizes)
    for array in bounds:
        array.setflags(write=False)
    return bounds


def opponent_distances_by_race(
    positions: np.ndarray, headings: np.ndarray, present: np.ndarray, race_sizes, rows: np.ndarray | None = None
) -> np.ndarray:
    """:func:`opponent_distances` of races stacked one after the other (``race_sizes`` cars
    each), pair by pair within each race only: R x k x k pairs, not n x n, so the cost per car
    does not grow with the number of races. The same floats as ``opponent_distances(...,
    race)``; ``rows`` restricts the result (and, compiled, the work) to those cars."""
    sizes = tuple(int(size) for size in race_sizes)
    if compiled.enabled():
        from robo_arena.envs.race import kernels

        first, stop = race_bounds(sizes)
        return kernels.opponent_distances(positions, headings, present, first, stop, rows)
    k = sizes[0]
    if all(size == k for size in sizes):
        result = _equal_races(positions, headings, present, len(sizes), k)
    else:
        bounds = np.cumsum((0,) + sizes)
        result = np.concatenate([opponent_distances(positions[a:b], headings[a:b], present[a:b])
                                 for a, b in zip(bounds[:-1], bounds[1:])])
    return result if rows is None else result[rows]


def _equal_races(positions, headings, present, n_races, k):
    """(n_races * k, 36) opponent distances of ``n_races`` races of ``k`` cars each."""
    n = n_races * k
    if k < 2:
        return np.full((n, OPPONENT_SECTORS), np.inf)
    p = positions.reshape(n_races, k, 2)
    offsets = p[:, None, :, :] - p[:, :, None, :]  # (r, i, j, 2): j seen from i, within race r
    dx, dy = offsets[..., 0], offsets[..., 1]
    distance = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx) - headings.reshape(n_races, k)[:, :, None]
    clockwise_from_behind = np.mod(np.pi - bearing, 2 * np.pi)  # 0 = straight behind (+180 deg)
    sector = np.minimum((clockwise_from_behind // SECTOR_WIDTH).astype(np.int64), OPPONENT_SECTORS - 1)
    valid = present.reshape(n_races, 1, k) & _off_diagonal(k)
    sector += _row_starts(n).reshape(n_races, k, 1)  # index into the flat (n * 36) result
    result = np.full(n * OPPONENT_SECTORS, np.inf)
    np.minimum.at(result, sector[valid], distance[valid])
    return result.reshape(n, OPPONENT_SECTORS)


def torcs_observation(
    angle: np.ndarray,
    track_pos: np.ndarray,
    rangefinders: np.ndarray,
    forward_speed: np.ndarray,
    lateral_speed: np.ndarray,
    gear: np.ndarray,
    opponents: np.ndarray,
    noise: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Assemble the (n, 60) float32 torcs observation (inputs in SI units)."""
    n = len(angle)
    obs = np.empty((n, 60), np.float32)
    if noise > 0:
        track = np.minimum(rangefinders, TORCS_RANGE) / TORCS_RANGE
        opp = np.minimum(opponents, TORCS_RANGE) / TORCS_RANGE
        obs[:, 2:21] = np.clip(track + rng.normal(0.0, noise * WALL_NOISE, track.shape), 0.0, 1.0)
        obs[:, 24:60] = np.clip(opp + rng.normal(0.0, noise * OPPONENT_NOISE, opp.shape), 0.0, 1.0)
    else:  # (the float64 results are rounded once, into the float32 columns)
        np.divide(np.minimum(rangefinders, TORCS_RANGE), TORCS_RANGE, out=obs[:, 2:21])
        np.divide(np.minimum(opponents, TORCS_RANGE), TORCS_RANGE, out=obs[:, 24:60])
    np.divide(angle, np.pi, out=obs[:, 0])
    np.minimum(np.maximum(track_pos, -1.0), 1.0, out=obs[:, 1])  # (np.clip is slower on small arrays)
    np.minimum(np.maximum(forward_speed * (1.0 / SPEED_SCALE), -1.0), 1.0, out=obs[:, 21])
    np.minimum(np.maximum(lateral_speed * (1.0 / SPEED_SCALE), -1.0), 1.0, out=obs[:, 22])
    np.divide(gear, 6.0, out=obs[:, 23])
    return obs


def lasers7_raw_observation(
    lasers: np.ndarray, laser_range: float, noise: float, rng: np.random.Generator
) -> np.ndarray:
    """Assemble the (n, 7) float32 lasers7_raw observation: distances in metres, up to
    ``laser_range`` (noise: ``noise`` x 10 % of the range, clipped back into [0, range])."""
    walls = np.minimum(lasers, laser_range)
    if noise > 0:
        walls = np.clip(walls + rng.normal(0.0, noise * WALL_NOISE * laser_range, walls.shape), 0.0, laser_range)
    return np.minimum(walls.astype(np.float32), np.float32(laser_range))


def lasers7_observation(
    lasers: np.ndarray, forward_speed: np.ndarray, noise: float, rng: np.random.Generator,
    laser_range: float = LASER_RANGE,
) -> np.ndarray:
    """Assemble the (n, 8) float32 lasers7 observation (distances in metres, scaled by
    ``laser_range``)."""
    walls = np.minimum(lasers, laser_range) / laser_range
    if noise > 0:
        walls = np.clip(walls + rng.normal(0.0, noise * WALL_NOISE, walls.shape), 0.0, 1.0)
    obs = np.empty((len(lasers), 8), np.float32)
    obs[:, :7] = walls
    obs[:, 7] = np.minimum(np.maximum(forward_speed * (1.0 / SPEED_SCALE), -1.0), 1.0)
    return obs
