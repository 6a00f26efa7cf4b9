"""Compiled (numba) kernels of the race step: tyre model, track projection, lap book-keeping,
opponent sensors and the torcs observation.

Each kernel is a loop over cars that repeats, operation by operation, the numpy reference it
replaces (:func:`robo_arena.envs.race.car_dynamics.substep_velocities`,
:meth:`robo_arena.envs.race.tracks.Track.project_near`, the progress arithmetic of
``RaceSimulation._update_progress``, :func:`robo_arena.envs.race.sensors.opponent_distances`
and :func:`~robo_arena.envs.race.sensors.torcs_observation`), so both give the same floats;
the callers pick one with :func:`robo_arena.sim.compiled.enabled`. The rays over the culling
table are in :mod:`robo_arena.sim.raycast_kernels`.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from robo_arena.envs.race import sensors
from robo_arena.envs.race.tracks import Track, TrackProjection
from robo_arena.sim import compiled
from robo_arena.sim.compiled import complex_abs, complex_product, njit
from robo_arena.sim.raycast import EPS_T
from robo_arena.sim.raycast_kernels import fan_distances_kernel

OPPONENT_SECTORS = sensors.OPPONENT_SECTORS
_SECTOR_WIDTH = sensors.SECTOR_WIDTH
TORCS_RANGE = sensors.TORCS_RANGE
SPEED_SCALE = sensors.SPEED_SCALE


@njit
def _tyre_substep(c, s, vx, vy, u, w, tanh_u, yaw, yaw_gain, throttle, brake, automatic, g, shift_up, inv_top,
                  half_accel, drive_limit, drag, rolling, max_accel, yaw_accel, slip_rate, dt):
    """One car's sub-step of the tyre and engine model: ``(vx, vy, omega, gear)`` after it.

    ``c, s`` = cos, sin of the heading; ``u, w`` the car-frame velocity; ``g`` the gear, or
    where ``automatic`` the automatic gearbox's choice for ``u``."""
    if automatic:
        g = 1
        for threshold in shift_up:
            if threshold <= u:
                g += 1
    index = g + 1
    speed = abs(u)
    x = speed * inv_top[index]
    drive = (throttle * half_accel[index]) * (1.5 + x * (1.0 - x)) * (1.0 if x < 1.0 else 0.0)
    drive = min(max(drive, -drive_limit), drive_limit)
    resistance = drag * u * speed + rolling * tanh_u
    u_after_drive = u + (drive - resistance) * dt
    u_new = math.copysign(max(abs(u_after_drive) - brake * (max_accel * dt), 0.0), u_after_drive)
    accel_x = (u_new - u) * (1.0 / dt)
    lateral_capacity = math.sqrt(max(max_accel * max_accel - accel_x * accel_x, 0.0))
    yaw_limit = lateral_capacity / max(abs(u_new), 1e-3)
    target_yaw = min(max(u_new * yaw_gain, -yaw_limit), yaw_limit)
    max_yaw_change = yaw_accel * dt
    yaw_new = yaw + min(max(target_yaw - yaw, -max_yaw_change), max_yaw_change)
    desired_lateral = u_new * yaw_new - w * slip_rate
    accel_y = min(max(desired_lateral, -lateral_capacity), lateral_capacity)
    # velocity + (accel_x + i accel_y) * (turn * dt)
    change_x, change_y = complex_product(accel_x, accel_y, c * dt, s * dt)
    return vx + change_x, vy + change_y, yaw_new, g


