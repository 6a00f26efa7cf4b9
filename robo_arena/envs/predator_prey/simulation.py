"""The predator-prey simulation: Khepera-sized robots in a walled arena, indexed by integer.

Robots ``0 .. n_predators - 1`` are predators, the rest prey. :class:`PredatorPreySimulation`
owns the pymunk space (rebuilt on every reset, so that a seeded reset always starts from the
same solver state), the per-robot arrays and the capture / fitness book-keeping. It does not
import PettingZoo: controllers and tests can drive it with an (n, 2) array of wheel commands;
:mod:`robo_arena.envs.predator_prey.env` adapts it to the parallel API.

Physics: pymunk moves round bodies and resolves contacts; every physics sub-step the wheel
commands are turned into body velocities (:mod:`robo_arena.sim.drive`) and written back with one
batched call, so the wheels are ideal (no slip) and contacts only stop penetration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robo_arena.envs.predator_prey import kernels, sensors
from robo_arena.envs.predator_prey.arenas import Arena, check_random_arena_fits, make_arena, start_slots
from robo_arena.envs.predator_prey.config import PredatorPreyConfig
from robo_arena.sim import compiled, drive, robot_kernels
from robo_arena.sim.raycast import segment_table
from robo_arena.sim.robots import NO_COLLISION, build_robot_space, check_starts_apart

CYCLE = 0.1  # s, one motor cycle (the Khepera's and YAKS' usual 100 ms control period)
SUBSTEPS = 2  # physics steps per cycle: a robot moves at most 4 mm per physics step
WALL_RADIUS = 0.01  # m, half thickness of the walls (their inner faces are at 0 and L)
COLLISION_SLOP = 0.0005  # m of overlap pymunk tolerates (its default, 0.1, is for metre-sized bodies)


@dataclass
class StepEvents:
    """What one motor cycle did, per robot (arrays of shape (n,))."""

    reward: np.ndarray
    captured: np.ndarray  # bool, prey captured during this cycle
    episode_over: bool  # every prey captured, or max_cycles reached


class PredatorPreySimulation:
    """All robots of one epoch. Arrays are indexed by robot number 0..n-1."""

    def __init__(self, config: PredatorPreyConfig, spec: drive.DiffDriveSpec = drive.KHEPERA):
        self.config = config
        self.spec = spec
        self.n_predators, self.n_prey = config.n_predators, config.n_prey
        if config.arena == "random":
            check_random_arena_fits(config.arena_size, config.n_boxes, config.n_predators, config.n_prey,
                                    spec.radius, config.start_jitter)
        self.n = self.n_predators + self.n_prey
        self.is_predator = np.arange(self.n) < self.n_predators
        self._is_prey = ~self.is_predator
        self.agent_names = [f"predator_{i}" for i in range(self.n_predators)] + [
            f"prey_{i}" for i in range(self.n_prey)
        ]
        self.opponents = self.is_predator[:, None] != self.is_predator[None, :]  # (n, n)
        self.dt = CYCLE
        self.steps = 0
        self.arena: Arena | None = None
        self.obs_size = sensors.N_IR + sensors.N_PIXELS + (sensors.N_LIGHT if config.light_sensors else 0)

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator, swap_starts: bool = False, starts: np.ndarray | None = None) -> None:
        """New epoch. ``starts`` (n, 3) rows ``x, y, heading`` override the start slots."""
        config, n = self.config, self.n
        self.rng = rng
        if starts is None:
            pose = self._default_starts(rng, swap_starts)
        else:
            pose = np.asarray(starts, dtype=np.float64)
        self.arena = make_arena(config.arena, config.arena_size, config.n_boxes, self.spec.radius, pose[:, :2], rng)
        if starts is not None:
            self._check_starts(pose)
        self.seg_a, self.seg_b = self.arena.segments()
        self._walls = segment_table(self.seg_a, self.seg_b)  # the segments' ray table, built once per epoch
        self._build_space(pose)
        self.steps = 0
        self.alive = np.ones(n, bool)  # in the epoch (a captured prey leaves it)
        self._prey_left = self.n_prey  # prey still in the epoch
        self.captured = np.zeros(n, bool)
        self.captured_by = np.full(n, -1, np.int64)
        self.time_to_contact = np.full(n, config.max_cycles, np.int64)  # motor cycles
        self.captures = np.zeros(n, np.int64)
        self.collisions = np.zeros(n, np.int64)  # cycles with a contact that was not a capture
        self.commands = np.zeros((n, 2))
        self._correction = np.zeros((n, 3))  # contact correction of the body velocities
        self.avoidance = np.zeros(n)  # running Eq. 5 integral of each prey
        self._fitness = None  # fitness() until the next capture
        self._info_rows = None  # info_rows() until the next capture or collision
        self._read_state()
        self._sense()

    def _default_starts(self, rng: np.random.Generator, swap: bool) -> np.ndarray:
        config, size = self.config, self.config.arena_size
        side = (1, 0) if swap else (0, 1)
        xy = np.concatenate([start_slots(size, self.n_predators, side[0]), start_slots(size, self.n_prey, side[1])])
        facing = np.where(np.concatenate([np.full(self.n_predators, side[0]), np.full(self.n_prey, side[1])]) == 0,
                          0.0, math.pi)
        xy = xy + rng.uniform(-config.start_jitter, config.start_jitter, size=xy.shape)
        jitter = math.radians(config.heading_jitter_deg)
        heading = wrap(facing + rng.uniform(-jitter, jitter, size=self.n))
        return np.column_stack([xy, heading])

    def _check_starts(self, pose: np.ndarray) -> None:
        names, r = self.agent_names, self.spec.radius
        if pose.shape != (self.n, 3) or not np.isfinite(pose).all():
            raise ValueError(f"options['start'] must give a finite (x, y, heading) for each of {names}")
        clearance = self.arena.clearance(pose[:, :2])
        for i in np.flatnonzero(clearance < r):
            raise ValueError(
                f"options['start'] puts {names[i]} at {pose[i, :2].tolist()}, where its body ({r} m radius) "
                f"overlaps a wall or box; allowed: x and y in [{r}, {self.arena.size - r}] clear of the boxes"
            )
        check_starts_apart(pose, names, r)

    def _build_space(self, pose: np.ndarray) -> None:
        size = self.arena.size
        world = build_robot_space(size, size, self.arena.box_corners(), pose, self.spec, WALL_RADIUS, COLLISION_SLOP)
        self.space, self.bodies, self.shapes = world.space, world.bodies, world.shapes
        self.body_index, self.contacts, self.states = world.body_index, world.contacts, world.states

    # ------------------------------------------------------------------- step
    def step(self, commands: np.ndarray) -> StepEvents:
        """Advance one motor cycle. ``commands`` (n, 2): left, right wheel in [-1, 1].

        Rows of robots that have left the epoch are ignored.
        """
        config, spec = self.config, self.spec
        alive_before = self.alive.copy()
        distance_before = self._nearest_opponent_distance(alive_before) if config.reward == "shaped" else None
        fast = compiled.enabled()
        if fast:
            self.commands = np.empty((self.n, 2))
            v_left, v_right = np.empty(self.n), np.empty(self.n)
            robot_kernels.wheel_commands(np.asarray(commands, dtype=np.float64), self.alive, spec.max_wheel_speed,
                                         self.commands, v_left, v_right)
        else:
            self.commands = np.where(self.alive[:, None], np.clip(commands, -1.0, 1.0), 0.0)
            v_left, v_right = drive.wheel_speeds(self.commands, spec.max_wheel_speed)
        captured_now = np.zeros(self.n, bool)
        any_capture = contacts = False
        touched = np.zeros(self.n, bool)
        dt = self.dt / SUBSTEPS
        state = self._state  # the bodies as the last read left them (nothing moves them in between)
        command, velocity = np.empty((self.n, 3)), np.empty((self.n, 3))
        for _ in range(SUBSTEPS):
            if fast:  # drive.commanded_velocities' kernel, into this step's buffers
                robot_kernels.diff_drive_velocities(state[:, 0], v_left, v_right, spec.axle, self.alive,
                                                    self._correction, command, velocity)
            else:
                command, velocity = drive.commanded_velocities(state[:, 0], v_left, v_right, spec.axle, self.alive,
                                                               self._correction)
            self.states.write_velocities(velocity)
            self.space.step(dt)
            state = self.states.read()
            if not self.contacts.contacts:
                self._correction.fill(0.0)
                continue
            contacts = True
            in_contact = np.zeros(self.n, bool)
            any_capture |= self._handle_contacts(touched, in_contact, state, captured_now)
            # pymunk moves the bodies with the velocities written before the step and only
            # then solves the contacts: carry the solver's correction of a touching robot's
            # velocity into the next step, so that robots push and slide instead of overlapping.
            # (A prey captured in this step has left the epoch: its row is not kept, so the
            # velocities read before the capture stopped it serve.)
            keep = in_contact & self.alive
            self._correction = np.where(keep[:, None], state[:, 3:6] - command, 0.0)
        self.steps += 1
        self._set_state(state)
        if contacts:
            self.collisions += touched
            self._info_rows = None
        self._sense()
        over = self._prey_left == 0 or self.steps >= config.max_cycles
        reward = self._reward(alive_before, captured_now if any_capture else None, over, distance_before)
        return StepEvents(reward, captured_now, over)

    def _handle_contacts(self, touched: np.ndarray, in_contact: np.ndarray, state: np.ndarray,
                         captured: np.ndarray) -> bool:
        """Sort the contacts of the last physics step (``state``: the bodies after it) into
        captures (marked in ``captured``; True if there was one) and collisions."""
        any_capture = False
        for contact in self.contacts.drain():
            i, j = self.body_index.get(contact.body_a), self.body_index.get(contact.body_b)
            if i is None or j is None:  # a robot against a wall or box
                k = i if j is None else j
                if k is not None and self.alive[k]:
                    touched[k] = in_contact[k] = True
                continue
            if not (self.alive[i] and self.alive[j]):
                continue
            in_contact[i] = in_contact[j] = True
            if self.is_predator[i] == self.is_predator[j]:
                touched[i] = touched[j] = True
                continue
            predator, prey = (i, j) if self.is_predator[i] else (j, i)
            offset = state[prey, 1:3] - state[predator, 1:3]
            bearing = wrap(math.atan2(offset[1], offset[0]) - state[predator, 0])
            pixel = int(sensors.rod_pixel_index(np.array(bearing), self.config.rod_fov))
            if pixel in sensors.CENTRE_PIXELS:
                self._capture(predator, prey)
                captured[prey] = any_capture = True
            else:
                touched[i] = touched[j] = True
        return any_capture

    def _capture(self, predator: int, prey: int) -> None:
        self.alive[prey] = False
        self._prey_left -= 1
        self.captured[prey] = True
        self.captured_by[prey] = predator
        self.time_to_contact[prey] = self.steps + 1  # the cycle now being simulated
        if self.captures[predator] == 0:
            self.time_to_contact[predator] = self.steps + 1
        self.captures[predator] += 1
        self._fitness = self._info_rows = None
        self.shapes[prey].filter = NO_COLLISION  # parked: no longer collides or is sensed
        self.bodies[prey].velocity = (0.0, 0.0)
        self.bodies[prey].angular_velocity = 0.0

    def _reward(self, alive_before, captured_now, over, distance_before) -> np.ndarray:
        """Seed 004 Eq. 4 at the end (of the epoch for predators, of its life for a prey),
        plus Eq. 5 for the prey (``avoidance``) or a distance term (``shaped``).
        ``captured_now`` is None when no prey was captured in the cycle."""
        config, T = self.config, float(self.config.max_cycles)
        reward = np.zeros(self.n)
        if captured_now is None and not over and config.reward == "fitness":
            return reward
        prey = self._is_prey
        if over or captured_now is not None:
            prey_fitness = self.time_to_contact[prey] / T  # Tc / T (T if never caught)
            ends = alive_before & prey & over
            if captured_now is not None:
                ends |= captured_now
            reward[ends] = self.time_to_contact[ends] / T
            if over:
                reward[self.is_predator] = float(np.mean(1.0 - prey_fitness))
        if config.reward == "avoidance":
            v = drive.normalised_wheel_speeds(self.commands)
            free = self._ir.max(axis=1) < sensors.IR_COLLISION
            term = free * (v[:, 0] + v[:, 1] - 1.0) * np.sqrt(1.0 - np.abs(v[:, 0] - v[:, 1])) / T
            term = np.where(alive_before & prey, term, 0.0)
            self.avoidance += term
            reward += term
        elif config.reward == "shaped":
            after = self._nearest_opponent_distance(alive_before)
            gain = distance_before - after  # > 0: came closer
            reward += config.shaping_scale * np.where(self.is_predator, gain, -gain) * alive_before
        return reward

    def _nearest_opponent_distance(self, present: np.ndarray) -> np.ndarray:
        """(n,) metres to the nearest opponent among ``present`` (0 if there is none)."""
        if compiled.enabled():
            gap = np.empty(self.n)
            kernels.nearest_opponent_kernel(self._state, self.opponents, present, gap)
            return gap
        gap = np.hypot(*(self.position[:, None, :] - self.position[None, :, :]).transpose(2, 0, 1))
        gap = np.where(self.opponents & present[None, :], gap, np.inf).min(axis=1)
        return np.where(np.isfinite(gap), gap, 0.0)

    def _sense(self) -> None:
        """The observations of the current state (IR, rod camera, light), cached for observe(),
        and the IR readings for Eq. 5."""
        lamps = self.opponents & self.alive[None, :] if self.config.light_sensors else None
        obs = np.empty((self.n, self.obs_size), np.float32)
        if compiled.enabled():
            self._ir = sensors.compiled_observation(self._state, self.alive, self.opponents, self.spec.radius,
                                                    self._walls, self.config.rod_fov, obs)
            if lamps is not None:
                obs[:, sensors.N_IR + sensors.N_PIXELS :] = sensors.lamp_light(
                    self.position, self.heading, lamps, self.spec.radius, self.seg_a, self.seg_b, self._walls)
        else:
            self._ir, light = sensors.sense(self.position, self.heading, self.alive, lamps, self.spec.radius,
                                            self.seg_a, self.seg_b, self._walls)
            obs[:, : sensors.N_IR] = self._ir
            obs[:, sensors.N_IR : sensors.N_IR + sensors.N_PIXELS] = self.rod_images()
            if light is not None:
                obs[:, sensors.N_IR + sensors.N_PIXELS :] = light
        self._obs = obs

    def _read_state(self) -> None:
        self._set_state(self.states.read())

    def _set_state(self, state: np.ndarray) -> None:
        """Keep a read of the bodies: rows ``heading, x, y, vx, vy, omega``."""
        self._state = state
        self.heading = state[:, 0]
        self.position = state[:, 1:3]

    # --------------------------------------------------------------- queries
    @property
    def all_caught(self) -> bool:
        """Whether every prey has been captured."""
        return self._prey_left == 0

    def rod_images(self) -> np.ndarray:
        """(n, 10) rod camera images of every robot."""
        if compiled.enabled():
            fov = self.config.rod_fov
            image = np.empty((self.n, sensors.N_PIXELS))
            kernels.rod_kernel(self._state, self.opponents, self.alive, 0.5 * fov, fov / sensors.N_PIXELS, image)
            return image
        bearing = sensors.bearings(self.position, self.heading)
        return sensors.rod_camera(bearing, self.opponents & self.alive[None, :], self.config.rod_fov)

    def observe(self) -> np.ndarray:
        """(n, obs_size) float32: 8 IR, 10 rod pixels, then (light_sensors=True) 8 ambient light."""
        return self._obs.copy()

    def info_rows(self) -> list[tuple]:
        """Per robot, as Python values: whether it was captured or caught a prey, its
        time_to_contact, collisions, captures and :meth:`fitness` (kept until they change)."""
        if self._info_rows is None:
            self._info_rows = list(zip(
                (self.captured | (self.captures > 0)).tolist(),
                self.time_to_contact.tolist(),
                self.collisions.tolist(),
                self.captures.tolist(),
                self.fitness().tolist(),
            ))
        return self._info_rows

    def fitness(self) -> np.ndarray:
        """(n,) seed 004 Eq. 4 fitness so far: prey Tc/T, predators the mean of 1 - Tc/T over prey."""
        if self._fitness is None:
            T = float(self.config.max_cycles)
            prey_fitness = self.time_to_contact[self._is_prey] / T
            self._fitness = np.where(self.is_predator, float(np.mean(1.0 - prey_fitness)), self.time_to_contact / T)
        return self._fitness.copy()


def wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
