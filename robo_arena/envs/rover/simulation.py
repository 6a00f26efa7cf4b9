"""The rover simulation: e-puck-sized robots on the line-following floor, indexed by integer.

:class:`RoverSimulation` owns the pymunk space (rebuilt on every reset, so that a seeded reset
always starts from the same solver state), the per-rover arrays and the book-keeping of
routes, collisions and fitness. It does not import PettingZoo: controllers and tests can drive
it with an (n, 2) array of wheel commands; :mod:`robo_arena.envs.rover.env` adapts it to the
parallel API.

Physics: pymunk moves the round bodies and resolves contacts with the walls, the boxes and
each other; every physics sub-step the wheel commands become body velocities
(:mod:`robo_arena.sim.drive`), written with one batched call, so the wheels are ideal (no
slip) and contacts only stop penetration. The line, the zone and the beacon are geometry
(:mod:`robo_arena.envs.rover.arena`), not physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robo_arena.envs.rover import sensors
from robo_arena.envs.rover.arena import Floor, box_centres_for
from robo_arena.envs.rover.config import RoverConfig
from robo_arena.sim import drive
from robo_arena.sim.robots import NO_COLLISION, build_robot_space, check_starts_apart

MAX_PHYSICS_STEP = 0.032  # s: an e-puck at full speed moves 4 mm per physics step (Webots' usual basicTimeStep)
WALL_RADIUS = 0.01  # m, half thickness of the walls (their inner faces bound the floor)
COLLISION_SLOP = 0.0005  # m of overlap pymunk tolerates (its default, 0.1, is for metre-sized bodies)
GOAL_BONUS = 0.25  # seed 002: the fitness is raised by 25 % when the objectives are met
PENALTY_WEIGHT = 0.25  # seed 002 Eq. 3
ON_LINE = 0.5  # gs1 below this reading counts as "on the line" (time_on_line)
ROUTE_NAMES = (None, "A", "B")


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
        self.obs_size = sensors.N_GROUND + len(self.proximity_columns) + 1
        # Objects of seed 002 Eq. 3: the reward zone and every box (3 with the default boxes, as in the seed).
        self.objects = np.vstack([self.floor.goal[None, :], self.floor.box_centres])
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
        spec = self.spec
        alive_before = self.alive.copy()
        self.commands = np.where(alive_before[:, None], np.clip(commands, -1.0, 1.0), 0.0)
        v_left, v_right = drive.wheel_speeds(self.commands, spec.max_wheel_speed)
        new_collisions = np.zeros(self.n, np.int64)
        dt = self.dt / self.substeps
        for _ in range(self.substeps):
            state = self.states.read()
            command = drive.body_velocities(state[:, 0], v_left, v_right, spec.axle)  # 0 for parked rovers
            self.states.write_velocities(command + self._correction if self.touching.any() else command)
            self.space.step(dt)
            in_contact = self._contacts(alive_before)
            new_collisions += in_contact & ~self.touching  # a collision event is a contact onset
            self.touching = in_contact
            if in_contact.any():
                # pymunk moves the bodies with the velocities written before the step and only then
                # solves the contacts: carry the solver's correction of a touching rover's velocity
                # into the next step, so that rovers push and slide instead of overlapping.
                after = self.states.read()[:, 3:6]
                self._correction = np.where(in_contact[:, None], after - command, 0.0)
            else:
                self._correction[:] = 0.0
        self.steps += 1
        self.collisions += new_collisions
        self._read_state()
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
        self._proximity = self.rays.read(self.position, self.heading, self.alive)
        points = sensors.ground_points(self.position, self.heading).reshape(-1, 2)
        line = self.floor.query(points, self.position, self.route_name)
        self._ground = line.reflectance.reshape(self.n, sensors.N_GROUND)
        self._branch = line.branch
        self._progress_m = line.progress
        self._light = sensors.light_reading(self.position, self.floor.beacon, self.beacon)

    def _read_state(self) -> None:
        state = self.states.read()
        self.heading = state[:, 0]
        self.position = state[:, 1:3]

    def observe(self) -> np.ndarray:
        """(n, obs_size) float32: 3 ground, 8 (or 6) proximity, 1 light."""
        obs = np.empty((self.n, self.obs_size), np.float32)
        obs[:, : sensors.N_GROUND] = self._ground
        obs[:, sensors.N_GROUND : -1] = self._proximity[:, self.proximity_columns]
        obs[:, -1] = self._light
        return obs

    def route_names(self) -> list:
        return [ROUTE_NAMES[k] for k in self.route.tolist()]