@njit
def substep_velocities_kernel(turn, velocity, car_frame, tanh_u, yaw_rate, yaw_gain, throttle, brake, gear,
                              automatic, shift_up, inv_top, half_accel, drive_limit, drag, rolling, max_accel,
                              yaw_accel, slip_rate, dt, out, gear_out):
    """One sub-step of the tyre and engine model for every car (see ``substep_velocities``).

    ``turn`` (n,) complex ``exp(i heading)``, ``velocity`` (n,) complex world-frame velocity,
    ``car_frame`` (n,) complex ``u + i w`` and ``tanh_u`` = ``tanh(u)`` come from numpy (its
    ``tanh`` is not libm's, bit for bit); writes ``vx, vy, omega`` into ``out`` (n, 3) and the
    gears used into ``gear_out`` (the automatic choice where ``automatic``, else ``gear``)."""
    for i in range(turn.shape[0]):
        vx, vy, yaw, g = _tyre_substep(
            turn[i].real, turn[i].imag, velocity[i].real, velocity[i].imag, car_frame[i].real, car_frame[i].imag,
            tanh_u[i], yaw_rate[i], yaw_gain[i], throttle[i], brake[i], automatic, gear[i], shift_up,
            inv_top, half_accel, drive_limit, drag, rolling, max_accel, yaw_accel, slip_rate, dt)
        out[i, 0] = vx
        out[i, 1] = vy
        out[i, 2] = yaw
        gear_out[i] = g


@njit
def step_controls_kernel(controls, alive, velocity, max_steer, out, steer_angle):
    """The start of a control step: ``out`` (n, 4) = ``controls`` where the car is racing,
    else 0; ``steer_angle`` = the front wheel angle ``steer * max_steer``; returns the top
    speed ``hypot(vx, vy)`` of the racing cars (0 if none; NaN propagates, as numpy's max)."""
    top = 0.0
    for i in range(controls.shape[0]):
        if alive[i]:
            for column in range(4):
                out[i, column] = controls[i, column]
            speed = math.hypot(velocity[i, 0], velocity[i, 1])
            if top == top and (speed != speed or speed > top):
                top = speed
        else:
            for column in range(4):
                out[i, column] = 0.0
        steer_angle[i] = out[i, 0] * max_steer
    return top


@njit
def forward_speed_kernel(state, u):
    """Each car's forward speed ``re((vx + i vy) exp(-i heading))`` from a (n, 6) state read
    (``angle, x, y, vx, vy, omega``), into ``u`` (n,): the argument of the tyre model's tanh."""
    for i in range(state.shape[0]):
        h = state[i, 0]
        u[i] = complex_product(state[i, 3], state[i, 4], math.cos(h), -math.sin(h))[0]


@njit
def substep_kernel(state, tanh_u, steer_tan, inv_wheelbase, controls, gear, automatic, alive, shift_up, inv_top,
                   half_accel, drive_limit, drag, rolling, max_accel, yaw_accel, slip_rate, dt, out, gear_out):
    """One physics sub-step of the tyre and engine model for every car, from a (n, 6) state
    read: ``substep_velocities`` with the car frame turned here, the yaw gain
    ``tan(steer * max_steer) / wheelbase`` from ``steer_tan`` (numpy's tan), ``tanh_u`` from
    numpy's tanh of :func:`forward_speed_kernel`'s speeds, and the rows of cars that are not
    racing set to 0 (parked). Writes ``vx, vy, omega`` into ``out`` (n, 3), gears into ``gear_out``."""
    for i in range(state.shape[0]):
        h = state[i, 0]
        vx = state[i, 3]
        vy = state[i, 4]
        c = math.cos(h)
        s = math.sin(h)
        u, w = complex_product(vx, vy, c, -s)  # velocity * conj(exp(i h))
        new_vx, new_vy, yaw, g = _tyre_substep(
            c, s, vx, vy, u, w, tanh_u[i], state[i, 5], steer_tan[i] * inv_wheelbase, controls[i, 1], controls[i, 2],
            automatic, gear[i], shift_up, inv_top, half_accel, drive_limit, drag, rolling, max_accel,
            yaw_accel, slip_rate, dt)
        gear_out[i] = g
        if alive[i]:
            out[i, 0] = new_vx
            out[i, 1] = new_vy
            out[i, 2] = yaw
        else:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 0.0


