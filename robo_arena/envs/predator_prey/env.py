"""PettingZoo parallel adapter of the predator-prey simulation."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from robo_arena.envs.predator_prey.config import PredatorPreyConfig
from robo_arena.envs.predator_prey.rendering import PredatorPreyRenderer
from robo_arena.envs.predator_prey.simulation import PredatorPreySimulation
from robo_arena.sim.box_actions import BoxActionFastPath, BoxBounds
from robo_arena.sim.parallel_env import SimulationEnv
from robo_arena.sim.validation import check_reset_options, config_from_kwargs, parse_start_option

RESET_OPTIONS = ("swap_starts", "start")


class PredatorPreyEnv(BoxActionFastPath, SimulationEnv):
    """Predators hunt prey in a walled arena with obstacles (seed 004).

    ## Description
    Khepera-sized robots (55 mm round bodies, differential drive, 53 mm axle) in a walled square
    of side ``arena_size`` (0.6 m): ``arena="empty"`` (seed 004 Fig. 1A), ``"obstacles"``
    (Fig. 1B: two squares of 0.12 m on the centre line, a chamber between them) or ``"random"``
    (``n_boxes`` squares drawn from the reset seed). Predators (``predator_0`` ...) try to touch a
    prey (``prey_0`` ...) *with their central front*: seed 004 4.2, "contact is made if the
    predator robot touches the prey with the central front part (prey must be in the 4th or 5th
    pixel of the predator's rod sensor)". Any other touch (side-on, back-first, prey-first) is
    only a collision. An epoch is ``max_cycles`` = 200 motor cycles of 100 ms ("4 epochs of 200
    simulated motor cycles"); a harness plays 4 epochs with switched starts through
    ``reset(options={"swap_starts": True})``. The obstacles make hiding behind a box, lurking at
    a corner, wall following and rotating on the spot possible; the rod camera sees over the
    boxes, the IR sensors and (optional) light sensors do not.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: left and right wheel speed, as fractions of the maximum rim
    speed 0.08 m/s (10 Khepera speed units of 8 mm/s each; the Khepera could go faster, the
    evolutionary set-ups it was used in run it in this range). So a robot drives at most 8 mm
    per cycle and turns on the spot at up to 3 rad/s. Finite out-of-range values are clipped;
    NaN, infinity or a wrong shape raise ``ValueError`` naming the agent. Every live agent
    needs an action each step.

    ## Observation Space
    ``Box(0, 1, (18,), float32)``, or ``(26,)`` with ``light_sensors=True``:

    | index | observation | min | max |
    |-------|-------------|-----|-----|
    | 0-7 | IR proximity sensors, Khepera layout: axes at 90, 45, 10, -10, -45, -90, -170, 170 deg (> 0 left), 1023 at contact to 0 at 5 cm, / 1023 | 0 | 1 |
    | 8-17 | rod camera, 10 pixels over 36 deg (``rod_fov_deg``), pixel 8 (camera pixel 0) at the left edge: 1 where an opponent's rod is seen, over obstacles, bearing only | 0 | 1 |
    | 18-25 | ambient light sensors at the IR positions: the lamps carried by the opponents, falling with distance, blocked by walls and boxes (``light_sensors=True``) | 0 | 1 |

    IR sensors see walls, boxes and other robots (each is three rays, its axis and +-15 deg).
    Sensor facts from SPEC 9 (Khepera I); the response curve between contact and 5 cm, the
    rod camera's field of view (that of the K213 vision turret) and the light model are ours;
    see :mod:`robo_arena.envs.predator_prey.sensors`. Predators see prey rods and lamps, prey
    see predators'; a captured prey is no longer seen.

    ## Rewards
    ``reward="fitness"`` (default): seed 004 Eq. 4, given when it is known: a prey gets
    ``Tc / T`` in the step it is captured (or 1 at the time limit); every predator gets
    ``1 - Tc / T`` in the epoch's last step, averaged over the prey with several prey
    (Tc = T for a prey not caught). Tc is the cycle (1..T) in which the contact happened, T =
    ``max_cycles``; all other steps give 0, so the return is the seed's fitness.
    ``reward="avoidance"`` adds to the prey, each cycle until it is caught, its share of
    seed 004 Eq. 5: ``I (v1 + v2 - 1) sqrt(1 - |v1 - v2|) / T`` with the wheel commands mapped to
    [0, 1] and ``I = 1`` when max(IR) < 1000/1023 after the cycle (the prey's return is then
    Eq. 4 + Eq. 5). ``reward="shaped"`` adds a dense, potential-based term for RL:
    ``shaping_scale`` x (metres by which the nearest opponent came closer) for predators, the
    opposite for prey.

    ## Starting State
    Fig. 1: predators in a column at x = 0.15 L, prey at x = 0.85 L (team mates 0.2 L apart
    around mid-height), moved by up to ``start_jitter`` (1 cm) and headings drawn uniformly
    within ``heading_jitter_deg`` (180: any heading) of facing the other side. Options:
    ``reset(options={"swap_starts": True})`` swaps the two sides; ``options={"start":
    {agent: (x, y, heading), ...}}`` (every agent, metres and radians, origin at the lower-left
    inner corner) places the robots exactly (ValueError if a body would overlap a wall, box or
    robot). Randomness (jitter, random boxes) comes only from ``reset(seed=...)``.

    ## Episode End
    A prey *terminates* when it is captured (it stops, stops colliding and is no longer
    sensed); when every prey is captured the predators terminate too. At ``max_cycles`` all
    remaining agents are *truncated*.

    ## Info
    ``info[agent]``: ``captured`` (prey: it was caught; predator: it caught one), ``time_to_contact``
    (motor cycles to that capture, ``max_cycles`` if none), ``collisions`` (cycles in which the
    robot touched a wall, box or robot other than by a capture), ``captures`` (prey caught by
    this robot), ``fitness`` (Eq. 4 so far).

    ## Arguments
    ``n_predators`` (1-4, default 1), ``n_prey`` (1-4, default 1), ``arena`` ("empty",
    "obstacles", "random"; default "obstacles"), ``arena_size`` (0.4-2 m, 0.6), ``n_boxes``
    (0-12, 4, for "random"), ``light_sensors`` (False), ``rod_fov_deg`` (10-180, 36),
    ``max_cycles`` (200), ``reward`` ("fitness", "avoidance", "shaped"), ``shaping_scale`` (1),
    ``start_jitter`` (0-0.05 m, 0.01), ``heading_jitter_deg`` (0-180, 180), ``render_mode``
    (None, "human", "rgb_array").

    >>> from robo_arena import predator_prey_v0
    >>> env = predator_prey_v0.parallel_env(arena="obstacles")
    >>> observations, infos = env.reset(seed=0)
    >>> observations["predator_0"].shape
    (18,)
    >>> actions = {agent: np.array([1.0, 1.0]) for agent in env.agents}
    >>> observations, rewards, terminations, truncations, infos = env.step(actions)
    >>> sorted(infos["prey_0"])
    ['captured', 'captures', 'collisions', 'fitness', 'time_to_contact']

    ## Version History
    * v0: initial version.
    """

    metadata = {"name": "predator_prey_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10,
                "is_parallelizable": True}

    _renderer_key = "arena"

    def __init__(self, **kwargs):
        super().__init__()
        self.config = config = config_from_kwargs(PredatorPreyConfig, kwargs, "predator_prey_v0")
        self.render_mode = config.render_mode
        self.sim = PredatorPreySimulation(config)
        self.possible_agents = list(self.sim.agent_names)
        self.agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._observation_space = spaces.Box(0.0, 1.0, (self.sim.obs_size,), dtype=np.float32)
        self._action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._bounds = BoxBounds(self._action_space)
        self.state_space = spaces.Box(-np.inf, np.inf, (self.sim.n * 4,), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None):
        swap, starts = self._parse_options(options)
        self._seed(seed)
        self.sim.reset(self.np_random, swap_starts=swap, starts=starts)
        return self._start_episode()

    def _parse_options(self, options) -> tuple[bool, np.ndarray | None]:
        if options is None:
            return False, None
        check_reset_options(options, RESET_OPTIONS, "predator_prey_v0", cutoff=0.8)
        swap = options.get("swap_starts", False)
        if not isinstance(swap, (bool, np.bool_)):
            raise TypeError(f"options['swap_starts'] must be True or False, got {swap!r}")
        start = options.get("start")
        if start is None:
            return bool(swap), None
        return bool(swap), parse_start_option(start, self.possible_agents)

    def step(self, actions: dict):
        stepping, rows, commands = self._step_commands(actions, 2)
        sim = self.sim
        events = sim.step(commands)
        observations = sim.observe()
        ended = (sim.captured | sim.is_predator).tolist() if sim.all_caught else sim.captured.tolist()
        truncate_all = sim.steps >= self.config.max_cycles
        return self._step_results(stepping, rows, observations, events.reward.tolist(), ended,
                                  truncate_all, events.episode_over)

    def _infos(self, agents: list[str]) -> dict:
        rows = self.sim.info_rows()
        infos = {}
        for agent in agents:
            captured, tc, collisions, captures, fitness = rows[self.agent_index[agent]]
            infos[agent] = {"captured": captured, "time_to_contact": tc, "collisions": collisions,
                            "captures": captures, "fitness": fitness}
        return infos

    def _make_renderer(self) -> PredatorPreyRenderer:
        return PredatorPreyRenderer(self.sim.arena, self.render_mode, fps=self.metadata["render_fps"])

    def state(self) -> np.ndarray:
        """Global state: every robot's x, y, heading and in-epoch flag, (n * 4,) float32."""
        sim = self.sim
        return np.column_stack([sim.position, sim.heading, sim.alive]).astype(np.float32).ravel()
