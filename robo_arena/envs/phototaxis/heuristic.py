"""The phototaxis robot's heuristic policy: a hand-coded behaviour-based controller (BBR) for
phototaxis_v0.

It lives beside the environment, as VMAS keeps a scenario's heuristic policy beside the
scenario: ``robo-arena play`` and the harness's ``bbr`` method drive with it, and
:mod:`baselines.bbr.phototaxis` re-exports it as the environment's BBR baseline.

A Braitenberg vehicle (seed 001 3: "a simple Braitenberg vehicle was implemented to
effectively perform the obstacle avoidance task"; SPEC 5: "Braitenberg light seeking") that
reads only the observation (3 distance, 4 light sensors), batched over robots:

* **Light seeking**: the light's bearing is estimated from the four light sensors (the
  direction of the sum of their axes weighted by their readings) and the robot turns toward it;
  when no sensor sees the light (it is behind the robot) it turns on the spot at full rate.
* **Obstacle avoidance**: crossed excitation from the distance sensors: an obstacle on the
  right turns the robot left and the other way round; seeking is weakened as the nearest
  obstacle comes closer.
* **Detour**: when something appears straight ahead the robot picks a detour side (the light's
  side when the light is well to one side, else the freer side, else away from the side it was
  turning to), turns to it without seeking while anything is ahead, and keeps that side for
  ``follow_steps`` more steps; this takes it round a box that stands between it and the light
  instead of swinging back and forth in front of it.
* **Unblocking**: a robot whose observation repeats after one or two steps has not moved (an
  obstacle's corner between the rays, or a turn back and forth against it); it turns away for
  ``escape_steps``.

The decision is a turn: with ``action_type="angle"`` it is the deviation angle itself; with
``action_type="wheels"`` the outer wheel runs at full speed and the inner one is slowed to make
the turn (at most about 17 degrees a step), both slowed as an obstacle ahead comes closer.

``python -m baselines.bbr.phototaxis`` prints its success rate and mean time to the light over
random layouts (seeds 0-49: 98 % with one robot and ``action_type="angle"``, in 60 steps on
average; see docs/envs/phototaxis.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.phototaxis import sensors

DISTANCE = slice(0, sensors.N_DISTANCE)  # left, front, right
LIGHT = slice(sensors.N_DISTANCE, sensors.N_DISTANCE + sensors.N_LIGHT)
_LIGHT_AXES = np.stack([np.cos(sensors.LIGHT_DIRECTIONS), np.sin(sensors.LIGHT_DIRECTIONS)])  # (2, 4)


@dataclass(frozen=True)
class PhototaxisParams:
    """Gains of the controller; the defaults reach the light in most random layouts."""

    side_gain: float = 1.5  # turn (radians) per unit of right-minus-left distance reading
    front_gain: float = 1.5  # turn (radians) per unit of front reading, to the detour side
    seek_damping: float = 0.8  # seeking is scaled by 1 - seek_damping x the nearest reading
    wheel_seek_damping: float = 0.5  # the same with action_type="wheels" (slower turns, less damping)
    follow_steps: int = 12  # steps the detour side is kept after the way ahead is clear
    wheel_front_slowdown: float = 0.5  # "wheels": forward command 1 - this x the front reading
    repeat_tolerance: float = 1e-3  # an observation this close to one of the last two: blocked
    escape_steps: int = 3  # steps of turning away once blocked
    escape_turn: float = 0.6  # radians a step while turning away
    light_side_angle: float = 0.35  # radians: a light further to one side than this sets the detour side
    min_light: float = 1e-4  # total light reading below which the light counts as unseen


class PhototaxisBBR:
    """Braitenberg light seeking with obstacle avoidance (see the module docstring)."""

    def __init__(self, n_robots: int = 1, action_type: str = "angle", max_deviation: float = np.pi / 2,
                 max_turn_wheels: float = 0.302, params: PhototaxisParams = PhototaxisParams()):
        self.n_robots = n_robots
        self.action_type = action_type
        self.max_deviation = float(max_deviation)  # radians per step of action +-1 ("angle")
        self.max_turn_wheels = float(max_turn_wheels)  # radians per step of wheels (-1, +1) ("wheels")
        self.params = params
        self.reset()

    @classmethod
    def for_env(cls, env) -> "PhototaxisBBR":
        """A controller for ``env`` (parallel or AEC phototaxis_v0): its robots and action type."""
        base = getattr(env, "unwrapped", env)
        config, sim = base.config, base.sim
        max_turn = 2.0 * sim.spec.max_wheel_speed / sim.spec.axle * sim.dt
        return cls(config.n_robots, config.action_type, config.max_deviation, max_turn)

    @property
    def action_dim(self) -> int:
        return 1 if self.action_type == "angle" else 2

    def reset(self) -> None:
        """Forget the detour memory (call at every reset of the environment)."""
        self._side = np.zeros(self.n_robots)  # detour side: +1 left, -1 right, 0 none
        self._follow = np.zeros(self.n_robots, np.int64)  # steps left of keeping the detour side
        self._escape = np.zeros(self.n_robots, np.int64)  # steps left of turning away after being blocked
        self._last = None  # the observations of the last two steps
        self._last_turn = np.zeros(self.n_robots)  # radians, the previous step's turn

    def turn(self, obs_batch: np.ndarray) -> np.ndarray:
        """(n,) the turn (radians, > 0 left) each robot wants this step."""
        p = self.params
        obs = np.asarray(obs_batch, dtype=np.float64).reshape(-1, sensors.N_DISTANCE + sensors.N_LIGHT)
        if len(obs) != len(self._side):
            self.n_robots = len(obs)
            self.reset()
        left, front, right = obs[:, 0], obs[:, 1], obs[:, 2]
        light = obs[:, LIGHT]
        seen = light.sum(axis=1) > p.min_light
        bearing = np.where(seen, np.arctan2(light @ _LIGHT_AXES[1], light @ _LIGHT_AXES[0]), np.pi)
        nearest = obs[:, DISTANCE].max(axis=1)
        # Detour side: chosen when something appears ahead (toward the light when it is well to
        # one side, else toward the freer side), kept until nothing has been ahead for a while.
        ahead = front > 0.0
        fresh = ahead & (self._side == 0)
        # With nothing seen on either side, the obstacle came into view on the side the robot
        # was turning to: turn the other way.
        away = np.where(self._last_turn > 0, -1.0, 1.0)
        freer = np.where(right > left, 1.0, np.where(left > right, -1.0, away))
        choice = np.where(np.abs(bearing) > p.light_side_angle, np.sign(bearing), freer)
        self._side = np.where(fresh, choice, self._side)
        self._follow = np.where(ahead, p.follow_steps, np.maximum(self._follow - 1, 0))
        self._side = np.where(self._follow > 0, self._side, 0.0)
        avoid = p.side_gain * (right - left) + p.front_gain * front * self._side
        damping = p.seek_damping if self.action_type == "angle" else p.wheel_seek_damping
        seek = np.clip(bearing, -self.max_deviation, self.max_deviation) * (1.0 - damping * nearest)
        turn = np.where(ahead, avoid, seek + avoid)
        # Blocked: the observation repeats (within repeat_tolerance) after one or two steps: the
        # robot has not moved (an obstacle's corner between the rays, or a turn back and forth
        # against it). Turn away from the light's side for escape_steps.
        if self._last is not None:
            tol = p.repeat_tolerance
            blocked = (np.abs(obs - self._last[0]).max(axis=1) <= tol) | (np.abs(obs - self._last[1]).max(axis=1) <= tol)
            self._side = np.where(blocked & (self._side == 0), np.where(bearing >= 0, -1.0, 1.0), self._side)
            self._escape = np.where(blocked & (self._escape == 0), p.escape_steps, np.maximum(self._escape - 1, 0))
            self._follow = np.where(blocked, p.follow_steps, self._follow)
            turn = np.where(self._escape > 0, self._side * p.escape_turn, turn)
            self._last = (obs.copy(), self._last[0])
        else:
            self._last = (obs.copy(), obs.copy())
        self._last_turn = turn
        return turn

    def act(self, obs_batch: np.ndarray) -> np.ndarray:
        """(n, 7) observations -> (n, 1) deviation fractions or (n, 2) wheel commands."""
        turn = self.turn(obs_batch)
        if self.action_type == "angle":
            return np.clip(turn / self.max_deviation, -1.0, 1.0)[:, None]
        t = np.clip(turn / self.max_turn_wheels, -1.0, 1.0)
        # Turn by slowing the inner wheel (the outer one is clipped at full speed), and slow down
        # as an obstacle ahead comes closer.
        forward = 1.0 - self.params.wheel_front_slowdown * obs_front(obs_batch)
        return np.clip(np.column_stack([forward - t, forward + t]), -1.0, 1.0)

    def __call__(self, observations: dict) -> dict:
        """PettingZoo observation dict -> action dict (row ``k`` is ``robot_k``)."""
        if not observations:
            return {}
        batch = np.zeros((self.n_robots, sensors.N_DISTANCE + sensors.N_LIGHT))
        rows = {agent: int(agent.rsplit("_", 1)[1]) for agent in observations}
        for agent, row in rows.items():
            batch[row] = observations[agent]
        out = self.act(batch).astype(np.float32)
        return {agent: out[row] for agent, row in rows.items()}


def obs_front(obs_batch) -> np.ndarray:
    """(n,) the front distance reading of each robot."""
    return np.asarray(obs_batch, dtype=np.float64).reshape(-1, sensors.N_DISTANCE + sensors.N_LIGHT)[:, 1]
