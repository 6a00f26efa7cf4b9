"""The rover simulation: e-puck-sized robots on the line-following floor, indexed by integer.

:class:`RoverSimulation` owns the pymunk space (rebuilt on every reset, so that a seeded reset
always starts from the same solver state), the per-rover arrays and the book-keeping of
routes, collisions and fitness. It does not import PettingZoo: controllers and tests can drive
it with an (n, 2) array of wheel commands; :mod:`robo_arena.envs.rover.env` adapts it to the
parallel API.

Physics: pymunk moves the round bodies and resolves contacts with the walls, the boxes and
each other; every physics sub-step the wheel commands become body velocities (the arithmetic
of :func:`robo_arena.sim.drive.body_velocities`, on each body's angle), so the wheels are ideal
(no slip) and contacts only stop penetration. The line, the zone and the beacon are geometry
(:mod:`robo_arena.envs.rover.arena`), not physics.

The sensors and the book-keeping after the physics run in compiled kernels
(:mod:`robo_arena.envs.rover.kernels`) or, with ``ROBO_ARENA_NUMBA=0`` or without numba, in
the numpy reference below; both give the same floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from robo_arena.envs.rover import kernels, sensors
from robo_arena.envs.rover.arena import GOAL_RADIUS, Floor, box_centres_for
from robo_arena.envs.rover.config import RoverConfig
from robo_arena.sim import compiled, drive
from robo_arena.sim.robots import NO_COLLISION, build_robot_space, check_starts_apart

MAX_PHYSICS_STEP = 0.032  # s: an e-puck at full speed moves 4 mm per physics step (Webots' usual basicTimeStep)
WALL_RADIUS = 0.01  # m, half thickness of the walls (their inner faces bound the floor)
COLLISION_SLOP = 0.0005  # m of overlap pymunk tolerates (its default, 0.1, is for metre-sized bodies)
GOAL_BONUS = 0.25  # seed 002: the fitness is raised by 25 % when the objectives are met
PENALTY_WEIGHT = 0.25  # seed 002 Eq. 3
ON_LINE = 0.5  # gs1 below this reading counts as "on the line" (time_on_line)
ROUTE_NAMES = (None, "A", "B")
# The setters of pymunk's Body, called directly: assigning the attributes goes through pymunk's
# own __setattr__ first, which costs as much again.
_SET_VELOCITY = pymunk.Body.velocity.fset
_SET_ANGULAR_VELOCITY = pymunk.Body.angular_velocity.fset


@dataclass
class StepEvents:
    """What one control step did, per rover (arrays of shape (n,))."""

    reward: np.ndarray
    reached: np.ndarray  # bool, entered the reward zone during this step
    truncated: bool  # the time limit was reached


class RoverSimulation:
    """All rovers of one episode. Arrays are indexed by rover number 0..n-1."""

    def __init__(self, config: RoverConfig, spec: drive.DiffDriveSpec = drive.EPUCK):
        self.config = config
        self.spec = spec
        self.n = config.n_rovers
        self.agent_names = [f"rover_{i}" for i in range(self.n)]
        self.dt = config.control_step
        self.substeps = max(1, math.ceil(self.dt / MAX_PHYSICS_STEP - 1e-9))
        self.max_steps = config.max_cycles  # control steps (max_seconds resolved by the config)
        self.floor = Floor(box_centres_for(config.boxes), config.box_size)
        self.rays = sensors.ProximityRays(spec.radius, (0.0, 0.0, *self.floor.size), self.floor.boxes)
        self.proximity_columns = list(range(sensors.N_PROXIMITY)) if config.sensors == "all8" else list(sensors.FRONT6)
        self._columns = np.array(self.proximity_columns, dtype=np.int64)
        self.obs_size = sensors.N_GROUND + len(self.proximity_columns) + 1
        # Objects of seed 002 Eq. 3: the reward zone and every box (3 with the default boxes, as in the seed).
        self.objects = np.vstack([self.floor.goal[None, :], self.floor.box_centres])
        self._geometry = kernels.RoverGeometry(self.floor, self.rays, self.objects)
        self.steps = 0
        self.potential = None
        self._check_default_starts()

    def _check_default_starts(self) -> None:
        pose = self.floor.start_poses(self.n)
        clear = self.floor.clearance(pose[:, :2]) - self.spec.radius - self.config.start_jitter
        if (clear <= 0).any():
            raise ValueError(f"boxes={self.config.boxes!r}: a box overlaps the start queue on the start segment "
                             f"(x = {pose[0, 0]}, y <= {pose[0, 1] + self.spec.radius:.3f})")

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator, beacon: bool | None = None, starts: np.ndarray | None = None) -> None:
        """New episode. ``beacon`` None draws it; ``starts`` (n, 3) rows ``x, y, heading`` override the queue."""
        config, n = self.config, self.n
        draw = rng.random()  # always drawn, so that the start jitter is the same in both beacon states
        self.beacon = bool(draw < config.beacon_probability) if beacon is None else bool(beacon)
        self.correct = 1 if self.beacon else 2  # route code: lit -> A, unlit -> B
        self.route_name = "A" if self.beacon else "B"
        self.route_length = self.floor.routes[self.route_name].length
        pose = self.floor.start_poses(n)
        pose[:, 0] += rng.uniform(-config.start_jitter, config.start_jitter, size=n)
        pose[:, 2] += rng.uniform(-config.heading_jitter, config.heading_jitter, size=n)
        if starts is not None:
            pose = np.asarray(starts, dtype=np.float64)
            self._check_starts(pose)
        self._build_space(pose)
        self.steps = 0
        self.alive = np.ones(n, bool)
        self.reached = np.zeros(n, bool)
        self.route = np.zeros(n, np.int64)  # 0 none yet, 1 A, 2 B
        self.collisions = np.zeros(n, np.int64)
        self.touching = np.zeros(n, bool)  # in contact during the last physics step
        self._touching_any = False
        self._no_collisions = np.zeros(n, np.int64)  # read only: the events of a step without contacts
        self.time_on_line = np.zeros(n)
        self.elapsed = np.zeros(n)
        self.commands = np.zeros((n, 2))
        self._correction = np.zeros((n, 3))
        self.phi_sum = np.zeros(n)  # running sum of seed 002 Eq. 1 over the rover's steps
        self.phi_steps = np.zeros(n, np.int64)
        self._read_state()
        d = self._object_distances()
        self.object_start = np.maximum(d, 1e-6)
        self.object_min = d.copy()
        self._sense()
        self.potential = None
        self.potential = self._potential()
        self._fitness = self._compute_fitness()

    def _check_starts(self, pose: np.ndarray) -> None:
        names, r = self.agent_names, self.spec.radius
        if pose.shape != (self.n, 3) or not np.isfinite(pose).all():
            raise ValueError(f"options['start'] must give a finite (x, y, heading) for each of {names}")
        clearance = self.floor.clearance(pose[:, :2])
        for i in np.flatnonzero(clearance < r):
            w, h = self.floor.size
            raise ValueError(
                f"options['start'] puts {names[i]} at {pose[i, :2].tolist()}, where its body ({r} m radius) "
                f"overlaps a wall or box; allowed: x in [{r}, {w - r}], y in [{r}, {h - r}], clear of the boxes"
            )
        check_starts_apart(pose, names, r)

    def _build_space(self, pose: np.ndarray) -> None:
        (w, h), boxes = self.floor.size, self.floor.box_corners()
        world = build_robot_space(w, h, boxes, pose, self.spec, WALL_RADIUS, COLLISION_SLOP)
        self.space, self.bodies, self.shapes = world.space, world.bodies, world.shapes
        self.body_index, self.contacts, self.states = world.body_index, world.contacts, world.states

    # ------------------------------------------------------------------- step
    def step(self, commands: np.ndarray) -> StepEvents:
        """Advance one control step. ``commands`` (n, 2): left, right wheel in [-1, 1].

        Rows of rovers that have reached the zone are ignored.
        """
        spec, fast = self.spec, compiled.enabled()
        commands = np.asarray(commands, dtype=np.float64)
        alive_before = self.alive.copy()
        if fast:
            self.commands, speed, turn = np.empty((self.n, 2)), np.empty(self.n), np.empty(self.n)
            kernels.drive_kernel(commands, alive_before, spec.max_wheel_speed, spec.axle, self.commands, speed, turn)
        else:
            self.commands = np.where(alive_before[:, None], np.clip(commands, -1.0, 1.0), 0.0)
            v_left, v_right = drive.wheel_speeds(self.commands, spec.max_wheel_speed)
            speed, turn = drive.body_twist(v_left, v_right, spec.axle)
        new_collisions = self._physics(alive_before, speed.tolist(), turn.tolist())
        self.steps += 1
        if new_collisions is not self._no_collisions:
            self.collisions += new_collisions
        self._read_state()
        if fast:
            return self._step_compiled(alive_before, new_collisions)
        return self._step_numpy(alive_before, new_collisions)

    def _step_numpy(self, alive_before: np.ndarray, new_collisions: np.ndarray) -> StepEvents:
        """The sensors and the book-keeping of :meth:`step` after the physics (numpy reference):
        ``alive_before`` (n,) the rovers running at the step's start, ``new_collisions`` (n,)."""
        self._sense()
        self.elapsed += self.dt * alive_before
        self.time_on_line += self.dt * (alive_before & (self._ground[:, 1] < ON_LINE))
        # The first branch entered is the route taken (a later change of branch does not count).
        self.route = np.where(alive_before & (self.route == 0) & (self._branch > 0), self._branch, self.route)
        self.object_min = np.minimum(self.object_min, self._object_distances())
        self._accumulate_phi(alive_before)
        reached_now = alive_before & self.floor.in_goal(self.position)
        for i in np.flatnonzero(reached_now):
            self._park(i)
        truncated = self.steps >= self.max_steps
        potential = self._potential()
        gain = np.where(alive_before, potential - self.potential, 0.0)
        self.potential = potential
        self._fitness = self._compute_fitness()
        if self.config.reward == "fitness":  # the whole fitness, in the rover's last step
            reward = np.where(reached_now | (alive_before & truncated), self._fitness, 0.0)
        else:
            success_now = reached_now & (self.route == self.correct)
            reward = gain + 1.0 * success_now - self.config.collision_penalty * new_collisions
        return StepEvents(reward, reached_now, truncated)

    def _physics(self, alive_before: np.ndarray, speed: list, turn: list) -> np.ndarray:
        """The physics sub-steps of one control step at each body's forward ``speed`` (m/s) and
        ``turn`` rate (rad/s); returns (n,) new collision events.

        Each sub-step writes every body's ``vx, vy, omega`` from its angle (the arithmetic of
        :func:`robo_arena.sim.drive.body_velocities`, on Python floats: body by body is cheaper
        than a batch for a few rovers), steps the space and reads the contacts.
        """
        new_collisions = self._no_collisions  # replaced by a new array at the first contact
        dt = self.dt / self.substeps
        bodies, contacts = self.bodies, self.contacts
        touching = self._touching_any
        for _ in range(self.substeps):
            corrections = self._correction.tolist() if touching else None
            command = []  # 0 for parked rovers
            for i, body in enumerate(bodies):
                angle, v, omega = body.angle, speed[i], turn[i]
                vx, vy = v * math.cos(angle), v * math.sin(angle)
                command.append((vx, vy, omega))
                if corrections is not None:
                    cx, cy, comega = corrections[i]
                    vx, vy, omega = vx + cx, vy + cy, omega + comega
                _SET_VELOCITY(body, (vx, vy))
                _SET_ANGULAR_VELOCITY(body, omega)
            self.space.step(dt)
            if not (contacts.contacts or touching):
                continue  # no contact before nor now: nothing to count, no correction to carry
            in_contact = self._contacts(alive_before)
            new_collisions = new_collisions + (in_contact & ~self.touching)  # a collision event is a contact onset
            self.touching = in_contact
            touching = self._touching_any = bool(in_contact.any())
            if touching:
                # pymunk moves the bodies with the velocities written before the step and only then
                # solves the contacts: carry the solver's correction of a touching rover's velocity
                # into the next step, so that rovers push and slide instead of overlapping.
                after = self.states.read()[:, 3:6]
                self._correction = np.where(in_contact[:, None], after - np.array(command), 0.0)
            else:
                self._correction[:] = 0.0
        return new_collisions

    def _step_compiled(self, alive_before: np.ndarray, new_collisions: np.ndarray) -> StepEvents:
        """The sensors and the book-keeping of :meth:`step` after the physics, in
        :func:`kernels.step_kernel` (the numpy reference is the rest of :meth:`step`); the
        sensor arrays are overwritten in place."""
        n, config, g = self.n, self.config, self._geometry
        route, potential, fitness, reward = np.empty(n, np.int64), np.empty(n), np.empty(n), np.empty(n)
        reached_now = np.empty(n, bool)
        truncated = self.steps >= self.max_steps
        arrivals = kernels.step_kernel(
            self.position, self.heading, self.beacon, g.rays, g.slabs, g.table, g.radius, g.robot_reach2, g.segments,
            g.lateral, g.route_s[self.route_name], g.bounds[self.route_name], g.points, self._proximity, self._ground,
            self._branch, self._progress_m, self._light, alive_before, self.alive, self.reached, self.commands,
            self.object_min, self.object_start, self.elapsed, self.time_on_line, self.phi_sum, self.phi_steps,
            self.route, self.potential, new_collisions, self.dt, ON_LINE, self.correct, self.route_length,
            GOAL_RADIUS, GOAL_BONUS, PENALTY_WEIGHT, config.reward == "fitness", truncated, config.collision_penalty,
            route, potential, fitness, reward, reached_now)
        self.route, self.potential, self._fitness = route, potential, fitness
        if arrivals:
            for i in np.flatnonzero(reached_now):
                self._park(i)
        return StepEvents(reward, reached_now, truncated)

    def _contacts(self, alive: np.ndarray) -> np.ndarray:
        """(n,) bool: rovers touching a wall, box or live rover in the last physics step."""
        touched = np.zeros(self.n, bool)
        for contact in self.contacts.drain():
            i, j = self.body_index.get(contact.body_a), self.body_index.get(contact.body_b)
            if i is not None and j is not None:
                if alive[i] and alive[j]:
                    touched[i] = touched[j] = True
                continue
            k = i if j is None else j
            if k is not None and alive[k]:
                touched[k] = True
        return touched

    def _park(self, i: int) -> None:
        """A rover in the zone leaves the episode: it stops, stops colliding and is no longer sensed."""
        self.alive[i] = False
        self.reached[i] = True
        self.shapes[i].filter = NO_COLLISION
        self.bodies[i].velocity = (0.0, 0.0)
        self.bodies[i].angular_velocity = 0.0
        self._correction[i] = 0.0

    # ----------------------------------------------------------------- reward
    def _accumulate_phi(self, alive: np.ndarray) -> None:
        """Seed 002 Eq. 1-2 for this step: V (1 - sqrt(dv)) (1 - i) rho."""
        left, right = self.commands[:, 0], self.commands[:, 1]  # 0 for parked rovers
        forward = 0.5 * (left + right)  # V in [-1, 1]
        turning = 0.5 * np.abs(left - right)  # dv in [0, 1]
        p = self._proximity
        nearest = np.maximum(p[:, :3].max(axis=1), p[:, 5:].max(axis=1))  # i: the six front sensors
        on_line = 1.0 - self._ground.sum(axis=1) * (1.0 / sensors.N_GROUND)  # rho
        self.phi_sum += forward * (1.0 - np.sqrt(turning)) * (1.0 - nearest) * on_line
        self.phi_steps += alive

    def fitness(self) -> np.ndarray:
        """(n,) seed 002 fitness so far (see :meth:`_compute_fitness`)."""
        return self._fitness

    def _compute_fitness(self) -> np.ndarray:
        """(n,) seed 002 fitness so far: mean Eq. 1 over the rover's steps, +25 % when it reached the
        zone by the correct route, minus the Eq. 3 distance penalty."""
        mean = self.phi_sum / np.maximum(self.phi_steps, 1)
        bonus = np.where(self.success(), 1.0 + GOAL_BONUS, 1.0)
        ratio = (self.object_min / self.object_start).mean(axis=1)
        return mean * bonus - PENALTY_WEIGHT * np.abs(mean) * ratio

    def success(self) -> np.ndarray:
        return self.reached & (self.route == self.correct)

    def _potential(self) -> np.ndarray:
        """(n,) fraction of the correct route covered (projection of the centre), frozen once a rover
        has taken the wrong branch."""
        fraction = self._progress_m / self.route_length
        wrong = (self.route > 0) & (self.route != self.correct)
        if self.potential is None:
            return fraction
        return np.where(wrong, self.potential, fraction)

    def progress(self) -> np.ndarray:
        """(n,) fraction of the correct route covered (frozen on the wrong branch)."""
        return self.potential

    # ---------------------------------------------------------------- sensing
    def _object_distances(self) -> np.ndarray:
        return np.hypot(*(self.position[:, None, :] - self.objects[None, :, :]).transpose(2, 0, 1))

    def _sense(self) -> None:
        if compiled.enabled():
            self._sense_compiled()
            return
        self._proximity = self.rays.read(self.position, self.heading, self.alive)
        points = sensors.ground_points(self.position, self.heading).reshape(-1, 2)
        line = self.floor.query(points, self.position, self.route_name)
        self._ground = line.reflectance.reshape(self.n, sensors.N_GROUND)
        self._branch = line.branch
        self._progress_m = line.progress
        self._light = sensors.light_reading(self.position, self.floor.beacon, self.beacon)

    def _sense_compiled(self) -> None:
        """:meth:`_sense` in :func:`kernels.sense_kernel` (into new arrays, which the steps then
        overwrite)."""
        n, g = self.n, self._geometry
        self._proximity, self._ground = np.empty((n, sensors.N_PROXIMITY)), np.empty((n, sensors.N_GROUND))
        self._branch, self._progress_m, self._light = np.empty(n, np.int64), np.empty(n), np.empty(n)
        kernels.sense_kernel(self.position, self.heading, self.alive, self.beacon, g.rays, g.slabs, g.table, g.radius,
                             g.robot_reach2, g.segments, g.lateral, g.route_s[self.route_name],
                             g.bounds[self.route_name], g.points, self._proximity, self._ground, self._branch,
                             self._progress_m, self._light)

    def _read_state(self) -> None:
        rows = []
        for body in self.bodies:
            x, y = body.position
            rows.append((body.angle, x, y))
        state = np.array(rows)
        self.heading = state[:, 0]
        self.position = state[:, 1:3]

    def observe(self) -> np.ndarray:
        """(n, obs_size) float32: 3 ground, 8 (or 6) proximity, 1 light."""
        obs = np.empty((self.n, self.obs_size), np.float32)
        if compiled.enabled():
            kernels.observe_kernel(self._ground, self._proximity, self._columns, self._light, obs)
            return obs
        obs[:, : sensors.N_GROUND] = self._ground
        obs[:, sensors.N_GROUND : -1] = self._proximity[:, self.proximity_columns]
        obs[:, -1] = self._light
        return obs

    def route_names(self) -> list:
        return [ROUTE_NAMES[k] for k in self.route.tolist()]