@njit
def project_near_kernel(px, py, hint, window, ax, ay, dnx, dny, ddx, ddy, start, length, vertex_heading,
                        heading_step, track_length, half_width, index, s, lateral, heading, track_pos, rim):
    """:meth:`Track.project_near` for points ``(px, py)``: the nearest centreline edge within
    ``hint +- window`` (mod the edge count), with the same arithmetic (``r = z - a``,
    ``t = clip(re(r dn), 0, 1)``, ``e = r - t d``, the first smallest ``|e|``). Writes the
    projection's fields and ``rim`` (the winner on the window's rim: the caller searches those
    points in full)."""
    n = ax.shape[0]
    width = 2 * window + 1
    two_pi = 2.0 * np.pi
    for i in range(px.shape[0]):
        best_abs = np.inf
        best_col = 0
        bj = 0
        bt = 0.0
        bex = 0.0
        bey = 0.0
        for col in range(width):
            j = (hint[i] + col - window) % n
            rx = px[i] - ax[j]
            ry = py[i] - ay[j]
            t = complex_product(rx, ry, dnx[j], dny[j])[0]
            t = min(max(t, 0.0), 1.0)
            ex = rx - t * ddx[j]
            ey = ry - t * ddy[j]
            a = complex_abs(ex, ey)
            if a < best_abs:
                best_abs = a
                best_col = col
                bj = j
                bt = t
                bex = ex
                bey = ey
        side = complex_product(bex, bey, dnx[bj], dny[bj])[1]  # > 0: left of travel
        if bt >= 1.0:  # nearest to vertex j + 1: reported on edge j + 1 at t = 0
            bj = (bj + 1) % n
            bt = 0.0
        index[i] = bj
        off = math.copysign(best_abs, side)
        lateral[i] = off
        arc = start[bj] + bt * length[bj]
        if arc >= track_length:
            arc -= track_length
        s[i] = arc
        heading[i] = (vertex_heading[bj] + bt * heading_step[bj] + np.pi) % two_pi - np.pi
        track_pos[i] = off / half_width
        rim[i] = best_col % (width - 1) == 0


