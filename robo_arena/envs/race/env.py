"""PettingZoo parallel adapter of the race simulation."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from robo_arena.envs.race import kernels, sensors
from robo_arena.envs.race.actions import threshold_indices, threshold_space
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.rendering import RaceRenderer
from robo_arena.envs.race.simulation import RaceSimulation
from robo_arena.sim import compiled
from robo_arena.sim.parallel_env import SimulationEnv
from robo_arena.sim.time_limit import check_not_both
from robo_arena.sim.validation import check_action_batch, check_reset_options, config_from_kwargs

# Discrete actions (seed 003): steer {none, right, left} x throttle {none, accelerate, decelerate}.
DISCRETE_STEER = np.array([0.0, -1.0, 1.0])
DISCRETE_THROTTLE = np.array([0.0, 1.0, 0.0])
DISCRETE_BRAKE = np.array([0.0, 0.0, 1.0])


class RaceEnv(SimulationEnv):
    """Multi-car race on a walled track (seeds 000 and 003).

    ## Description
    Up to 16 cars race on a closed track bounded by walls: ``"circuit"`` (a 400 m circuit
    with a U-shaped hairpin, seed 003's training ground), ``"oval"`` (a 1.9 km speedway, seed
    000's A-Speedway) or ``"random"`` (a closed track generated from the reset seed; pass a
    :class:`~robo_arena.envs.race.tracks.Track` for your own). Cars are 4.5 m x 1.9 m pymunk
    bodies driven by a single-track model with gears 1-6, brakes, aerodynamic drag and
    finite tyre grip: a car that enters a curve too fast slides out. Control runs at
    ``control_hz`` (20 Hz); physics is sub-stepped at 40 Hz or faster, so that no car moves
    more than 1 m per sub-step, less than half its width plus the wall's half thickness
    (tunnelling through a wall is impossible at any speed the car can reach, 80 m/s in 6th
    gear).

    ``dynamics="kinematic"`` replaces the single-track model by seed 003's motion controller
    (sections 1.2, 3.2.2): no mass, no grip; each step the heading changes by ``turn`` x
    ``turn_step_deg`` (5 deg) and the speed by ``accel`` x ``speed_step`` (0.5 m/s), clipped to
    [0, ``max_speed``] (15 m/s), and the car moves along its new heading at its new speed for
    the step (1 / ``control_hz`` s). The body is still a pymunk body sub-stepped at most 1 m at a
    time, so walls stop it and it cannot pass through one at any speed allowed.
    ``track="kth_circuit"`` is a reconstruction of seed 003's small walled circuit with its
    U-curve (322 m, 10 m wide; dimensions ours, see docs/envs/race.md).

    ## Action Space
    ``action_type="continuous"``: ``Box(-1, 1, (3,))`` steer (> 0 left; full lock 0.785 rad),
    then ``Box(0, 1)`` accelerator and brake; so low = [-1, 0, 0], high = [1, 1, 1]. With
    ``gearbox="manual"`` a 4th entry, the gear in [-1, 6] (rounded; -1 reverse, 0 neutral).
    The clutch of seed 000 is left out (the paper fixed it to 0).
    ``action_type="discrete"``: ``MultiDiscrete([3, 3])``: steer {0 none, 1 right, 2 left} x
    throttle {0 none, 1 accelerate, 2 decelerate (full brake)} (seed 003's RL set).
    ``action_type="thresholds"``: ``Box(0, 1, (2,))``: seed 003's GA outputs, rotation then
    acceleration, each read as 0 none (<= 0.2), 1 right / accelerate (<= 0.6), 2 left /
    decelerate (above), then applied as the discrete heads.
    With ``dynamics="kinematic"`` the steer is the ``turn`` (right = -1) and throttle minus brake
    the ``accel``; the discrete and threshold sets give exactly one increment or none.
    (With the kinematic car the torcs gear entry reads 1 throughout.)
    Finite out-of-range values are clipped to the space, discrete ones rounded to the nearest
    integer first (1.6 is 2); NaN, infinity, a wrong shape or values that are not real numbers
    (bool, complex, string) raise ``ValueError`` naming the agent; the batched race
    (``RaceVecEnv``) checks its actions with the same function. Every live agent needs an action each step.

    ## Observation Space
    ``sensors="torcs"`` (default): ``Box(float32, (60,))``, seed 000 Table 2:

    | index | observation | min | max |
    |-------|-------------|-----|-----|
    | 0 | angle between the car and the track axis / pi (> 0: the track turns left of the car) | -1 | 1 |
    | 1 | track position: 0 axis, +1 left wall, -1 right wall | -1 | 1 |
    | 2-20 | 19 track rangefinders, +90 deg (left) to -90 deg (right) every 10 deg, / 200 m | 0 | 1 |
    | 21 | speed along the car axis / 100 m/s | -1 | 1 |
    | 22 | speed across the car axis (left positive) / 100 m/s | -1 | 1 |
    | 23 | gear / 6 | -1/6 | 1 |
    | 24-59 | 36 opponent sectors of 10 deg, clockwise from +180 deg, distance to the nearest car / 200 m | 0 | 1 |

    ``sensors="lasers7"`` (seed 003): ``Box(float32, (8,))``: 7 wall distances from +90 to -90
    deg every 30 deg / 50 m, then the forward speed / 100 m/s.
    ``sensors="lasers7_raw"`` (seed 003, sections 3.2.3, 3.4.1): ``Box(0, laser_range, (7,))``:
    the same 7 lasers as raw distances in metres (one of the paper's units = 1 m), up to
    ``laser_range`` (default 8 m, the paper's 8.0), nothing else. ``laser_range`` also sets
    the range of ``lasers7`` (default 50 m). Lasers are cast from the car's centre.
    ``sensor_noise=f`` adds i.i.d. Gaussian noise of f x 10 % of the range to wall distances
    and f x 2 % to opponent distances (TORCS SCR levels at f = 1), clipped back into range.

    ## Rewards
    ``reward="progress"`` (default): metres gained along the centreline this step x
    ``progress_scale`` (0.1), minus ``crash_penalty`` (10) in the step a car is destroyed.
    ``reward="kth"`` (seed 003): +1 per step, or -5 r when the gap between the car's side and
    the nearer wall is at most ``kth_safe_distance`` (2.5 m), or -100 r in the step it is
    destroyed; r = ``kth_ratio`` (0.1).

    ## Starting State
    ``start="grid"``: a staggered two-column grid behind the start line, at rest.
    ``start="spread"``: evenly spaced around the track from a random phase, on the axis.

    ## Episode End
    A car's agent *terminates* when it is destroyed (``info["crashed"] = True``): with
    ``crash="destroy"`` (default, seed 003) on any wall contact, and on car-car contact when
    ``car_collisions=True``; with ``crash="damage"`` (seed 000) contacts add damage and the car
    is removed at ``max_damage`` (10000). ``damage_model="threshold"`` (default): 0.05 points
    per N s of a contact's impulse above 600 N s in one physics sub-step (a 10 m/s head-on wall
    hit is about 600; pressing on a wall through a curve mostly costs nothing);
    ``damage_model="impulse"``: 0.1 points per N s of every contact's impulse (TORCS's factor
    for car-car impulses), so riding a wall costs its force times its duration;
    ``damage_model="torcs"``: TORCS's rules (:mod:`robo_arena.envs.race.damage`), whole points
    from the speed of approach each physics sub-step: a wall corner ``int(10 * 0.5 * d**2)``,
    ``d = (v . n)**2 / max(1, |v|)``, a car-car hit 0.1 (x 1.5 at the nose) x its impulse, so
    pushing on a wall costs nothing and one hard hit hundreds. It also terminates, with ``info["finished"] = True``, after
    ``max_laps`` laps. All remaining agents are *truncated* after ``max_cycles`` steps.
    With ``stall_distance=d`` (metres; default None: off) a car that gains less than ``d`` m
    along the centreline in ``stall_seconds`` (5 s; checked every ``stall_seconds`` of the car's
    own clock) is *truncated* with ``info["stalled"] = True``: like the time limit, the stall
    rule cuts an episode whose state is not terminal (the car could still drive on), so a
    learner should bootstrap from it as from a time limit. The key ``stalled`` is in the
    infos only when the rule is on.
    A retired car leaves the race: it stops where it is and no longer collides or is sensed.

    Laps: progress is measured along the centreline; a lap counts only when the car crosses
    the start line forward having covered the whole lap, so reversing over the line never
    counts. Cars that start ahead of the line (``start="spread"``) first drive an out-lap to it.

    ## Info
    ``info[agent]``: ``lap``, ``lap_times`` (s), ``clean_laps`` (laps completed since the last
    contact), ``distance`` (m along the centreline since the start), ``damage``, ``crashed``,
    ``finished``, ``race_position`` (1 = leader by distance), ``race_distance`` (m along the
    centreline from the start line, negative on the grid behind it: how far round the race the
    car is; unlike ``distance`` it is the same for two cars that stop at one place whatever
    their grid slots, so it is the fair score of a grid start).

    ## Arguments
    ``n_cars`` (1-16, default 4), ``track`` ("circuit", "oval", "random", "kth_circuit", "a_speedway" or a Track),
    ``action_type`` ("continuous", "discrete"), ``gearbox`` ("automatic", "manual"),
    ``sensors`` ("torcs", "lasers7"), ``sensor_noise`` (0), ``crash`` ("destroy", "damage"),
    ``car_collisions`` (True), ``max_damage`` (10000), ``damage_model`` ("threshold", "impulse", "torcs"),
    ``max_laps`` (3), ``max_cycles`` (3000; alias
    ``max_steps``, passing both is an error),
    ``start`` ("grid", "spread"), ``reward`` ("progress", "kth"), ``control_hz`` (20),
    ``progress_scale``, ``crash_penalty``, ``kth_ratio``, ``kth_safe_distance``,
    ``stall_distance`` (None), ``stall_seconds`` (5),
    ``render_mode`` (None, "human", "rgb_array"), ``dynamics`` ("single_track", "kinematic"),
    ``turn_step_deg`` (5, in [0, 90]), ``speed_step`` (0.5 m/s, in [0, 100]), ``max_speed``
    (15 m/s, in (0, 100]), ``laser_range`` (None: the preset's own; in (0, 200] m, laser
    presets only). Agents are ``car_0`` ... ``car_{n-1}``.

    >>> from robo_arena import race_v0
    >>> env = race_v0.parallel_env(n_cars=2)
    >>> observations, infos = env.reset(seed=42)
    >>> observations["car_0"].shape
    (60,)
    >>> actions = {agent: np.array([0.0, 1.0, 0.0]) for agent in env.agents}
    >>> observations, rewards, terminations, truncations, infos = env.step(actions)
    >>> round(float(rewards["car_0"]), 3) > 0
    True

    ## Version History
    * v0: initial version.
    """

    metadata = {"name": "race_v0", "render_modes": ["human", "rgb_array"], "render_fps": 20, "is_parallelizable": True}

    def __init__(self, **kwargs):
        super().__init__()
        check_not_both(kwargs, "max_steps", "race_v0")
        self.config = config = config_from_kwargs(RaceConfig, kwargs, "race_v0")
        self.render_mode = config.render_mode
        self.metadata = dict(self.metadata, render_fps=config.control_hz)
        self.possible_agents = [f"car_{i}" for i in range(config.n_cars)]
        self.agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._all_rows = list(range(config.n_cars))
        self.sim = RaceSimulation(config)
        low, high = sensors.observation_bounds(config.sensors, config.laser_range)
        self._observation_space = spaces.Box(low, high, dtype=np.float32)
        if config.action_type == "discrete":
            self._action_space = spaces.MultiDiscrete([3, 3])
        elif config.action_type == "thresholds":
            self._action_space = threshold_space()
        elif config.gearbox == "manual":
            self._action_space = spaces.Box(
                np.array([-1, 0, 0, -1], np.float32), np.array([1, 1, 1, 6], np.float32), dtype=np.float32
            )
        else:
            self._action_space = spaces.Box(
                np.array([-1, 0, 0], np.float32), np.array([1, 1, 1], np.float32), dtype=np.float32
            )
        self.state_space = spaces.Box(-np.inf, np.inf, (config.n_cars * 6,), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None):
        if options is not None:  # race_v0 has no reset options; a non-dict is refused as elsewhere
            check_reset_options(options, (), "race_v0", cutoff=0.75)
        self._seed(seed)
        self.sim.reset(self.np_random)
        self.agents = list(self.possible_agents)
        observations = self.sim.observe()
        infos = self._infos(self.agents)
        obs = {agent: observations[self.agent_index[agent]] for agent in self.agents}
        if self.render_mode == "human":
            self.render()
        return obs, infos

    def step(self, actions: dict):
        self._check_can_step()
        stepping = self.agents
        batch = check_action_batch(actions, stepping, self.possible_agents, self._action_space)
        sim = self.sim
        everyone = len(stepping) == sim.n  # every car still racing: rows are 0 .. n-1, in agent order
        rows = self._all_rows if everyone else [self.agent_index[agent] for agent in stepping]
        controls = np.zeros((sim.n, 4))
        if self.config.action_type != "continuous":
            controls[rows] = self._controls(batch)
        elif everyone:
            controls[:, : batch.shape[1]] = batch
        else:
            controls[rows, : batch.shape[1]] = batch
        events = sim.step(controls)
        observations = sim.observe()
        truncate_all = sim.steps >= self.config.max_cycles
        ended = (sim.crashed | sim.finished).tolist()
        stalled = sim.stalled.tolist()
        if everyone:
            obs = dict(zip(stepping, observations))
            rewards = dict(zip(stepping, events.reward.tolist()))
            terminations = dict(zip(stepping, ended))
        else:
            reward = events.reward.tolist()
            obs = {agent: observations[i] for agent, i in zip(stepping, rows)}
            rewards = {agent: reward[i] for agent, i in zip(stepping, rows)}
            terminations = {agent: ended[i] for agent, i in zip(stepping, rows)}
        leaving = truncate_all or True in ended or True in stalled
        if leaving:
            truncations = {agent: (truncate_all or stalled[i]) and not ended[i] for agent, i in zip(stepping, rows)}
            self.agents = [agent for agent, i in zip(stepping, rows) if not (ended[i] or stalled[i] or truncate_all)]
        else:  # nobody ended, stalled or ran out of time
            truncations = dict.fromkeys(stepping, False)
            self.agents = list(stepping)
        infos = self._infos(stepping, rows)
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _controls(self, batch: np.ndarray) -> np.ndarray:
        return action_controls(self.config.action_type, batch)

    def _infos(self, agents: list[str], rows: list[int] | None = None) -> dict:
        if rows is None:
            rows = [self.agent_index[agent] for agent in agents]
        return dict(zip(agents, car_infos(self.sim, rows)))

    def _make_renderer(self) -> RaceRenderer:
        return RaceRenderer(self.sim.track, self.render_mode, fps=self.config.control_hz)

    @property
    def race_length(self) -> float:
        """Metres of a whole race: ``max_laps`` laps of the track (for ``track="random"``, of
        the track the last reset drew; ValueError before the first reset)."""
        return self.sim.race_length

    def state(self) -> np.ndarray:
        """Global state: every car's x, y, heading, vx, vy and alive flag, (n * 6,) float32."""
        sim = self.sim
        return np.column_stack([sim.position, sim.heading, sim.velocity, sim.alive]).astype(np.float32).ravel()


def action_controls(action_type: str, batch: np.ndarray) -> np.ndarray:
    """(k, action) validated actions -> (k, 4) steer, throttle, brake, gear."""
    controls = np.zeros((len(batch), 4))
    if action_type == "thresholds":  # seed 003's GA outputs -> the discrete heads' indices
        batch, action_type = threshold_indices(batch), "discrete"
    if action_type == "discrete":
        steer, throttle = batch[:, 0].astype(np.intp), batch[:, 1].astype(np.intp)
        controls[:, 0] = DISCRETE_STEER[steer]
        controls[:, 1] = DISCRETE_THROTTLE[throttle]
        controls[:, 2] = DISCRETE_BRAKE[throttle]
    else:
        controls[:, : batch.shape[1]] = batch
    return controls


def car_infos(sim: RaceSimulation, rows: list[int]) -> list[dict]:
    """The info dicts (see :class:`RaceEnv`'s docstring) of the cars in ``rows``."""
    index = np.asarray(rows, dtype=np.intp)
    if compiled.enabled():
        infos = _compiled_car_infos(sim, rows, index)
        if infos is not None:
            return infos
    columns = zip(
        rows,
        sim.lap[index].tolist(),
        sim.clean_laps[index].tolist(),
        sim.distance()[index].tolist(),
        sim.race_distance()[index].tolist(),
        sim.damage[index].tolist(),
        sim.crashed[index].tolist(),
        sim.finished[index].tolist(),
        sim.race_positions(index).tolist(),
    )
    infos = []
    stall_rule = sim.config.stall_distance is not None
    for i, lap, clean, distance, race_distance, damage, crashed, finished, position in columns:
        infos.append({
            "lap": lap,
            "lap_times": list(sim.lap_times[i]),
            "clean_laps": clean,
            "distance": distance,
            "race_distance": race_distance,
            "damage": damage,
            "crashed": crashed,
            "finished": finished,
            "race_position": position,
        })
        if stall_rule:
            infos[-1]["stalled"] = bool(sim.stalled[i])
    return infos


def _compiled_car_infos(sim: RaceSimulation, rows: list[int], index: np.ndarray) -> list[dict] | None:
    """:func:`car_infos` with the numbers gathered by one compiled call (the same values and
    types); None unless every row is a car index in [0, n) (numpy's indexing handles the rest)."""
    m = len(rows)
    ints, floats, flags = np.empty((m, 3), np.int64), np.empty((m, 3)), np.empty((m, 2), np.bool_)
    if not kernels.info_columns_kernel(index, sim.lap, sim.clean_laps, sim.net_distance, sim.start_distance,
                                       sim.damage, sim.crashed, sim.finished, sim.cars_per_race, ints, floats, flags):
        return None
    lap_times = sim.lap_times
    infos = []
    for i, (lap, clean, position), (distance, race_distance, damage), (crashed, finished) in zip(
            rows, ints.tolist(), floats.tolist(), flags.tolist()):
        infos.append({
            "lap": lap,
            "lap_times": list(lap_times[i]),
            "clean_laps": clean,
            "distance": distance,
            "race_distance": race_distance,
            "damage": damage,
            "crashed": crashed,
            "finished": finished,
            "race_position": position,
        })
    if sim.config.stall_distance is not None:
        for info, stalled in zip(infos, sim.stalled[index].tolist()):
            info["stalled"] = stalled
    return infos
