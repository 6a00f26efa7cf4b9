"""The scripted opponents of predator_prey_v0: hand-coded behaviour-based controllers (BBR).

They define hunt-v0 and evade-v0 (a learner is judged against the other side's BBR:
:mod:`robo_arena.bench.evaluation`), so they live beside the environment, as VMAS keeps a
scenario's heuristic policy beside the scenario; :mod:`baselines.bbr.predator_prey` re-exports
them as the environment's BBR baseline.

Both read only the observation (8 IR, 10 rod pixels, optionally 8 ambient light), so they
work in every arena, and both are batched over robots (``act`` takes an (n, obs) array).

* :class:`PredatorBBR`, after seed 004's "rotate-on-spot tactic where the predator rotated
  until rod-sensor indicated prey in the visual field": rotate on the spot until the rod
  camera sees a prey, then steer the prey into the central pixels and drive at it, with
  Braitenberg avoidance on the IR sensors. Its front IR sensors are ignored while the prey is
  centred (it has to touch the prey to catch it), so, like the evolved predators of Fig. 2, it
  can take an obstacle for the prey; when it has pushed against something for
  ``stuck_cycles`` without catching anything it backs off and turns away. With light sensors
  it turns toward the brightest lamp when the camera sees nothing.
* :class:`PreyBBR`: Braitenberg obstacle avoidance while wandering forward; when the rod
  camera sees a predator it turns away from it at full speed (with light sensors: away from
  the brightest lamp, wherever it is).

:func:`play_epochs` plays a predator team against a prey team for a number of epochs with
switched starts and returns the capture rate (``python -m baselines.bbr.predator_prey`` prints
it for each arena).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.predator_prey import sensors

IR = slice(0, sensors.N_IR)
ROD = slice(sensors.N_IR, sensors.N_IR + sensors.N_PIXELS)
LIGHT = slice(sensors.N_IR + sensors.N_PIXELS, sensors.N_IR + sensors.N_PIXELS + sensors.N_LIGHT)
# A rod pixel reads 1 where an opponent is seen and 0 elsewhere; the BBRs count a pixel as a
# sighting above half of that, so noise on the pixels is not taken for an opponent everywhere.
ROD_SEEN = 0.5
# Braitenberg weights: an obstacle seen by a left sensor turns the robot right, and so on.
# Sensors 0-5 from the left side (90 deg) to the right (-90 deg); the rear pair is not used.
TURN_WEIGHTS = np.array([-0.4, -0.9, -1.4, 1.4, 0.9, 0.4, 0.0, 0.0])
SIDE_TURN_WEIGHTS = np.array([-0.4, -0.9, 0.0, 0.0, 0.9, 0.4, 0.0, 0.0])  # without the front pair
LIGHT_BEARINGS = sensors.SENSOR_DIRECTIONS  # where each light sensor looks


def rod_sightings(obs: np.ndarray) -> np.ndarray:
    """(n, 10) 1.0 where a rod pixel reads above :data:`ROD_SEEN`, else 0.0."""
    return (obs[:, ROD] > ROD_SEEN).astype(np.float64)


def pixel_bearings(fov: float) -> np.ndarray:
    """(10,) bearing (rad, > 0 left) of each rod pixel's centre."""
    width = fov / sensors.N_PIXELS
    return 0.5 * fov - (np.arange(sensors.N_PIXELS) + 0.5) * width