@njit
def opponent_distances_kernel(px, py, heading, present, race_first, race_stop, rows, out):
    """Nearest present car of the same race per 10-degree sector, for the cars ``rows``.

    Car ``i``'s race is cars ``race_first[i] .. race_stop[i] - 1``; ``out`` (len(rows), 36),
    pre-filled with inf, receives the distances. The pairs are those of each race (R x k x k),
    and the sector is found with the same float floor division as the numpy path."""
    two_pi = 2 * np.pi
    for row in range(rows.shape[0]):
        i = rows[row]
        for j in range(race_first[i], race_stop[i]):
            if j == i or not present[j]:
                continue
            dx = px[j] - px[i]
            dy = py[j] - py[i]
            distance = math.hypot(dx, dy)
            bearing = math.atan2(dy, dx) - heading[i]
            behind = (np.pi - bearing) % two_pi  # 0 = straight behind (+180 deg)
            sector = min(int(behind // _SECTOR_WIDTH), OPPONENT_SECTORS - 1)
            if distance < out[row, sector]:
                out[row, sector] = distance


@njit
def progress_kernel(s_new, s_old, racing, net_distance, lap, car_steps, dt, length, lap_start_time, delta,
                    completed):
    """The lap book-keeping arithmetic of a control step: each racing car's progress ``delta``
    along the centreline (the shortest way round), added to ``net_distance``; ``completed``
    where a lap is done; the lap-1 timer started where a car crossed the start line."""
    for i in range(s_new.shape[0]):
        d = s_new[i] - s_old[i]
        d -= length * np.rint(d / length)
        if not racing[i]:
            d = 0.0
        delta[i] = d
        net = net_distance[i] + d
        net_distance[i] = net
        completed[i] = racing[i] and net >= (lap[i] + 1) * length
        if racing[i] and net >= 0 and net - d < 0:
            lap_start_time[i] = car_steps[i] * dt


def progress(s_new, s_old, racing, net_distance, lap, car_steps, dt, length, lap_start_time):
    """:func:`progress_kernel` on fresh ``delta`` and ``completed`` arrays, which it returns."""
    n = len(s_new)
    delta = np.empty(n)
    completed = np.empty(n, np.bool_)
    progress_kernel(s_new, s_old, racing, net_distance, lap, car_steps, dt, length, lap_start_time, delta, completed)
    return delta, completed


@njit
def progress_reward_kernel(s_new, s_old, alive_before, crashed, net_distance, lap, car_steps, dt, length,
                           lap_start_time, progress_reward, progress_scale, crash_penalty, delta, completed, reward):
    """:func:`progress_kernel` for the cars racing through the step (``alive_before`` and not
    ``crashed`` in it), then, with ``progress_reward``, the progress reward of
    ``RaceSimulation._reward`` into ``reward`` (``delta * progress_scale - crashed *
    crash_penalty``, 0 for cars that were not racing). Returns the number of laps completed."""
    n = s_new.shape[0]
    racing = np.empty(n, np.bool_)
    for i in range(n):
        racing[i] = alive_before[i] and not crashed[i]
    progress_kernel(s_new, s_old, racing, net_distance, lap, car_steps, dt, length, lap_start_time, delta, completed)
    laps = 0
    for i in range(n):
        if completed[i]:
            laps += 1
        if progress_reward:
            penalty = 1.0 if crashed[i] else 0.0
            reward[i] = delta[i] * progress_scale - penalty * crash_penalty if alive_before[i] else 0.0
    return laps


@njit
def advance_kernel(position, hint, window, edges, constants, index, fields, flags, s_old, alive_before, crashed,
                   net_distance, lap, car_steps, lap_start_time, progress_reward):
    """The end of a control step: :func:`project_near_kernel` of the cars' ``position`` (n, 2),
    then :func:`progress_reward_kernel` from the new arc lengths. ``edges``: the track's
    :func:`edge_table`; ``constants``: track length, half width, control step (s), progress
    scale, crash penalty. Writes the projection's ``index`` and, in ``fields`` (6, n), its ``s,
    lateral, heading, track_pos``, then the progress and the reward; in ``flags`` (2, n) the
    window-rim marks and the laps completed. Returns the laps completed, or -1 (and no
    progress) where a winner lies on a window's rim: the caller then searches those points in
    full and runs :func:`progress_reward_kernel` itself."""
    track_length = constants[0]
    rim = flags[0]
    project_near_kernel(position[:, 0], position[:, 1], hint, window, edges[0], edges[1], edges[2], edges[3], edges[4],
                        edges[5], edges[6], edges[7], edges[8], edges[9], track_length, constants[1], index, fields[0],
                        fields[1], fields[2], fields[3], rim)
    for i in range(rim.shape[0]):
        if rim[i]:
            return -1
    return progress_reward_kernel(fields[0], s_old, alive_before, crashed, net_distance, lap, car_steps, constants[2],
                                  track_length, lap_start_time, progress_reward, constants[3], constants[4], fields[4],
                                  flags[1], fields[5])


@njit
def info_columns_kernel(rows, lap, clean_laps, net_distance, start_distance, damage, crashed, finished,
                        cars_per_race, ints, floats, flags):
    """The numbers of the info dicts of the cars ``rows``: ``ints`` (m, 3) lap, clean laps and
    race position (1 + the cars of its race with a larger ``net_distance``, as
    ``RaceSimulation.race_positions``), ``floats`` (m, 3) distance (``net_distance -
    start_distance``), race distance and damage, ``flags`` (m, 2) crashed and finished.
    Returns False (and fills nothing) unless every row is a car index in [0, n)."""
    n = lap.shape[0]
    for row in range(rows.shape[0]):
        if rows[row] < 0 or rows[row] >= n:
            return False
    for row in range(rows.shape[0]):
        i = rows[row]
        first = (i // cars_per_race) * cars_per_race
        mine = -net_distance[i]
        position = 1
        for j in range(first, first + cars_per_race):
            if -net_distance[j] < mine:
                position += 1
        ints[row, 0] = lap[i]
        ints[row, 1] = clean_laps[i]
        ints[row, 2] = position
        floats[row, 0] = net_distance[i] - start_distance[i]
        floats[row, 1] = net_distance[i]
        floats[row, 2] = damage[i]
        flags[row, 0] = crashed[i]
        flags[row, 1] = finished[i]
    return True


@lru_cache(maxsize=32)
def edge_arrays(track: Track) -> tuple:
    """A track's centreline edges as the float arrays :func:`project_near_kernel` reads."""
    a, d, dn, vertex_heading, heading_step = track.edge_tables()
    along = np.stack([track.cumulative[:-1], track.edge_length, vertex_heading, heading_step])
    return (np.ascontiguousarray(a.real), np.ascontiguousarray(a.imag), np.ascontiguousarray(dn.real),
            np.ascontiguousarray(dn.imag), np.ascontiguousarray(d.real), np.ascontiguousarray(d.imag),
            *(np.ascontiguousarray(row) for row in along))


@lru_cache(maxsize=32)
def edge_table(track: Track) -> np.ndarray:
    """:func:`edge_arrays` of a track as the rows of one (10, edges) array (one kernel argument)."""
    return np.stack(edge_arrays(track))


def project_near(track: Track, points: np.ndarray, hint: np.ndarray, window: int) -> TrackProjection:
    """``track.project_near(points, hint, window)``, by :func:`project_near_kernel` where the
    compiled kernels are on."""
    n = len(track.edge_length)
    if not compiled.enabled() or window < 1 or 2 * window + 1 >= n:
        return track.project_near(points, hint, window)
    k = len(points)
    index = np.empty(k, np.intp)
    fields = [np.empty(k) for _ in range(4)]
    rim = np.empty(k, np.bool_)
    project_near_kernel(points[:, 0], points[:, 1], hint, window, *edge_arrays(track), track.length,
                        0.5 * track.width, index, *fields, rim)
    result = TrackProjection(index, *fields)
    if rim.any():
        for field, exact in zip(result, track.project(np.asarray(points)[rim])):  # full search for those
            field[rim] = exact
    return result


def opponent_distances(positions: np.ndarray, headings: np.ndarray, present: np.ndarray,
                       race_first: np.ndarray, race_stop: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """(len(rows), 36) by :func:`opponent_distances_kernel` (every car without ``rows``)."""
    rows = np.arange(len(positions)) if rows is None else np.asarray(rows, dtype=np.intp)
    out = np.full((len(rows), OPPONENT_SECTORS), np.inf)
    opponent_distances_kernel(positions[:, 0], positions[:, 1], headings, present, race_first, race_stop, rows, out)
    return out


@njit
def torcs_observation_kernel(position, heading, velocity, edge, station_of_edge, track_heading, track_pos, gear,
                             present, race_first, race_stop, rows, sin_a, neg_cos_a, ends, table, counts, bin_scale,
                             n_bins, ray_range, eps_t, out):
    """The noise-free torcs observation of the cars ``rows`` into ``out`` (len(rows), 60)
    float32, from their ``position`` and ``velocity`` (n, 2): the rays
    (:func:`fan_distances_kernel`, from the stations of the cars' centreline edges ``edge``),
    the opponents (:func:`opponent_distances_kernel`) and the assembly of
    :func:`robo_arena.envs.race.sensors.torcs_observation`, with the same floats."""
    m = rows.shape[0]
    ranges = np.empty((m, sin_a.shape[0]))
    opponents = np.full((m, OPPONENT_SECTORS), np.inf)
    station = np.empty(m, station_of_edge.dtype)
    fan_x, fan_y, fan_heading = np.empty(m), np.empty(m), np.empty(m)
    for row in range(m):
        i = rows[row]
        station[row] = station_of_edge[edge[i]]
        fan_x[row] = position[i, 0]
        fan_y[row] = position[i, 1]
        fan_heading[row] = heading[i]
    fan_distances_kernel(fan_x, fan_y, fan_heading, station, sin_a, neg_cos_a, ends, table, counts, bin_scale, n_bins,
                         ray_range, eps_t, ranges)
    opponent_distances_kernel(position[:, 0], position[:, 1], heading, present, race_first, race_stop, rows, opponents)
    two_pi = 2.0 * np.pi
    for row in range(m):
        i = rows[row]
        h = heading[i]
        forward, lateral = complex_product(velocity[i, 0], velocity[i, 1], math.cos(-h), math.sin(-h))  # v exp(-i h)
        angle = (track_heading[i] - h + np.pi) % two_pi - np.pi
        out[row, 0] = angle / np.pi
        out[row, 1] = min(max(track_pos[i], -1.0), 1.0)
        for r in range(ranges.shape[1]):
            out[row, 2 + r] = min(ranges[row, r], TORCS_RANGE) / TORCS_RANGE
        out[row, 21] = min(max(forward * (1.0 / SPEED_SCALE), -1.0), 1.0)
        out[row, 22] = min(max(lateral * (1.0 / SPEED_SCALE), -1.0), 1.0)
        out[row, 23] = gear[i] / 6.0
        for sector in range(OPPONENT_SECTORS):
            out[row, 24 + sector] = min(opponents[row, sector], TORCS_RANGE) / TORCS_RANGE


class TorcsTables:
    """What :func:`torcs_observation_kernel` reads of a track's sensing, for races of
    ``race_sizes`` cars: built once per (sensing, race sizes), see :func:`torcs_tables`."""

    def __init__(self, sensing, race_sizes: tuple):
        self.sensing = sensing
        self.race_sizes = race_sizes
        self.station_of_edge, culler = sensing.tables(sensors.TORCS_RANGE)
        self.usable = culler.counts_positive  # else an empty (station, heading bin): the numpy path
        self.race_first, self.race_stop = sensors.race_bounds(race_sizes)
        self.all_rows = np.arange(sum(race_sizes))
        self.sin_a, self.neg_cos_a, self.ends = culler.kernel_rays(sensors.TRACK_RAY_ANGLES)
        self.table, self.counts, self.bin_scale, self.n_bins = (culler.table, culler.counts, culler.bin_scale,
                                                                 culler.n_heading_bins)


def torcs_tables(sensing, race_sizes, last: TorcsTables | None = None) -> TorcsTables:
    """``last`` if it was built for this ``sensing`` and ``race_sizes``, else new tables."""
    race_sizes = tuple(race_sizes)
    if last is not None and last.sensing is sensing and last.race_sizes == race_sizes:
        return last
    return TorcsTables(sensing, race_sizes)


def torcs_observation(sensing, position, heading, velocity, edge, track_heading, track_pos, gear, present, race_sizes,
                      rows=None, tables: TorcsTables | None = None):
    """(len(rows), 60) float32 noise-free torcs observations by :func:`torcs_observation_kernel`
    (every car without ``rows``), or None where the rays' culling table has an empty (station,
    heading bin) (the numpy path handles those). ``tables``: :func:`torcs_tables` of ``sensing``
    and ``race_sizes``, if the caller keeps them."""
    if tables is None:
        tables = torcs_tables(sensing, race_sizes)
    if not tables.usable:
        return None
    rows = tables.all_rows if rows is None else np.asarray(rows, dtype=np.intp)
    out = np.empty((len(rows), 60), np.float32)
    torcs_observation_kernel(position, heading, velocity, edge, tables.station_of_edge, track_heading, track_pos, gear,
                             present, tables.race_first, tables.race_stop, rows, tables.sin_a, tables.neg_cos_a,
                             tables.ends, tables.table, tables.counts, tables.bin_scale, tables.n_bins,
                             sensors.TORCS_RANGE, EPS_T, out)
    return out
