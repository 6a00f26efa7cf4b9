"""The phototaxis simulation: Khepera-like robots seek a light, indexed by integer.

:class:`PhototaxisSimulation` holds the layout, the per-robot arrays and the seed 001 Eq. 2
book-keeping. It does not import PettingZoo: controllers and tests drive it with an (n, 1)
array of deviation fractions or an (n, 2) array of wheel commands;
:mod:`robo_arena.envs.phototaxis.env` adapts it to the parallel API.

Motion is kinematic, with our own collision handling, not pymunk. Seed 001 2.3-2.4: "the
robotic-agent model does not consider actuators like motors and wheels: only the robot
deviation angle is considered in each simulation step", "neither dynamic models nor
non-linearities in actuator model (motors and wheels) were considered", and "a robot that
cannot avoid objects will soon became immobilized when its path is blocked" (2.6). So one
step is: turn (by the deviation angle, or along the arc of the two wheel speeds,
:func:`robo_arena.sim.drive.integrate_pose`), then move; a move that would make the round body
overlap a wall, an obstacle or another robot is not made (the robot keeps its new heading and
its old place) and the robot counts as *stuck* that step. Moves are at most 16 mm (0.08 m/s x
0.2 s), obstacles at least 3 cm, so nothing can be passed through. Robots move at once: a move
into the place another robot is leaving is allowed if that robot does leave (resolved by a
fixed-point loop of at most n rounds). This needs no contact forces and costs a few numpy
calls a step for all robots, where pymunk would add a space rebuild per reset and a solver
step per sub-step for no behaviour the seed describes.

The step, the sensors and the layout draws run in compiled kernels
(:mod:`robo_arena.envs.phototaxis.kernels`) or, with ``ROBO_ARENA_NUMBA=0`` or without numba,
in the numpy reference below; both give the same floats and draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.phototaxis import kernels, sensors
from robo_arena.envs.phototaxis.config import PhototaxisConfig
from robo_arena.envs.phototaxis.layout import Layout, check_layout_fits, draw_run
from robo_arena.sim import compiled, drive
from robo_arena.sim.robots import check_starts_apart

STEP = 0.2  # s, one control step: 16 mm at the Khepera's 0.08 m/s
MIN_PROGRESS = 0.25  # of a full-speed step: the least gain toward the light that Eq. 2 counts
STUCK_PENALTY = 0.01  # reward="progress": per step in which the robot was blocked
REACH_BONUS = 1.0  # reward="progress": when the robot reaches the light


@dataclass
class StepEvents:
    """What one step did, per robot (arrays of shape (n,))."""

    reward: np.ndarray
    reached: np.ndarray  # bool, reached the light during this step
    episode_over: bool  # every robot reached the light, or max_steps reached


class PhototaxisSimulation:
    """All robots of one run. Arrays are indexed by robot number 0..n-1."""

    def __init__(self, config: PhototaxisConfig, spec: drive.DiffDriveSpec = drive.KHEPERA):
        self.config = config
        self.spec = spec
        self.n = config.n_robots
        self.agent_names = [f"robot_{i}" for i in range(self.n)]
        self.action_dim = 1 if config.action_type == "angle" else 2
        self.speed = spec.max_wheel_speed  # m/s, the constant forward speed of action_type="angle"
        self.dt = STEP
        self._travel = self.speed * self.dt  # m, one step's move with action_type="angle"
        self._min_gain = MIN_PROGRESS * self._travel  # m, 4 mm
        self.obs_size = sensors.N_DISTANCE + sensors.N_LIGHT
        self.steps = 0
        self.layout: Layout | None = None
        check_layout_fits(config.arena_width, config.arena_height, config.n_obstacles, self.n, spec.radius)

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator, starts: np.ndarray | None = None,
              light: np.ndarray | None = None) -> None:
        """New run: obstacles, light and starts from ``rng``; ``starts`` (n, 3) rows ``x, y,
        heading`` and ``light`` (2,) override the drawn ones (the obstacles are drawn anyway)."""
        config, r = self.config, self.spec.radius
        layout, pose = draw_run(config.arena_width, config.arena_height, config.n_obstacles, self.n, r, rng,
                                light=light, draw_starts=starts is None, check_light=self._check_light)
        if starts is not None:
            pose = np.asarray(starts, np.float64)
        if starts is not None:
            self._check_starts(layout, pose)
        self.layout = layout
        self.position = pose[:, :2].copy()
        self.heading = wrap(pose[:, 2])
        self.steps = 0
        self.alive = np.ones(self.n, bool)  # in the run (a robot that reached the light leaves it)
        self.reached = np.zeros(self.n, bool)
        self.reach_step = np.zeros(self.n, np.int64)  # the step (1..T) in which it reached the light
        self.stuck = np.zeros(self.n, bool)  # blocked in the last step
        self.stuck_steps = np.zeros(self.n, np.int64)
        self.progress_steps = np.zeros(self.n, np.int64)  # Eq. 2's count: not stuck and >= 4 mm closer
        self.elapsed = np.zeros(self.n, np.int64)
        self.commands = np.zeros((self.n, self.action_dim))
        self.distance = self._light_distance()
        self.start_distance = np.maximum(self.distance, config.light_radius)  # m, for reward="progress"
        self._sense()

    def _check_light(self, layout: Layout) -> None:
        need = self.spec.radius + 0.01
        if layout.light.shape != (2,) or not np.isfinite(layout.light).all():
            raise ValueError(f"options['light'] must be a finite (x, y), got {layout.light.tolist()}")
        if layout.clearance(layout.light)[0] < need:
            raise ValueError(
                f"options['light'] puts the light at {layout.light.tolist()}, within {need} m of a wall or obstacle; "
                f"allowed: x in [{need}, {layout.width - need}], y in [{need}, {layout.height - need}], "
                f"clear of the obstacles (n_obstacles=0 for none)"
            )

    def _check_starts(self, layout: Layout, pose: np.ndarray) -> None:
        names, r = self.agent_names, self.spec.radius
        if pose.shape != (self.n, 3) or not np.isfinite(pose).all():
            raise ValueError(f"options['start'] must give a finite (x, y, heading) for each of {names}")
        for i in np.flatnonzero(layout.clearance(pose[:, :2]) < r):
            raise ValueError(
                f"options['start'] puts {names[i]} at {pose[i, :2].tolist()}, where its body ({r} m radius) "
                f"overlaps a wall or obstacle; allowed: x in [{r}, {layout.width - r}], y in [{r}, "
                f"{layout.height - r}], clear of the obstacles (n_obstacles=0 for none)"
            )
        check_starts_apart(pose, names, r)

    # ------------------------------------------------------------------- step
    def step(self, actions: np.ndarray) -> StepEvents:
        """Advance one step. ``actions`` (n, 1) deviation fractions or (n, 2) wheel commands in
        [-1, 1] (clipped); rows of robots that have left the run are ignored."""
        if compiled.enabled():
            return self._step_compiled(np.asarray(actions, dtype=np.float64))
        config, alive = self.config, self.alive
        self.commands = np.minimum(np.maximum(actions, -1.0), 1.0) * alive[:, None]
        if config.action_type == "angle":
            heading = self.heading + self.commands[:, 0] * config.max_deviation
            unit = np.empty((self.n, 2))
            np.cos(heading, out=unit[:, 0])
            np.sin(heading, out=unit[:, 1])
            target = self.position + unit * (self._travel * alive)[:, None]
        else:
            v_left, v_right = drive.wheel_speeds(self.commands, self.spec.max_wheel_speed)
            target, heading = drive.integrate_pose(self.position, self.heading, v_left, v_right,
                                                   self.spec.axle, self.dt)
        blocked = self._move(target)
        self.heading = wrap(heading)  # a robot out of the run has a zero command: heading unchanged
        self.steps += 1
        before = self.distance
        self.distance = self._light_distance()  # unchanged for robots out of the run
        counted = alive & ~blocked & (before - self.distance >= self._min_gain)
        reached = alive & (self.distance <= config.light_radius)
        self.stuck = blocked
        self.stuck_steps += blocked
        self.progress_steps += counted
        self.elapsed += alive
        if reached.any():
            self.reached |= reached
            self.reach_step[reached] = self.steps
            self.alive = alive & ~reached
        reward = self._reward(alive, counted, reached, blocked, before)
        self._sense()
        over = self.steps >= config.max_steps or not self.alive.any()
        return StepEvents(reward, reached, over)

    def _step_compiled(self, actions: np.ndarray) -> StepEvents:
        """:meth:`step` in :func:`kernels.step_kernel` (the numpy reference is the rest of :meth:`step`)."""
        config, spec, n, layout = self.config, self.spec, self.n, self.layout
        self.steps += 1
        commands, position, heading = np.empty((n, self.action_dim)), np.empty((n, 2)), np.empty(n)
        alive, distance, blocked, reward = np.empty(n, bool), np.empty(n), np.empty(n, bool), np.empty(n)
        reached, distance_obs, light_obs = np.empty(n, bool), np.empty((n, sensors.N_DISTANCE)), np.empty((n, sensors.N_LIGHT))
        lo, hi = layout.slabs()
        n_alive = kernels.step_kernel(
            actions, config.action_type == "angle", config.max_deviation, self._travel, spec.max_wheel_speed,
            spec.axle, self.dt, spec.radius, layout.solids(), lo, hi, layout.light, config.sensor_range,
            config.light_radius, self._min_gain, self.steps, config.max_steps, config.reward == "fitness",
            REACH_BONUS, STUCK_PENALTY, self.alive, self.position, self.heading, self.distance, self.start_distance,
            self.reached, self.reach_step, self.stuck_steps, self.progress_steps, self.elapsed, commands, alive,
            position, heading, distance, blocked, reward, reached, distance_obs, light_obs)
        self.commands, self.alive, self.position, self.heading, self.distance = commands, alive, position, heading, distance
        self.stuck, self.distance_obs, self._light_obs = blocked, distance_obs, light_obs
        return StepEvents(reward, reached, self.steps >= config.max_steps or n_alive == 0)

    def _move(self, target: np.ndarray) -> np.ndarray:
        """Make every move that keeps the bodies apart; return (n,) which robots were blocked."""
        r = self.spec.radius
        blocked = self.layout.overlaps(target, r)  # a robot that does not move is never blocked
        if self.n > 1:
            moving = self.alive & (target != self.position).any(axis=1)
            blocked &= moving
            others = self.alive[None, :] & ~np.eye(self.n, dtype=bool)
            for _ in range(self.n):  # blocking only grows, so this settles in at most n rounds
                final = np.where(blocked[:, None], self.position, target)
                hit = ((_pair_distances(target, final) < 2.0 * r) & others).any(axis=1)
                newly = moving & ~blocked & hit
                if not newly.any():
                    break
                blocked |= newly
        self.position = np.where(blocked[:, None], self.position, target) if blocked.any() else target
        return blocked

    def _reward(self, alive, counted, reached, blocked, before) -> np.ndarray:
        """reward="fitness": this step's share of Eq. 2 (see fitness()); "progress": the
        fraction of the start distance gained, REACH_BONUS on arrival, STUCK_PENALTY when blocked."""
        T = float(self.config.max_steps)
        if self.config.reward == "fitness":
            return (counted + reached * (T - self.steps)) / T
        gain = (before - self.distance) / self.start_distance  # 0 for robots out of the run
        return (gain + REACH_BONUS * reached - STUCK_PENALTY * blocked) * alive

    # --------------------------------------------------------------- queries
    def _light_distance(self) -> np.ndarray:
        offset = self.position - self.layout.light
        return np.hypot(offset[:, 0], offset[:, 1])

    def _sense(self) -> None:
        """Readings of the current state, cached for observe()."""
        c, r = self.config, self.spec.radius
        if compiled.enabled():
            lo, hi = self.layout.slabs()
            self.distance_obs, self._light_obs = np.empty((self.n, sensors.N_DISTANCE)), np.empty((self.n, sensors.N_LIGHT))
            kernels.distance_kernel(self.position, self.heading, self.alive, r, lo, hi, c.sensor_range, self.distance_obs)
            kernels.light_kernel(self.position, self.heading, self.layout.light, r, self._light_obs)
            return
        self.distance_obs = sensors.distance_readings(self.position, self.heading, self.alive, r,
                                                       self.layout, c.sensor_range)
        self._light_obs = sensors.light_readings(self.position, self.heading, self.layout.light, r)

    def observe(self) -> np.ndarray:
        """(n, 7) float32: 3 distance sensors (left, front, right), 4 light sensors (left to right)."""
        obs = np.empty((self.n, self.obs_size), np.float32)
        obs[:, : sensors.N_DISTANCE] = self.distance_obs
        obs[:, sensors.N_DISTANCE :] = self._light_obs
        return obs

    def fitness(self) -> np.ndarray:
        """(n,) seed 001 Eq. 2 so far, normalised by max_steps: the steps in which the robot was
        not stuck and came at least MIN_PROGRESS of a full step closer to the light, plus every
        step left after it reached the light."""
        T = self.config.max_steps
        if compiled.enabled():
            out = np.empty(self.n)
            kernels.fitness_kernel(self.reached, self.reach_step, self.progress_steps, T, out)
            return out
        after = np.where(self.reached, T - self.reach_step, 0)
        return (self.progress_steps + after) / float(T)


def _pair_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, m) distances between the rows of a (n, 2) and b (m, 2)."""
    d = a[:, None, :] - b[None, :, :]
    return np.hypot(d[..., 0], d[..., 1])


def wrap(angle):
    return (angle + np.pi) % (2.0 * np.pi) - np.pi