def _wheels(forward: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """Forward speed and turn (> 0 left) in [-1, 1] -> (n, 2) left, right wheel commands."""
    return np.clip(np.column_stack([forward - turn, forward + turn]), -1.0, 1.0)


@dataclass(frozen=True)
class PredatorParams:
    steer_gain: float = 2.0  # turn per radian of the prey's bearing
    search_turn: float = 1.0  # wheel command of the rotation on the spot
    avoid_gain: float = 1.5  # turn per unit of weighted IR
    stuck_level: float = 0.9  # front IR above this counts as pushing against something
    stuck_cycles: int = 15  # cycles of pushing before backing off
    escape_cycles: int = 12  # cycles of backing off and turning


class PredatorBBR:
    """Rotate until the prey is seen, steer it into the centre and drive at it, avoid the rest."""

    def __init__(self, fov: float = np.deg2rad(36.0), light_sensors: bool = False,
                 params: PredatorParams = PredatorParams()):
        self.bearings = pixel_bearings(fov)
        self.light_sensors = light_sensors
        self.params = params
        self._stuck = np.zeros(0, np.int64)
        self._escape = np.zeros(0, np.int64)

    def reset(self, n: int) -> None:
        self._stuck = np.zeros(n, np.int64)
        self._escape = np.zeros(n, np.int64)

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        n = len(obs)
        if len(self._stuck) != n:
            self.reset(n)
        ir, rod = obs[:, IR], rod_sightings(obs)
        seen = rod.sum(axis=1) > 0
        bearing = (rod * self.bearings).sum(axis=1) / np.maximum(rod.sum(axis=1), 1.0)
        centred = seen & (np.abs(bearing) < 0.3)
        # Chase: steer the prey to the centre; ignore the front IR while it is centred.
        weights = np.where(centred[:, None], SIDE_TURN_WEIGHTS, TURN_WEIGHTS)
        avoid = p.avoid_gain * (weights * ir).sum(axis=1)
        chase_turn = np.clip(p.steer_gain * bearing, -1.0, 1.0)
        forward = np.where(seen, 1.0 - 0.6 * np.abs(chase_turn), 0.0)
        turn = np.where(seen, chase_turn + avoid, p.search_turn)
        if self.light_sensors:
            light = obs[:, LIGHT]
            lit = ~seen & (light.max(axis=1) > 0.05)
            toward = np.clip(p.steer_gain * LIGHT_BEARINGS[np.argmax(light, axis=1)], -1.0, 1.0)
            turn = np.where(lit, toward + avoid, turn)
            forward = np.where(lit, 1.0 - 0.6 * np.abs(toward), forward)
        # Stuck against something that is not (or not yet) a capture: back off, turn away.
        pushing = np.maximum(ir[:, 2], ir[:, 3]) > p.stuck_level
        self._stuck = np.where(pushing, self._stuck + 1, 0)
        start = self._stuck >= p.stuck_cycles
        self._escape = np.where(start & (self._escape == 0), p.escape_cycles, self._escape)
        escaping = self._escape > 0
        self._escape = np.maximum(self._escape - 1, 0)
        self._stuck[start] = 0
        forward = np.where(escaping, -0.6, forward)
        turn = np.where(escaping, -0.8, turn)
        return _wheels(forward, np.clip(turn, -1.0, 1.0))


@dataclass(frozen=True)
class PreyParams:
    cruise: float = 0.8  # forward command when nothing is seen
    avoid_gain: float = 2.0  # turn per unit of weighted IR
    flee_turn: float = 1.0  # turn away from a predator seen ahead
    front_bias: float = 0.8  # turn left when an obstacle is straight ahead


class PreyBBR:
    """Braitenberg avoidance while wandering; flee when a predator is seen."""

    def __init__(self, fov: float = np.deg2rad(36.0), light_sensors: bool = False, params: PreyParams = PreyParams()):
        self.bearings = pixel_bearings(fov)
        self.light_sensors = light_sensors
        self.params = params

    def reset(self, n: int) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        ir, rod = obs[:, IR], rod_sightings(obs)
        avoid = p.avoid_gain * (TURN_WEIGHTS * ir).sum(axis=1)
        front = np.maximum(ir[:, 2], ir[:, 3])
        avoid += np.where((front > 0.3) & (np.abs(avoid) < 0.3), p.front_bias, 0.0)
        forward = p.cruise * (1.0 - front)
        seen = rod.sum(axis=1) > 0
        bearing = (rod * self.bearings).sum(axis=1) / np.maximum(rod.sum(axis=1), 1.0)
        flee = np.where(bearing >= 0, -p.flee_turn, p.flee_turn)  # predator on the left: turn right
        turn = np.where(seen, flee, 0.0)
        forward = np.where(seen, 1.0, forward)
        if self.light_sensors:
            light = obs[:, LIGHT]
            lit = ~seen & (light.max(axis=1) > 0.1)
            where = LIGHT_BEARINGS[np.argmax(light, axis=1)]
            behind = np.abs(where) > np.deg2rad(120)
            turn = np.where(lit & ~behind, -np.sign(where) * p.flee_turn, turn)
            forward = np.where(lit, 1.0, forward)
        return _wheels(forward, np.clip(turn + avoid, -1.0, 1.0))


class TeamPolicy:
    """Maps a PettingZoo observation dict to an action dict: predators and prey by name.

    Each controller gets its whole team as one batch (row ``k`` = ``predator_k`` / ``prey_k``,
    zeros for robots that left the epoch), so stateful controllers keep one row per robot.
    """

    def __init__(self, predator, prey, n_predators: int = 1, n_prey: int = 1):
        self.teams = ((predator, "predator_", n_predators), (prey, "prey_", n_prey))

    @classmethod
    def for_env(cls, env) -> "TeamPolicy":
        config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
        return cls(PredatorBBR(config.rod_fov, config.light_sensors), PreyBBR(config.rod_fov, config.light_sensors),
                   config.n_predators, config.n_prey)

    def reset(self) -> None:
        for controller, _, size in self.teams:
            controller.reset(size)

    def __call__(self, observations: dict) -> dict:
        actions = {}
        for controller, prefix, size in self.teams:
            agents = [a for a in observations if a.startswith(prefix)]
            if not agents:
                continue
            if size == 1:  # a team of one (seed 004's 1 vs 1): its observation is the batch
                actions[agents[0]] = controller.act(np.asarray(observations[agents[0]], dtype=np.float64)[None])[0]
                continue
            batch = np.zeros((size, len(observations[agents[0]])))
            rows = [int(a[len(prefix):]) for a in agents]
            batch[rows] = [observations[a] for a in agents]
            out = controller.act(batch)
            actions.update({a: out[r] for a, r in zip(agents, rows)})
        return actions


def play_epochs(env, policy: TeamPolicy, n_epochs: int = 40, seed: int = 0) -> dict:
    """Play ``n_epochs`` epochs, switching the start sides every epoch (seed 004 4.1).

    Epoch ``e`` is ``reset(seed=seed + e, options={"swap_starts": e % 2 == 1})``. Returns the
    capture rate (captured prey / prey), the mean predator and prey fitness (Eq. 4) and the
    mean time to contact of the captures (cycles).
    """
    caught, prey_total, predator_fit, prey_fit, times = 0, 0, [], [], []
    for epoch in range(n_epochs):
        observations, infos = env.reset(seed=seed + epoch, options={"swap_starts": epoch % 2 == 1})
        policy.reset()
        final = dict(infos)
        for _ in range(env.config.max_cycles + 1):  # capped: an epoch ends by max_cycles
            if not env.agents:
                break
            live = {agent: observations[agent] for agent in env.agents}
            observations, _, _, _, infos = env.step(policy(live))
            final.update(infos)
        for agent, info in final.items():
            if agent.startswith("prey_"):
                prey_total += 1
                caught += info["captured"]
                prey_fit.append(info["fitness"])
                if info["captured"]:
                    times.append(info["time_to_contact"])
            else:
                predator_fit.append(info["fitness"])
    return {
        "epochs": n_epochs,
        "capture_rate": caught / prey_total,
        "predator_fitness": float(np.mean(predator_fit)),
        "prey_fitness": float(np.mean(prey_fit)),
        "mean_time_to_contact": float(np.mean(times)) if times else None,
    }
