"""The race simulation: cars on a walled track, indexed by integer, no PettingZoo.

:class:`RaceSimulation` owns the pymunk space (rebuilt on every reset, so that a reset with a
seed always starts from the same solver state; a batch of many races has several), the
per-car arrays and the lap, crash and reward book-keeping. Controllers and tests can drive it
directly with an (n, 4) control array; :mod:`robo_arena.envs.race.env` adapts it to the
PettingZoo parallel API.

``RaceSimulation(config, n_races=R)`` runs R independent races of ``config.n_cars`` cars side
by side (cars ``r * n_cars .. (r + 1) * n_cars - 1`` are race r): one dynamics call, one sensor
call and one batch read of the physics state for all of them, which is what makes many small
races cheap (the per-step cost is mostly per call, not per car). The races lie on top of each
other on one track, :data:`RACES_PER_SPACE` of them to a pymunk space. Cars of different races
never collide or sense each other; each race has its own grid, step count, laps and
positions, and :meth:`RaceSimulation.reset_races` restarts some races while the others go on;
with ghost cars (``car_collisions=False``) :meth:`RaceSimulation.reset_cars` restarts single cars.
One thing is shared: the physics sub-step count of a control step follows the fastest car of
all races, so a race of a batch is not bit-identical to the same race run alone (it is when
every race of the batch is driven alike, e.g. R = 1; tested with the races in one space and
in two).

Every ``reset``, ``reset_races`` and ``step`` counts as a simulation call
(:func:`robo_arena.sim.parallel_env.simulation_calls`), however the simulation is driven, so
the harness's monitor also sees a method that races a simulation of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from robo_arena.envs.race import kernels, sensors
from robo_arena.envs.race.car_dynamics import (
    GRAVITY, CarSpec, steer_yaw_gain, substep_from_state, substep_velocities,
)
from robo_arena.envs.race.damage import torcs_damage
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.kinematic import KinematicCars, kinematic_turn_and_accel
from robo_arena.envs.race.track_sensing import TrackSensing, track_sensing
from robo_arena.envs.race.tracks import Track, TrackProjection, make_track
from robo_arena.sim import compiled
from robo_arena.sim.fast_states import fast_body_states
from robo_arena.sim.parallel_env import record_simulation_call
from robo_arena.sim.validation import check_int
from robo_arena.sim.world import ROBOT, WALL, ContactLog, add_static_segments, make_space

WALL_RADIUS = 0.1  # m, half thickness of the wall segments
CAR_RADIUS = 0.05  # m, rounding of the car body's corners
MAX_SUBSTEP_TRAVEL = 1.0  # m, no car moves further than this in one physics sub-step
# (less than half the car's width plus the wall's half thickness: a car cannot tunnel)
MIN_PHYSICS_HZ = 40.0  # Hz, the lowest physics rate (2 sub-steps at 20 Hz control)
DAMAGE_PER_IMPULSE = 0.05  # damage_model="threshold": points per N s of a contact's impulse ...
DAMAGE_IMPULSE_THRESHOLD = 600.0  # ... above this many N s in one sub-step (below it: none)
IMPULSE_DAMAGE_PER_IMPULSE = 0.1  # damage_model="impulse": points per N s of every contact's
# impulse, the factor TORCS's simuv2 applies to car-car impulses (collide.cpp, CAR_DAMMAGE), here
# applied to wall contacts too; summed over sub-steps it does not depend on the sub-step length,
# so pressing on a wall through a curve costs what its force times its duration is
GRID_FRONT_GAP = 6.0  # m, from the start line back to the first car on the grid
GRID_ROW_SPACING = 8.0  # m, between grid rows (two cars per row, staggered)
NO_CATEGORY = pymunk.ShapeFilter(categories=0, mask=0)
FIRST_RACE_BIT = 2  # collision-category bits 2..31 tell the races of one space apart
RACE_BITS = 32 - FIRST_RACE_BIT  # colliding races one space can keep apart
RACES_PER_SPACE = 4
"""Races of a batch that share one pymunk space (each further group of races gets its own).
pymunk's broad phase pairs every two cars whose boxes overlap, whether or not their filters
let them collide, and races driven by one policy lie on top of each other, so a few races to
a space keep those pairs few, while every space step has a fixed cost of its own
(``benchmarks/race_batch_throughput.py`` compares the layouts; docs/baselines/ppo.md has the
figures).
"""


@dataclass
class StepEvents:
    """What one control step did, per car (arrays of shape (n,))."""

    reward: np.ndarray
    crashed: np.ndarray  # bool, destroyed during this step
    finished: np.ndarray  # bool, completed max_laps during this step
    contact: np.ndarray  # bool, touched a wall or a car during this step
    stalled: np.ndarray  # bool, ended by the stall rule during this step (RaceConfig.stall_distance)


class RaceSimulation:
    """All cars of one race (or of ``n_races`` races side by side). Arrays are indexed by car
    number 0..n-1, n = n_races x n_cars; ``race[i]`` is car i's race."""

    def __init__(self, config: RaceConfig, spec: CarSpec = CarSpec(), n_races: int = 1):
        check_int("n_races", n_races, 1)
        if n_races > 1 and not isinstance(config.track, Track) and config.track == "random":
            raise ValueError(
                "n_races > 1 needs one fixed track for every race (track='random' draws a new track at "
                "each reset); pass a named track or a Track"
            )
        self.config = config
        self.spec = spec
        self.n_races = n_races
        self.cars_per_race = config.n_cars
        self.n = n_races * config.n_cars
        self.race = np.repeat(np.arange(n_races), config.n_cars)
        self.dt = 1.0 / config.control_hz
        self.min_substeps = max(1, math.ceil(MIN_PHYSICS_HZ / config.control_hz))
        self.track: Track | None = None
        self.sensing: TrackSensing | None = None
        self.steps = 0
        self.race_steps = np.zeros(n_races, np.int64)
        self.car_steps = np.zeros(self.n, np.int64)
        self.kinematic = None if config.dynamics != "kinematic" else KinematicCars(
            self.n, config.turn_step_deg, config.speed_step, config.max_speed)
        self.laser_range = None if config.sensors not in sensors.LASER_PRESETS else sensors.preset_laser_range(
            config.sensors, config.laser_range)
        self._race_sizes = (config.n_cars,) * n_races
        self._torcs_tables: kernels.TorcsTables | None = None  # the compiled torcs sensor's, of the last track
        self._advance_constants: tuple = (None, None)  # (track, the end-of-step kernel's constants on it)

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator) -> None:
        record_simulation_call()
        config = self.config
        track = make_track(config.track, rng)
        if track is not self.track:
            self.track = track
            self.sensing = track_sensing(track)
            # Edges a car can cross in one control step, plus margin (the track falls back
            # to a full search if the nearest edge is at the window's end).
            top_speed = self.spec.top_speed() if self.kinematic is None else self.kinematic.max_speed
            reach = top_speed * self.dt / float(track.edge_length.min())
            self.projection_window = int(math.ceil(reach)) + 2
        self._build_space()
        self._place_cars(rng)
        n = self.n
        self.rng = rng
        self.steps = 0  # control steps since this reset (every race)
        self.race_steps = np.zeros(self.n_races, np.int64)  # control steps of each race's episode
        self.car_steps = np.zeros(n, np.int64)  # control steps since each car's start (its lap clock)
        self.alive = np.ones(n, bool)  # still racing
        self.crashed = np.zeros(n, bool)
        self.finished = np.zeros(n, bool)
        self.stalled = np.zeros(n, bool)
        self.stall_mark = np.zeros(n)  # distance at the car's last stall check
        self.damage = np.zeros(n)
        self.lap = np.zeros(n, np.int64)
        self.clean_laps = np.zeros(n, np.int64)
        self.lap_dirty = np.zeros(n, bool)  # a contact happened during the current lap
        self.lap_times: list[list[float]] = [[] for _ in range(n)]
        self.lap_start_time = np.zeros(n)
        self.gear = np.ones(n, np.int64)
        self.controls = np.zeros((n, 4))
        if self.kinematic is not None:
            self.kinematic.restart(slice(None))
        self._read_state()
        projection = self.track.project(self.position)
        # A grid start's places as race 0's cars stand on them, by place: where reset_cars puts
        # a car back, with the projection this reset found there.
        k = self.cars_per_race
        self._grid_start = None if config.start != "grid" else (
            self.position[:k].copy(), self.heading[:k].copy(), TrackProjection(*(field[:k].copy() for field in projection)))
        self.track_index = projection.index
        self.s = projection.s
        # Net distance relative to the start line: cars start "behind" it (s - L), so the
        # first crossing starts lap 1 and lap k is counted when this reaches k * L.
        self.net_distance = self.s - track.length
        self.start_distance = self.net_distance.copy()
        self.projection = projection
        self.progress = np.zeros(n)

    def reset_races(self, races, rng: np.random.Generator) -> None:
        """Start the given races (indices) anew, on the same track, while the others go on.

        Their cars return to the start at rest and racing, with laps, damage and distances
        cleared; ``race_steps`` of those races restarts at 0. ``rng`` draws what a reset
        draws (the phase of a spread start), race by race in increasing race order.
        """
        races = np.unique(np.asarray(races, dtype=np.intp))
        if races.size and (races[0] < 0 or races[-1] >= self.n_races):
            raise ValueError(f"reset_races: race indices must be in [0, {self.n_races}), got {races.tolist()}")
        record_simulation_call()
        cars = np.flatnonzero(np.isin(self.race, races))
        self._place_cars(rng, races)
        self._restart(cars)
        self.race_steps[races] = 0

    def reset_cars(self, cars, rng: np.random.Generator) -> None:
        """Start the given cars (indices) anew, each on its own, while every other car goes on.

        Only for cars that do not interact (``car_collisions=False``): a car returns to its own
        grid place (a ``spread`` start draws one phase per car from ``rng``, in increasing car
        order), at rest and racing, with laps, damage and distances cleared, and its
        ``car_steps`` (the clock of its lap times) restarts at 0. ``race_steps`` is left alone:
        the car's race no longer has one start.
        """
        if self.config.car_collisions:
            raise ValueError("reset_cars needs car_collisions=False: a car restarted alone would land on the grid "
                             "among cars of its race that it collides with")
        cars = np.unique(np.asarray(cars, dtype=np.intp))
        if cars.size and (cars[0] < 0 or cars[-1] >= self.n):
            raise ValueError(f"reset_cars: car indices must be in [0, {self.n}), got {cars.tolist()}")
        record_simulation_call()
        if self.config.start == "grid":  # the place as the last reset computed it, not anew
            position, heading, projection = self._grid_start
            place = cars % self.cars_per_race
            self._set_at_rest(cars, position[place], heading[place])
            self._restart(cars, TrackProjection(*(field[place] for field in projection)))
        else:
            self._place_cars(rng, cars=cars)
            self._restart(cars)

    def _restart(self, cars: np.ndarray, fresh: TrackProjection | None = None) -> None:
        """Clear the race state of ``cars`` (sorted indices), just placed at the start
        (``fresh``: their projection onto the track, if known)."""
        for index in cars.tolist():
            # Out of the space and back: drops the contacts the car's shape still holds from
            # its crash, so a restarted race starts from the solver state of a fresh reset.
            # (Only the shape: removing a body would reorder pymunk's body array.)
            # And a position update of 0 s, which clears the body's bias velocity (the
            # solver's push out of the wall at the crash, else applied in the next sub-step).
            shape, race = self.shapes[index], self.race[index]
            space = self.spaces[self.space_of_race[race]]
            space.remove(shape)
            shape.filter = self.car_filters[race]
            space.add(shape)
            pymunk.Body.update_position(self.bodies[index], 0.0)
            self.lap_times[index] = []
        self.alive[cars] = True
        self.crashed[cars] = False
        self.finished[cars] = False
        self.stalled[cars] = False
        self.stall_mark[cars] = 0.0
        self.damage[cars] = 0.0
        self.lap[cars] = 0
        self.clean_laps[cars] = 0
        self.lap_dirty[cars] = False
        self.lap_start_time[cars] = 0.0
        self.gear[cars] = 1
        self.controls[cars] = 0.0
        self.progress[cars] = 0.0
        self.car_steps[cars] = 0
        if self.kinematic is not None:
            self.kinematic.restart(cars)
        self._read_state()
        if fresh is None:
            fresh = self.track.project(self.position[cars])
        fields = [old.copy() for old in self.projection]
        for field, new in zip(fields, fresh):
            field[cars] = new
        self.projection = TrackProjection(*fields)
        self.track_index = self.projection.index
        self.s = self.projection.s
        self.net_distance[cars] = fresh.s - self.track.length
        self.start_distance[cars] = self.net_distance[cars]

    def retire_races(self, races) -> None:
        """Take every car of the given races (indices) out of the race: they stop where they
        are, stop colliding and are no longer sensed, as a destroyed car does (``crashed`` and
        ``finished`` are left as they are). :meth:`reset_races` brings them back."""
        cars = np.isin(self.race, np.asarray(races, dtype=np.intp)) & self.alive
        if cars.any():
            self._retire(cars)

    def _build_space(self) -> None:
        """One pymunk space per group of :data:`RACES_PER_SPACE` races, each with the walls."""
        config, spec, k = self.config, self.spec, self.cars_per_race
        seg_a, seg_b = self.track.simplified_wall_segments()
        if self.n_races == 1:
            car_mask = WALL | (ROBOT if config.car_collisions else 0)
            self.car_filters = [pymunk.ShapeFilter(categories=ROBOT, mask=car_mask)]
        else:  # one category bit per race of a space: a car collides with the walls and its own race's cars
            if config.car_collisions and min(RACES_PER_SPACE, self.n_races) > RACE_BITS:
                raise ValueError(f"RACES_PER_SPACE={RACES_PER_SPACE}: at most {RACE_BITS} races of colliding "
                                 "cars fit in one space (one collision category each)")
            bits = [1 << (FIRST_RACE_BIT + r % RACES_PER_SPACE % RACE_BITS) for r in range(self.n_races)]
            self.car_filters = [
                pymunk.ShapeFilter(categories=bit, mask=WALL | (bit if config.car_collisions else 0)) for bit in bits
            ]
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Poly] = []
        self.spaces: list[pymunk.Space] = []
        self.space_of_race = np.arange(self.n_races) // RACES_PER_SPACE
        cars_per_space: list[int] = []
        for first in range(0, self.n_races, RACES_PER_SPACE):
            space = make_space()
            add_static_segments(space, seg_a, seg_b, WALL_RADIUS, category=WALL, friction=0.3)
            for race in range(first, min(first + RACES_PER_SPACE, self.n_races)):
                for _ in range(k):
                    body = pymunk.Body(spec.mass, spec.moment)
                    core = (spec.length - 2 * CAR_RADIUS, spec.width - 2 * CAR_RADIUS)
                    shape = pymunk.Poly.create_box(body, core, CAR_RADIUS)  # outer size: length x width
                    shape.friction = 0.5
                    shape.elasticity = 0.1
                    shape.collision_type = ROBOT
                    shape.filter = self.car_filters[race]
                    space.add(body, shape)
                    self.bodies.append(body)
                    self.shapes.append(shape)
            self.spaces.append(space)
            cars_per_space.append(len(self.bodies) - sum(cars_per_space))
        self.body_index = {body: i for i, body in enumerate(self.bodies)}
        geometry = config.damage_model == "torcs"  # its rules need each arbiter's normal and points
        self.contacts = [ContactLog(space, [(ROBOT, WALL), (ROBOT, ROBOT)], geometry) for space in self.spaces]
        self.states = fast_body_states(self.spaces, cars_per_space)  # rows in car order, space after space

    def _place_cars(self, rng: np.random.Generator, races: np.ndarray | None = None,
                    cars: np.ndarray | None = None) -> None:
        """Put the cars of ``races`` (default all), or the ``cars`` alone, at the start, at rest.
        A spread start draws one phase per race, or one per car for ``cars``."""
        track, k = self.track, self.cars_per_race
        if cars is None:
            races = np.arange(self.n_races) if races is None else races
            cars = (races[:, None] * k + np.arange(k)).ravel()  # race after race, car order
            groups, group_size = len(races), k
        else:
            groups, group_size = len(cars), 1
        slot = cars % k  # each car's place within its race
        if self.config.start == "grid":
            rows = slot // 2
            column = slot % 2  # 0: left of the axis, 1: right, half a row further back
            back = GRID_FRONT_GAP + rows * GRID_ROW_SPACING + column * GRID_ROW_SPACING / 2
            s = track.length - back
            lateral = np.where(column == 0, 1.0, -1.0) * track.width / 4
        else:  # spread: evenly around the track from a random phase (one per race or car), on the axis
            phase = np.repeat([rng.uniform(0.0, track.length) for _ in range(groups)], group_size)
            s = np.mod(phase + slot * track.length / k, track.length)
            lateral = np.zeros(len(slot))
        points, headings = track.point_at(s)
        normals = np.stack([-np.sin(headings), np.cos(headings)], axis=1)
        self._set_at_rest(cars, points + lateral[:, None] * normals, headings)

    def _set_at_rest(self, cars: np.ndarray, points: np.ndarray, headings: np.ndarray) -> None:
        """Put the bodies of ``cars`` at ``points`` (k, 2) facing ``headings`` (k,), at rest."""
        for index, point, heading in zip(cars.tolist(), points, headings):
            body = self.bodies[index]
            body.position = (float(point[0]), float(point[1]))
            body.angle = float(heading)
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0

    # ------------------------------------------------------------------- step
    def step(self, controls: np.ndarray) -> StepEvents:
        """Advance one control period. ``controls`` (n, 4): steer, throttle, brake, gear.

        Rows of cars that are no longer racing are ignored. The gear column is used only
        with ``gearbox="manual"``.
        """
        record_simulation_call()
        if (self.kinematic is None and compiled.enabled() and type(controls) is np.ndarray
                and controls.dtype == np.float64 and controls.shape == (self.n, 4)):
            return self._step_compiled(controls)
        config, spec = self.config, self.spec
        self.controls = np.where(self.alive[:, None], controls, 0.0)
        steer, throttle, brake, gear_cmd = self.controls.T
        gear = None if config.gearbox == "automatic" else np.rint(gear_cmd).astype(np.int64)
        alive_before = self.alive.copy()
        crashed_now = np.zeros(self.n, bool)
        contact_now = np.zeros(self.n, bool)

        if self.kinematic is None:
            yaw_gain = steer_yaw_gain(spec, steer)  # the same in every sub-step
            speed = np.hypot(self.velocity[:, 0], self.velocity[:, 1])
            top = float(speed.max(where=self.alive, initial=0.0))
            reach = (top + spec.grip * GRAVITY * self.dt) * self.dt
        else:  # seed 003's motion controller: the heading turns now, the speed holds for the step
            kinematic_velocity = self._start_kinematic_step()
            reach = float(self.kinematic.speed.max(initial=0.0)) * self.dt
        substeps = max(self.min_substeps, math.ceil(reach / MAX_SUBSTEP_TRAVEL))
        dt = self.dt / substeps
        parked = None if alive_before.all() else ~self.alive
        for _ in range(substeps):
            if self.kinematic is not None:
                new_state = kinematic_velocity.copy()
            else:
                state = self.states.read()
                velocity = state[:, 3:5].view(np.complex128)[:, 0]  # vx + i vy
                new_state, self.gear = substep_velocities(
                    spec, state[:, 0], velocity, state[:, 5], yaw_gain, throttle, brake, gear, dt
                )
            if parked is not None:
                new_state[parked] = 0.0
            self.states.write_velocities(new_state)
            for space in self.spaces:
                space.step(dt)
            if self._book_contacts(new_state, contact_now, crashed_now):
                parked = ~self.alive
        self.crashed |= crashed_now
        self.steps += 1
        self.race_steps += 1
        self.car_steps += 1
        self._read_state()
        finished_now = self._update_progress(alive_before & ~crashed_now, contact_now)
        stalled_now = self._apply_stall_rule()
        reward = self._reward(alive_before, crashed_now)
        return StepEvents(reward, crashed_now, finished_now, contact_now, stalled_now)

    def _step_compiled(self, controls: np.ndarray) -> StepEvents:
        """:meth:`step` of the single-track cars by the compiled kernels (the same floats): one
        kernel starts the step, two and numpy's ``tanh`` make each sub-step's velocities from
        one state read, one projects the cars and books their progress and reward."""
        config, spec, n = self.config, self.spec, self.n
        self.controls = masked = np.empty((n, 4))
        steer_tan = np.empty(n)
        top = kernels.step_controls_kernel(controls, self.alive, self.velocity, spec.max_steer, masked, steer_tan)
        np.tan(steer_tan, out=steer_tan)  # numpy's tan, as steer_yaw_gain's
        gear_in = None if config.gearbox == "automatic" else np.rint(masked[:, 3]).astype(np.int64)
        gear_out = np.empty(n, np.int64)
        alive_before = self.alive.copy()
        crashed_now = np.zeros(n, bool)
        contact_now = np.zeros(n, bool)
        reach = (top + spec.grip * GRAVITY * self.dt) * self.dt
        substeps = max(self.min_substeps, math.ceil(reach / MAX_SUBSTEP_TRAVEL))
        dt = self.dt / substeps
        scratch = np.empty(n)
        new_state = np.empty((n, 3))
        for _ in range(substeps):
            substep_from_state(spec, self.states.read(), steer_tan, masked, gear_in, self.alive, dt, new_state,
                               gear_out, scratch)
            self.states.write_velocities(new_state)
            for space in self.spaces:
                space.step(dt)
            self._book_contacts(new_state, contact_now, crashed_now)
        self.gear = gear_out if gear_in is None else gear_in
        self.crashed |= crashed_now
        self.steps += 1
        self.race_steps += 1
        self.car_steps += 1
        self._read_state()
        finished_now, reward = self._advance_compiled(alive_before, crashed_now, contact_now)
        stalled_now = self._apply_stall_rule()
        if reward is None:
            reward = self._reward(alive_before, crashed_now)
        return StepEvents(reward, crashed_now, finished_now, contact_now, stalled_now)

    def _advance_compiled(self, alive_before: np.ndarray, crashed_now: np.ndarray,
                          contact_now: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """``_update_progress`` (and the progress reward, else None) by the compiled kernels."""
        config, track, n = self.config, self.track, self.n
        index = np.empty(n, np.intp)
        fields = np.empty((6, n))  # s, lateral, heading, track_pos of the projection; progress; reward
        flags = np.empty((2, n), np.bool_)  # on a window's rim; lap completed
        delta, reward, completed = fields[4], fields[5], flags[1]
        progress_reward = config.reward == "progress"
        window = self.projection_window
        s_old = self.s
        laps = -1
        if window >= 1 and 2 * window + 1 < len(track.edge_length):
            if self._advance_constants[0] is not track:
                self._advance_constants = (track, np.array([track.length, 0.5 * track.width, self.dt,
                                                            config.progress_scale, config.crash_penalty]))
            laps = kernels.advance_kernel(self.position, self.track_index, window, kernels.edge_table(track),
                                          self._advance_constants[1], index, fields, flags, s_old, alive_before, crashed_now,
                                          self.net_distance, self.lap, self.car_steps, self.lap_start_time,
                                          progress_reward)
            projection = TrackProjection(index, *fields[:4])
        if laps < 0:  # a winner on a window's rim (or a track too short for a window): the wrapper's full search
            projection = kernels.project_near(track, self.position, self.track_index, window)
            laps = kernels.progress_reward_kernel(
                projection.s, s_old, alive_before, crashed_now, self.net_distance, self.lap, self.car_steps,
                self.dt, track.length, self.lap_start_time, progress_reward, config.progress_scale,
                config.crash_penalty, delta, completed, reward)
        self.projection = projection
        self.progress = delta
        self.s = projection.s
        self.track_index = projection.index
        finished_now = self._complete_laps(completed, contact_now) if laps else np.zeros(n, bool)
        return finished_now, reward if progress_reward else None

    def _apply_stall_rule(self) -> np.ndarray:
        """Retire the racing cars that gained less than ``stall_distance`` m along the
        centreline in their last ``stall_seconds`` (checked every ``stall_seconds`` of each
        car's own clock, from its start); off when ``stall_distance`` is None."""
        config = self.config
        stalled_now = np.zeros(self.n, bool)
        if config.stall_distance is None:
            return stalled_now
        period = max(1, round(config.stall_seconds * config.control_hz))
        check = self.alive & (self.car_steps % period == 0)
        if check.any():
            distance = self.distance()
            stalled_now = check & (distance - self.stall_mark < config.stall_distance)
            self.stall_mark[check] = distance[check]
            if stalled_now.any():
                self.stalled |= stalled_now
                self._retire(stalled_now)
        return stalled_now

    def _start_kinematic_step(self) -> np.ndarray:
        """Turn each racing car's body by its heading increment and return the (n, 3)
        velocities ``vx, vy, omega`` it holds for this step (see :mod:`kinematic`)."""
        turn, accel = kinematic_turn_and_accel(self.controls)
        heading, velocity = self.kinematic.step(self.heading, turn, accel, self.alive)
        for index in np.flatnonzero(self.alive).tolist():
            self.bodies[index].angle = float(heading[index])
        return velocity

    def _book_contacts(self, velocities: np.ndarray, contact_now: np.ndarray, crashed_now: np.ndarray) -> bool:
        """After a physics sub-step: mark the cars that touched something in ``contact_now``,
        apply the crash rule and retire (and mark in ``crashed_now``) the cars it ends; whether
        any car was retired. ``velocities``: those set before the sub-step."""
        if not any(log.contacts for log in self.contacts):
            return False
        touched = self._handle_contacts(velocities)
        if not touched.any():
            return False
        contact_now |= touched
        newly_dead = self._apply_crash_rule(touched) & self.alive
        if not newly_dead.any():
            return False
        crashed_now |= newly_dead
        self._retire(newly_dead)
        return True

    def _handle_contacts(self, velocities: np.ndarray) -> np.ndarray:
        """Mark the cars that touched something in the last physics step; add damage.
        ``velocities`` (n, 3): the ``vx, vy, omega`` set before that step (damage_model="torcs")."""
        touched = np.zeros(self.n, bool)
        contacts = [contact for log in self.contacts for contact in log.drain()]  # space after space
        impulse_model = self.config.damage_model == "impulse"
        threshold_model = self.config.damage_model == "threshold"
        for contact in contacts:
            for body in (contact.body_a, contact.body_b):
                index = self.body_index.get(body)
                if index is not None and self.alive[index]:
                    touched[index] = True
                    if impulse_model:
                        self.damage[index] += contact.impulse * IMPULSE_DAMAGE_PER_IMPULSE
                    elif threshold_model and contact.impulse > DAMAGE_IMPULSE_THRESHOLD:
                        self.damage[index] += contact.impulse * DAMAGE_PER_IMPULSE
        if self.config.damage_model == "torcs":
            self.damage += torcs_damage(contacts, self.body_index, self.bodies, velocities, self.alive)
        return touched

    def _apply_crash_rule(self, touched: np.ndarray) -> np.ndarray:
        self.lap_dirty |= touched
        self.clean_laps[touched] = 0
        if self.config.crash == "destroy":
            return touched
        return self.damage >= self.config.max_damage

    def _retire(self, cars: np.ndarray) -> None:
        """Take cars out of the race: they stop, stop colliding and are no longer sensed."""
        self.alive &= ~cars
        for index in np.flatnonzero(cars):
            self.shapes[index].filter = NO_CATEGORY
            self.bodies[index].velocity = (0.0, 0.0)
            self.bodies[index].angular_velocity = 0.0

    def _read_state(self) -> None:
        state = self.states.read()
        self.heading = state[:, 0]
        self.position = state[:, 1:3]
        self.velocity = state[:, 3:5]
        self.yaw_rate = state[:, 5]

    def _update_progress(self, racing: np.ndarray, contact: np.ndarray) -> np.ndarray:
        track = self.track
        projection = kernels.project_near(track, self.position, self.track_index, self.projection_window)
        self.projection = projection
        if compiled.enabled():  # the same floats in one call, lap-1 timers included
            delta, completed = kernels.progress(projection.s, self.s, racing, self.net_distance, self.lap,
                                                self.car_steps, self.dt, track.length, self.lap_start_time)
        else:
            delta = projection.s - self.s
            delta -= track.length * np.rint(delta / track.length)  # shortest way round
            delta = np.where(racing, delta, 0.0)
            self.net_distance += delta
            completed = racing & (self.net_distance >= (self.lap + 1) * track.length)
            # The timer of lap 1 starts at the first crossing of the line (never a car completing a lap).
            crossed_start = racing & (self.net_distance >= 0) & (self.net_distance - delta < 0)
            self.lap_start_time[crossed_start] = self.car_steps[crossed_start] * self.dt
        self.progress = delta
        self.s = projection.s
        self.track_index = projection.index
        return self._complete_laps(completed, contact)

    def _complete_laps(self, completed: np.ndarray, contact: np.ndarray) -> np.ndarray:
        """Book the laps ``completed`` (n,) this step (``contact``: the cars that touched
        something in it); retire the cars that have finished and return them (n,)."""
        finished_now = np.zeros(self.n, bool)
        for index in np.flatnonzero(completed):
            time = self.car_steps[index] * self.dt  # s since the car's start
            self.lap[index] += 1
            self.lap_times[index].append(float(time - self.lap_start_time[index]))
            self.lap_start_time[index] = time
            self.clean_laps[index] = 0 if self.lap_dirty[index] else self.clean_laps[index] + 1
            self.lap_dirty[index] = contact[index]
            if self.lap[index] >= self.config.max_laps:
                finished_now[index] = True
        if finished_now.any():
            self.finished |= finished_now
            self._retire(finished_now)
        return finished_now

    def _reward(self, alive_before: np.ndarray, crashed: np.ndarray) -> np.ndarray:
        config = self.config
        if config.reward == "progress":
            reward = self.progress * config.progress_scale - crashed * config.crash_penalty
        else:  # kth: seed 003 section 3.4.1
            near_wall = self.wall_gap() <= config.kth_safe_distance
            r = config.kth_ratio
            reward = np.where(crashed, -100.0 * r, np.where(near_wall, -5.0 * r, 1.0))
        return np.where(alive_before, reward, 0.0)

    # --------------------------------------------------------------- queries
    @property
    def race_length(self) -> float:
        """Metres of a whole race: ``max_laps`` laps of the track (for ``track="random"``,
        of the track the last reset drew; ValueError before the first)."""
        track = self.track
        if track is None:
            if not isinstance(self.config.track, Track) and self.config.track == "random":
                raise ValueError("race_length: track='random' draws its track at reset; reset first")
            track = make_track(self.config.track)
        return self.config.max_laps * track.length

    def wall_gap(self) -> np.ndarray:
        """(n,) metres between each car's side and the nearer wall (from the track position)."""
        half = 0.5 * self.track.width
        return half - np.abs(self.projection.lateral) - 0.5 * self.spec.width

    def car_frame_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        cos_h, sin_h = np.cos(self.heading), np.sin(self.heading)
        forward = self.velocity[:, 0] * cos_h + self.velocity[:, 1] * sin_h
        lateral = -self.velocity[:, 0] * sin_h + self.velocity[:, 1] * cos_h
        return forward, lateral

    def observe(self, rows: np.ndarray | None = None) -> np.ndarray:
        """(n, obs_size) float32 observations of every car (rows of retired cars included), or
        of the cars ``rows`` only ((len(rows), obs_size); the sensors are then computed for
        those cars alone, which is what a batch of races with many parked cars saves; with
        sensor noise the draws then differ from a full call's)."""
        config = self.config
        if config.sensors == "torcs" and config.sensor_noise == 0 and compiled.enabled():
            # observe_races's compiled call, with the sensor's tables kept from one call to the next
            self._torcs_tables = tables = kernels.torcs_tables(self.sensing, self._race_sizes, self._torcs_tables)
            projection = self.projection
            observations = kernels.torcs_observation(self.sensing, self.position, self.heading, self.velocity,
                                                     projection.index, projection.heading, projection.track_pos,
                                                     self.gear, self.alive, self._race_sizes, rows, tables)
            if observations is not None:
                return observations
        return observe_races([self], rows)

    def race_positions(self, rows: np.ndarray | None = None) -> np.ndarray:
        """(n,) 1-based race positions by distance covered, within each car's race (ties share
        the better place); or those of the cars ``rows`` only."""
        order = -self.net_distance.reshape(self.n_races, self.cars_per_race)  # per race, car order
        if rows is None:
            return 1 + (order[:, None, :] < order[:, :, None]).sum(axis=2).reshape(-1)
        rows = np.asarray(rows, dtype=np.intp)
        mine = order.reshape(-1)[rows]
        return 1 + (order[self.race[rows]] < mine[:, None]).sum(axis=1)

    def distance(self) -> np.ndarray:
        """(n,) metres covered along the centreline since the start (net of reversing)."""
        return self.net_distance - self.start_distance

    def race_distance(self) -> np.ndarray:
        """(n,) metres along the centreline from the start line (negative behind it, on the
        grid): how far round the race a car is, the figure race positions rank by. Unlike
        :meth:`distance`, it does not favour a car that started further back: two cars that
        stop at the same place have the same race distance, whatever their grid slots."""
        return self.net_distance.copy()


def observe_races(sims: list[RaceSimulation], rows: np.ndarray | None = None) -> np.ndarray:
    """Observations of every car of several races on one track, stacked race after race.

    Each sensor is one numpy call for all cars of all races (cars see opponents of their own
    race only). With sensor noise, each race draws from its own generator, so the result
    always equals ``np.concatenate([sim.observe() for sim in sims])``. ``rows`` (indices into
    that stack; one simulation only) restricts the result, and the sensors' work, to those cars.
    """
    first = sims[0]
    config = first.config
    if len(sims) > 1 and any(sim.track is not first.track or sim.config.sensors != config.sensors for sim in sims):
        raise ValueError("observe_races needs races on one track with one sensor preset")
    if rows is not None and len(sims) > 1:
        raise ValueError("observe_races: rows needs a single simulation")
    if config.sensor_noise > 0 and len(sims) > 1:
        return np.concatenate([observe_races([sim]) for sim in sims])
    if config.sensors == "torcs" and config.sensor_noise == 0 and compiled.enabled():
        observations = _compiled_torcs(sims, rows)
        if observations is not None:
            return observations
    if len(sims) > 1:
        stack = lambda get: np.concatenate([get(sim) for sim in sims])  # noqa: E731
    elif rows is None:
        stack = lambda get: get(first)  # noqa: E731
    else:
        stack = lambda get: get(first)[rows]  # noqa: E731
    position = stack(lambda sim: sim.position)
    heading = stack(lambda sim: sim.heading)
    edge = stack(lambda sim: sim.projection.index)
    velocity = stack(lambda sim: sim.velocity)
    # (vx + i vy) turned by -heading: forward speed + i lateral speed (left positive)
    car_frame = velocity.view(np.complex128)[:, 0] * np.exp(-1j * heading)
    forward = car_frame.real
    if config.sensors == "lasers7":
        laser_range = first.laser_range
        lasers = first.sensing.rangefinders_unchecked(position, heading, edge, sensors.LASER_RAY_ANGLES, laser_range)
        return sensors.lasers7_observation(lasers, forward, config.sensor_noise, first.rng, laser_range)
    if config.sensors == "lasers7_raw":
        lasers = first.sensing.rangefinders_unchecked(position, heading, edge, sensors.LASER_RAY_ANGLES,
                                                      first.laser_range)
        return sensors.lasers7_raw_observation(lasers, first.laser_range, config.sensor_noise, first.rng)
    lateral = car_frame.imag
    angle = stack(lambda sim: sim.projection.heading) - heading
    angle = (angle + np.pi) % (2 * np.pi) - np.pi
    ranges = first.sensing.rangefinders_unchecked(position, heading, edge, sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE)
    if rows is None:
        opponents = sensors.opponent_distances_by_race(position, heading, stack(lambda sim: sim.alive),
                                                       [sim.cars_per_race for sim in sims for _ in range(sim.n_races)])
    else:  # opponents are every present car of the race, not only the rows asked for
        opponents = sensors.opponent_distances_by_race(first.position, first.heading, first.alive,
                                                       [first.cars_per_race] * first.n_races, rows)
    return sensors.torcs_observation(
        angle, stack(lambda sim: sim.projection.track_pos), ranges, forward, lateral,
        stack(lambda sim: sim.gear), opponents, config.sensor_noise, first.rng,
    )


def _compiled_torcs(sims: list[RaceSimulation], rows: np.ndarray | None) -> np.ndarray | None:
    """:func:`observe_races` of the noise-free torcs preset in one compiled call (the same
    floats), or None where the kernel does not apply (see :func:`kernels.torcs_observation`)."""
    first = sims[0]
    if len(sims) == 1:
        get = lambda field: field(first)  # noqa: E731
    else:
        get = lambda field: np.concatenate([field(sim) for sim in sims])  # noqa: E731
    return kernels.torcs_observation(
        first.sensing, get(lambda sim: sim.position), get(lambda sim: sim.heading), get(lambda sim: sim.velocity),
        get(lambda sim: sim.projection.index), get(lambda sim: sim.projection.heading),
        get(lambda sim: sim.projection.track_pos), get(lambda sim: sim.gear), get(lambda sim: sim.alive),
        [sim.cars_per_race for sim in sims for _ in range(sim.n_races)], rows,
    )
