"""PettingZoo parallel adapter of the phototaxis simulation."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from robo_arena.envs.phototaxis.config import PhototaxisConfig
from robo_arena.envs.phototaxis.rendering import PhototaxisRenderer
from robo_arena.envs.phototaxis.simulation import PhototaxisSimulation
from robo_arena.sim.box_actions import BoxActionFastPath, BoxBounds
from robo_arena.sim.parallel_env import SimulationEnv
from robo_arena.sim.time_limit import check_not_both
from robo_arena.sim.validation import check_reset_options, config_from_kwargs, parse_start_option

RESET_OPTIONS = ("start", "light")
INFO_KEYS = ("reached_light", "distance_to_light", "stuck_steps", "fitness", "elapsed_steps", "progress_steps",
             "stuck")


class PhototaxisEnv(BoxActionFastPath, SimulationEnv):
    """Khepera-like robots seek a light among random obstacles (seed 001).

    ## Description
    Seed 001 2.3-2.4: a walled rectangle (``arena_width`` x ``arena_height``, 1.0 x 0.8 m) with
    ``n_obstacles`` = 10 rectangular obstacles (sides 3-10 cm) placed at random every reset, a
    light at a random place and ``n_robots`` Khepera-sized robots (55 mm round bodies) at random
    free places, obstacles to each other. Each robot must reach the light: its centre within
    ``light_radius`` (5 cm) of it. The seed's robot has no wheels: "only the robot deviation
    angle is considered in each simulation step" at a constant speed (``action_type="angle"``);
    ``action_type="wheels"`` drives it as a differential-drive Khepera instead. Motion is
    kinematic: a move that would make a body overlap a wall, obstacle or robot is not made, and
    the robot is *stuck* that step ("a robot that cannot avoid objects will soon became
    immobilized when its path is blocked", 2.6); see
    :mod:`robo_arena.envs.phototaxis.simulation` for why not pymunk. A step is 0.2 s; a run is
    ``max_cycles`` = 200 steps (seed 001 3: "one simulation of 200 steps").

    ## Action Space
    * ``action_type="angle"`` (default): ``Box(-1, 1, (1,), float32)``, the deviation angle of
      this step as a fraction of ``max_deviation_deg`` (90 degrees, > 0 turns left). The robot
      turns by it, then moves 16 mm straight ahead (the constant speed 0.08 m/s, the Khepera's
      maximum wheel speed of SPEC 9 as predator_prey_v0 uses it, x 0.2 s). The seed gives no
      maximum; 90 degrees matches ``baselines.controllers.heading_deviation``'s default.
    * ``action_type="wheels"``: ``Box(-1, 1, (2,), float32)``, left and right wheel speeds as
      fractions of 0.08 m/s; the pose follows the wheels' arc (53 mm axle), so a robot turns
      at most 0.6 rad (35 degrees) a step.

    Finite out-of-range values are clipped; NaN, infinity or a wrong shape raise ``ValueError``
    naming the agent; an action for a robot that has left the run raises. Every live agent needs
    an action each step.

    ## Observation Space
    ``Box(0, 1, (7,), float32)``:

    | index | observation | min | max |
    |-------|-------------|-----|-----|
    | 0 | distance sensor, 45 deg left: ``1 - d / sensor_range`` for the nearest wall, obstacle or robot at ``d`` m from the rim, 0 beyond ``sensor_range`` (0.15 m) | 0 | 1 |
    | 1 | distance sensor, straight ahead (as 0) | 0 | 1 |
    | 2 | distance sensor, 45 deg right (as 0) | 0 | 1 |
    | 3 | light sensor on the rim at 68 deg, axis 90 deg (left): ``max(cos a, 0) / (1 + (d / 0.25 m)^2)`` | 0 | 1 |
    | 4 | light sensor at 13 deg, axis 10 deg (front left) | 0 | 1 |
    | 5 | light sensor at -13 deg, axis -10 deg (front right) | 0 | 1 |
    | 6 | light sensor at -68 deg, axis -90 deg (right) | 0 | 1 |

    ``a`` is the angle between a light sensor's axis and the light, ``d`` the sensor-light
    distance: "negatively correlated to the angle between the sensor and the source, and also to
    the distance" (seed 001 2.1). The light is not shaded by obstacles; straight behind the robot
    no sensor sees it. Positions and directions of the light sensors are four of the Khepera's
    ambient-light sensors (SPEC 9), the distance sensors are "separated 45 degrees one from
    another in the frontal half"; "within 15 length units" is read as 15 cm (one unit = 1 cm).
    See :mod:`robo_arena.envs.phototaxis.sensors`.

    ## Rewards
    ``reward="fitness"`` (default): seed 001 Eq. 2, "F(c) = F(c) + 1 if k1 and k2": a step
    counts when the robot was not stuck (k1, "the blocking of the robot near an obstacle") and
    came at least 4 mm (a quarter of a step) closer to the light (k2, the offset toward the
    goal; the floor keeps creeping or circling from scoring), "normalized between the possible
    successful actions during the controller life time": F / ``max_cycles``. The steps left after
    a robot reaches the light all count (so arriving sooner is never worse). Each step's reward
    is that step's share (1/T for a counted step, plus (T - t)/T in the step t that reaches the
    light), so the episode return is the normalised fitness in [0, 1].
    ``reward="progress"``: dense shaping for RL: (metres gained toward the light) / (start
    distance), + 1 on reaching the light, - 0.01 for every stuck step.

    ## Starting State
    Every reset draws, from the reset's generator: the obstacles (at least 6.6 cm, 1.2 robot
    diameters, apart and from the walls), the light (clear of walls and obstacles by a robot
    radius + 1 cm), then each robot's position (free, at least 0.3 m from the light) and
    heading (uniform). ``reset(options={"light": (x, y)})`` puts the light there and
    ``options={"start": {agent: (x, y, heading), ...}}`` (every agent; metres and radians, origin
    at the lower-left inner corner) places the robots; the obstacles are still drawn (use
    ``n_obstacles=0`` for none). ValueError if a body or the light would overlap a wall or
    obstacle, or two bodies each other.

    ## Episode End
    A robot *terminates* when it reaches the light (its centre within ``light_radius``); it then
    leaves the run (it is no longer an obstacle nor sensed). At ``max_cycles`` the others are
    *truncated*.

    ## Info
    ``info[agent]``: ``reached_light`` (bool), ``distance_to_light`` (m, centre to light),
    ``stuck_steps`` (steps in which its move was blocked), ``fitness`` (Eq. 2 so far, in [0, 1]),
    ``elapsed_steps`` (steps it has been in the run), ``progress_steps`` (Eq. 2's count so far,
    before the bonus for reaching) and ``stuck`` (bool, blocked in the last step).

    ## Arguments
    ``n_robots`` (1-4, default 1), ``action_type`` ("angle", "wheels"; "angle"),
    ``n_obstacles`` (0-20, 10), ``max_cycles`` (1-100000, 200; alias
    ``max_steps``, passing both is an error), ``reward`` ("fitness",
    "progress"), ``arena_width`` (0.5-5 m, 1.0), ``arena_height`` (0.5-5 m, 0.8),
    ``sensor_range`` (0.01-1 m, 0.15), ``max_deviation_deg`` (1-180, 90), ``light_radius``
    (0.01-0.2 m, 0.05), ``render_mode`` (None, "human", "rgb_array").

    >>> from robo_arena import phototaxis_v0
    >>> env = phototaxis_v0.parallel_env(n_robots=2)
    >>> observations, infos = env.reset(seed=0)
    >>> observations["robot_0"].shape
    (7,)
    >>> observations, rewards, terminations, truncations, infos = env.step(
    ...     {agent: np.array([0.0]) for agent in env.agents})
    >>> sorted(infos["robot_1"])
    ['distance_to_light', 'elapsed_steps', 'fitness', 'progress_steps', 'reached_light', 'stuck', 'stuck_steps']

    ## Version History
    * v0: initial version.
    """

    metadata = {"name": "phototaxis_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10,
                "is_parallelizable": True}

    _renderer_key = "layout"

    def __init__(self, **kwargs):
        super().__init__()
        check_not_both(kwargs, "max_steps", "phototaxis_v0")
        self.config = config = config_from_kwargs(PhototaxisConfig, kwargs, "phototaxis_v0")
        self.render_mode = config.render_mode
        self.sim = PhototaxisSimulation(config)
        self.possible_agents = list(self.sim.agent_names)
        self.agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._observation_space = spaces.Box(0.0, 1.0, (self.sim.obs_size,), dtype=np.float32)
        self._action_space = spaces.Box(-1.0, 1.0, (self.sim.action_dim,), dtype=np.float32)
        self._bounds = BoxBounds(self._action_space)
        self.state_space = spaces.Box(-np.inf, np.inf, (self.sim.n * 4 + 2,), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None):
        starts, light = self._parse_options(options)
        self._seed(seed)
        self.sim.reset(self.np_random, starts=starts, light=light)
        return self._start_episode()

    def _parse_options(self, options) -> tuple[np.ndarray | None, np.ndarray | None]:
        if options is None:
            return None, None
        check_reset_options(options, RESET_OPTIONS, "phototaxis_v0", cutoff=0.75)
        light = options.get("light")
        if light is not None:
            try:
                light = np.asarray(light, dtype=np.float64)
            except (TypeError, ValueError) as error:
                raise ValueError(f"options['light'] must be a finite (x, y), got {options['light']!r}") from error
            if light.shape != (2,) or not np.isfinite(light).all():
                raise ValueError(f"options['light'] must be a finite (x, y), got {options['light']!r}")
        start = options.get("start")
        if start is None:
            return None, light
        return parse_start_option(start, self.possible_agents), light

    def step(self, actions: dict):
        sim = self.sim
        stepping, rows, commands = self._step_commands(actions, sim.action_dim)
        events = sim.step(commands)
        observations = sim.observe()
        truncate_all = sim.steps >= self.config.max_cycles
        return self._step_results(stepping, rows, observations, events.reward.tolist(), sim.reached.tolist(),
                                  truncate_all, events.episode_over)

    def _infos(self, agents: list[str]) -> dict:
        sim = self.sim
        columns = zip(sim.reached.tolist(), sim.distance.tolist(), sim.stuck_steps.tolist(), sim.fitness().tolist(),
                      sim.elapsed.tolist(), sim.progress_steps.tolist(), sim.stuck.tolist())
        rows = [dict(zip(INFO_KEYS, values)) for values in columns]
        return {agent: rows[self.agent_index[agent]] for agent in agents}

    def _make_renderer(self) -> PhototaxisRenderer:
        return PhototaxisRenderer(self.sim.layout, self.render_mode, fps=self.metadata["render_fps"])

    def state(self) -> np.ndarray:
        """Global state: every robot's x, y, heading and in-run flag, then the light's x, y:
        (n * 4 + 2,) float32."""
        sim = self.sim
        robots = np.column_stack([sim.position, sim.heading, sim.alive]).ravel()
        return np.concatenate([robots, sim.layout.light]).astype(np.float32)
