"""PettingZoo parallel adapter of the rover simulation."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from robo_arena.sim.box_actions import BoxActionFastPath, BoxBounds
from robo_arena.envs.rover.config import RoverConfig
from robo_arena.envs.rover.rendering import RoverRenderer
from robo_arena.envs.rover.simulation import RoverSimulation
from robo_arena.sim.parallel_env import SimulationEnv
from robo_arena.sim.time_limit import check_not_both
from robo_arena.sim.validation import check_reset_options, config_from_kwargs, parse_start_option

RESET_OPTIONS = ("beacon", "start")
INFO_KEYS = ("route", "correct_route", "reached_goal", "collisions", "time_on_line", "elapsed_s",
             "beacon", "fitness", "progress")


class RoverEnv(BoxActionFastPath, SimulationEnv):
    """An e-puck rover follows a black line and picks its route by a beacon (seed 002).

    ## Description
    A walled floor of 1.4 m x 1.8 m with a black line 3 cm wide: a start segment, a junction,
    **route A** to the left and **route B** to the right, which meet again in a **reward
    zone** (a disc of 8 cm radius) at the top; route A is about 11 % shorter (1.20 m against
    1.36 m of line from the junction). A box stands on each route (``boxes="default"``; seed
    002's robot has to go round them and find the line again). A **beacon** near the start is lit
    or unlit: lit means route A is the correct one, unlit route B (seed 002 Figs. 1-2). The
    rovers (``rover_0`` ... , 1 to 4) are e-pucks (SPEC 9: 71 mm round bodies, 52 mm axle,
    20.5 mm wheels at up to 6.28 rad/s = 0.129 m/s) queued on the start segment, facing the
    junction; they are obstacles to each other. Success is reaching the zone by the correct
    route. The geometry is in :mod:`robo_arena.envs.rover.arena`, the sensors in
    :mod:`robo_arena.envs.rover.sensors`.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: left and right wheel speed as fractions of the e-puck's
    maximum (6.28 rad/s, 0.129 m/s at the rim), held for one control step of
    ``control_step`` = 64 ms (a ``TIME_STEP`` common in Webots e-puck controllers): at full
    speed a rover moves 8 mm a step, well under the 3 cm line, and an episode costs half the
    steps of 32 ms control (GA runs evaluate thousands of episodes). Physics runs in sub-steps
    of at most 32 ms (Webots' default ``basicTimeStep``), 4 mm of travel each. Finite
    out-of-range values are clipped; NaN, infinity or a wrong shape raise ``ValueError``
    naming the agent. Every live agent needs an action each step.

    ## Observation Space
    ``Box(0, 1, (12,), float32)`` with ``sensors="all8"`` (default), ``(10,)`` with
    ``sensors="front6"``, in seed 002's order (ground sensors first, then proximity, then
    light; its 10-input network takes exactly the ``front6`` layout):

    | index (all8) | index (front6) | observation | min | max |
    |---|---|---|---|---|
    | 0 | 0 | gs0, ground sensor 1 cm left of the axis, 3 cm ahead: 0 on the black line, 1 on the white floor | 0 | 1 |
    | 1 | 1 | gs1, ground sensor on the axis | 0 | 1 |
    | 2 | 2 | gs2, ground sensor 1 cm right | 0 | 1 |
    | 3-10 | - | ps0-ps7, proximity at -17, -46, -90, -151, +151, +90, +46, +17 deg (> 0 left), raw / 4095 | 0 | 1 |
    | - | 3-8 | ps0, ps1, ps2, ps5, ps6, ps7 (the six front ones) | 0 | 1 |
    | 11 | 9 | light sensor: ``1 / (1 + (d / 0.25 m)^2)`` of a lit beacon at distance d, 0 when unlit | 0 | 1 |

    Proximity sensors see walls, boxes and other rovers; the response (4095 at contact, 1466
    at 1 cm, 384 at 2 cm, 158 at 4 cm, 67 at 7 cm, 0 beyond) is SPEC 9's, linear in between.

    ## Rewards
    ``reward="fitness"`` (default): seed 002's fitness, given in the rover's last step (in the
    zone, or at the time limit), 0 before, so the return is the fitness:
    ``F = mean over the rover's steps of V (1 - sqrt(dv)) (1 - i) rho`` (Eq. 1-2) with
    ``V = (left + right) / 2`` in [-1, 1], ``dv = |left - right| / 2`` in [0, 1], ``i`` the
    largest of the six front proximity readings and ``rho = 1 - mean(gs0, gs1, gs2)``; then
    ``F x 1.25`` when the rover reached the zone by the correct route (the +25 % bonus), minus
    the distance penalty of Eq. 3: ``0.25 |F| x mean over objects of (closest approach /
    start distance)``, the objects being the zone's centre and every box's centre (three with
    the default boxes, as in the seed's ``n + 1 = 3``). ``reward="progress"`` (dense, for RL):
    each step the gain in the fraction of the correct route covered (the rover's centre
    projected on the correct route's line; frozen once it has taken the wrong branch), +1 on
    reaching the zone by the correct route, ``-collision_penalty`` (0.05) per collision event.

    ## Starting State
    The rovers queue on the start segment, ``rover_0`` in front (at y = 0.47 m, 13 cm before
    the junction), 13 cm apart (centre to centre), facing north (the junction), moved sideways
    by up to ``start_jitter`` (3 mm) and turned by up to ``heading_jitter_deg`` (5 deg). The
    beacon is lit with probability
    ``beacon_probability`` (0.5). Options: ``reset(options={"beacon": True | False})`` fixes
    the beacon; ``options={"start": {agent: (x, y, heading), ...}}`` (every agent, metres and
    radians, origin at the floor's lower-left corner) places the rovers exactly (ValueError if a
    body would overlap a wall, box or rover). The beacon draw and the jitter come only from
    ``reset(seed=...)``; the beacon's random number is drawn even when the option fixes it, so
    one seed gives the same start in both beacon states.

    ## Episode End
    A rover *terminates* when its centre enters the reward zone, by whichever route (its
    ``info`` tells whether the route was correct); it then stops, stops colliding and is no
    longer sensed. Collisions do not end the episode (seed 002 counts them in its fitness
    only through the proximity term); they are counted. After ``max_cycles`` control steps
    (default: 60 s of simulated time, 938 steps of 0.064 s, about 3 x the BBR's 19-21 s to the
    zone) every remaining rover is *truncated*.

    ## Info
    ``info[agent]``: ``route`` ("A", "B" or None: the branch the rover took at the junction,
    i.e. the first branch whose line it came within 6 cm of between 25 and 55 cm after the
    split, where the branches are at least 15 cm from the straight way up the middle; latched,
    so that crossing over to the other branch later does not change it), ``correct_route``
    (bool: ``route`` is the beacon's route), ``reached_goal`` (bool), ``collisions`` (int:
    contact onsets with walls, boxes or rovers), ``time_on_line`` (s with gs1 on the line),
    ``elapsed_s`` (s the rover has been running), and also ``beacon`` (bool: lit),
    ``fitness`` (the seed 002 fitness so far, as if the rover stopped now) and ``progress``
    (fraction of the correct route covered, as in ``reward="progress"``).

    ## Arguments
    ``n_rovers`` (1-4, default 1), ``sensors`` ("all8", "front6"), ``reward`` ("fitness",
    "progress"), ``max_cycles`` (control steps, 1-1000000; default from ``max_seconds``) or its
    alias ``max_seconds`` (1-3600 s of simulated time, 60; passing both is an error), ``boxes`` ("default": one box on each
    route's straight part, at (0.45, 1.1) and (1.0, 1.15); "none"; or a sequence of up to 8
    (x, y) box centres in metres), ``box_size`` (0.02-0.2 m, 0.08), ``control_step``
    (0.008-0.5 s, 0.064), ``start_jitter`` (0-0.01 m, 0.003), ``heading_jitter_deg`` (0-45,
    5), ``beacon_probability`` (0-1, 0.5), ``collision_penalty`` (0.05, reward="progress"),
    ``render_mode`` (None, "human", "rgb_array").

    >>> from robo_arena import rover_v0
    >>> env = rover_v0.parallel_env(sensors="front6")
    >>> observations, infos = env.reset(seed=0, options={"beacon": True})
    >>> observations["rover_0"].shape
    (10,)
    >>> observations, rewards, terminations, truncations, infos = env.step({"rover_0": np.array([1.0, 1.0])})
    >>> info = infos["rover_0"]
    >>> info["route"], info["beacon"]
    (None, True)

    ## Version History
    * v0: initial version.
    """

    metadata = {"name": "rover_v0", "render_modes": ["human", "rgb_array"], "render_fps": 15,
                "is_parallelizable": True}

    _renderer_key = "floor"

    def __init__(self, **kwargs):
        super().__init__()
        check_not_both(kwargs, "max_seconds", "rover_v0")
        self.config = config = config_from_kwargs(RoverConfig, kwargs, "rover_v0")
        self.render_mode = config.render_mode
        self.sim = RoverSimulation(config)
        self.possible_agents = list(self.sim.agent_names)
        self.agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._observation_space = spaces.Box(0.0, 1.0, (self.sim.obs_size,), dtype=np.float32)
        self._action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._bounds = BoxBounds(self._action_space)
        self.state_space = spaces.Box(-np.inf, np.inf, (self.sim.n * 4,), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None):
        beacon, starts = self._parse_options(options)
        self._seed(seed)
        self.sim.reset(self.np_random, beacon=beacon, starts=starts)
        return self._start_episode()

    def _parse_options(self, options) -> tuple[bool | None, np.ndarray | None]:
        if options is None:
            return None, None
        check_reset_options(options, RESET_OPTIONS, "rover_v0", cutoff=0.7)
        beacon = options.get("beacon")
        if beacon is not None and not isinstance(beacon, (bool, np.bool_)):
            raise ValueError(f"options['beacon']={beacon!r} is not allowed; use True (lit: route A), "
                             f"False (unlit: route B) or leave it out (random)")
        beacon = None if beacon is None else bool(beacon)
        start = options.get("start")
        if start is None:
            return beacon, None
        return beacon, parse_start_option(start, self.possible_agents)

    def step(self, actions: dict):
        stepping, rows, commands = self._step_commands(actions, 2)
        sim = self.sim
        events = sim.step(commands)
        observations = sim.observe()
        return self._step_results(stepping, rows, observations, events.reward.tolist(), events.reached.tolist(),
                                  events.truncated, events.truncated)

    def _infos(self, agents: list[str]) -> dict:
        sim = self.sim
        correct = (sim.route == sim.correct).tolist()
        rows = list(zip(sim.route_names(), correct, sim.reached.tolist(), sim.collisions.tolist(),
                        sim.time_on_line.tolist(), sim.elapsed.tolist(), sim.fitness().tolist(),
                        sim.progress().tolist()))
        infos = {}
        for agent in agents:
            route, ok, reached, collisions, on_line, elapsed, fitness, progress = rows[self.agent_index[agent]]
            infos[agent] = {"route": route, "correct_route": ok, "reached_goal": reached, "collisions": collisions,
                            "time_on_line": on_line, "elapsed_s": elapsed, "beacon": sim.beacon,
                            "fitness": fitness, "progress": progress}
        return infos

    def _make_renderer(self) -> RoverRenderer:
        return RoverRenderer(self.sim.floor, self.render_mode, fps=self.metadata["render_fps"])

    def state(self) -> np.ndarray:
        """Global state: every rover's x, y, heading and still-running flag, (n * 4,) float32."""
        sim = self.sim
        return np.column_stack([sim.position, sim.heading, sim.alive]).astype(np.float32).ravel()
