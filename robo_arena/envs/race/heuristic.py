"""The race's heuristic policy: a hand-coded behaviour-based driver (BBR) for race_v0.

It lives beside the environment, as VMAS keeps a scenario's heuristic policy beside the
scenario: it is the reference that ``robo-arena play`` and the harness's ``bbr`` method drive
with, and :mod:`baselines.bbr.race` re-exports it as the race's BBR baseline.

It reads only the observation, so it drives any track:

* **Steering** toward the free direction: the angle of the longest track rangefinder
  (a soft arg-max over the rays within 5 % of the longest, so it is steady on straights
  where many rays see far), blended with the TORCS "simple driver" term that aligns the car
  with the track axis and pushes it away from the walls when it drifts close to them.
* **Speed** from the free distance ahead: the target speed is what the car can still brake
  from within the distance the forward rays see, capped by a curve term; throttle and brake
  close the gap to the target. A car seen in the sectors straight ahead lowers the target,
  so cars queue instead of running into each other, and a car close beside pushes the
  steering away from it.

Works with both sensor presets (``torcs``: rangefinders, angle, track position, speed and
opponents; ``lasers7``: seven rangefinders and the speed) and both action types.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.race import sensors

# Sectors of the opponent sensor straight ahead (bearings -20..+20 deg): sector k covers
# (180 - 10 (k + 1), 180 - 10 k] degrees.
FRONT_SECTORS = np.arange(16, 20)
SECTOR_BEARINGS = np.pi - (np.arange(36) + 0.5) * np.deg2rad(10.0)  # centre of each sector


@dataclass(frozen=True)
class RaceBBRParams:
    """Gains of the driver; defaults drive `circuit` and `oval` without contact."""

    steer_gain: float = 0.8  # steer per radian of free direction
    axis_gain: float = 2.0  # steer per radian of angle to the track axis
    wall_gain: float = 1.0  # steer per unit of track position beyond wall_zone
    wall_zone: float = 0.2  # |track position| from which the wall term acts
    brake_decel: float = 9.0  # m/s^2 the speed target assumes for braking
    safety_margin: float = 6.0  # m kept between the car and the wall ahead
    curve_speed: float = 2.8  # (m/s) per sqrt(m) of free distance: the cornering cap
    min_speed: float = 6.0  # m/s, never aim slower than this
    follow_distance: float = 14.0  # m, a car closer than this ahead lowers the target
    speed_gain: float = 0.5  # throttle/brake per m/s of speed error
    side_distance: float = 7.0  # m, cars closer than this push the steering away
    side_gain: float = 0.8  # steer per unit of that push


class RaceBBR:
    """Batched driver: ``actions = driver.act(observations)`` for an (n, obs) array.

    ``driver(obs_dict)`` maps a PettingZoo observation dict to an action dict.
    """

    def __init__(self, sensors_preset: str = "torcs", action_type: str = "continuous",
                 params: RaceBBRParams = RaceBBRParams()):
        if sensors_preset not in ("torcs", "lasers7"):  # (lasers7_raw has no speed entry to drive by)
            raise ValueError(f"sensors_preset={sensors_preset!r}; allowed: 'torcs', 'lasers7'")
        if action_type not in ("continuous", "discrete"):
            raise ValueError(f"action_type={action_type!r}; allowed: 'continuous', 'discrete'")
        self.preset = sensors_preset
        self.action_type = action_type
        self.params = params
        if sensors_preset == "torcs":
            self.ray_angles, self.ray_range = sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE
        else:
            self.ray_angles, self.ray_range = sensors.LASER_RAY_ANGLES, sensors.LASER_RANGE
        self.forward_rays = np.abs(self.ray_angles) <= np.deg2rad(10.5)

    @classmethod
    def for_env(cls, env, params: RaceBBRParams = RaceBBRParams()) -> "RaceBBR":
        config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
        return cls(config.sensors, config.action_type, params)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(n, obs_size) observations -> (n, 3) continuous or (n, 2) discrete actions."""
        p = self.params
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if self.preset == "torcs":
            rays = obs[:, 2:21] * self.ray_range
            speed = obs[:, 21] * sensors.SPEED_SCALE
            axis_angle = obs[:, 0] * np.pi
            track_pos = obs[:, 1]
            opponents = obs[:, 24:60] * sensors.TORCS_RANGE
            ahead = opponents[:, FRONT_SECTORS].min(axis=1)
            closeness = np.maximum(p.side_distance - opponents, 0.0) / p.side_distance
            side_push = -(closeness * np.sin(SECTOR_BEARINGS)).sum(axis=1)
        else:
            rays = obs[:, :7] * self.ray_range
            speed = obs[:, 7] * sensors.SPEED_SCALE
            axis_angle = np.zeros(len(obs))
            # Track position from the side lasers: (right - left) / (right + left).
            left, right = rays[:, 0], rays[:, -1]
            track_pos = (right - left) / np.maximum(right + left, 1e-6)
            ahead = np.full(len(obs), np.inf)
            side_push = np.zeros(len(obs))

        # Steering: toward the free direction, aligned with the axis, away from walls.
        longest = rays.max(axis=1, keepdims=True)
        weights = (rays >= 0.95 * longest).astype(float)
        free_direction = (weights * self.ray_angles).sum(axis=1) / weights.sum(axis=1)
        wall_push = -np.sign(track_pos) * np.maximum(np.abs(track_pos) - p.wall_zone, 0.0)
        steer = (
            p.steer_gain * free_direction
            + p.axis_gain * axis_angle
            + p.wall_gain * wall_push
            + p.side_gain * side_push
        )
        steer = np.clip(steer, -1.0, 1.0)

        # Speed: brake-able within the free distance ahead, capped in curves.
        free_ahead = np.maximum(rays[:, self.forward_rays].max(axis=1) - p.safety_margin, 0.0)
        target = np.minimum(np.sqrt(2.0 * p.brake_decel * free_ahead), p.curve_speed * np.sqrt(free_ahead))
        target = np.maximum(target, p.min_speed)
        car_ahead = ahead < p.follow_distance
        target = np.where(car_ahead, np.minimum(target, p.min_speed * ahead / p.follow_distance), target)
        error = target - speed
        throttle = np.clip(p.speed_gain * error, 0.0, 1.0)
        brake = np.clip(-p.speed_gain * error, 0.0, 1.0)
        if self.action_type == "continuous":
            return np.column_stack([steer, throttle, brake])
        steer_choice = np.where(steer > 0.1, 2, np.where(steer < -0.1, 1, 0))
        throttle_choice = np.where(error > 0.5, 1, np.where(error < -1.0, 2, 0))
        return np.column_stack([steer_choice, throttle_choice]).astype(np.int64)

    def __call__(self, observations: dict) -> dict:
        agents = list(observations)
        if not agents:
            return {}
        actions = self.act(np.stack([observations[a] for a in agents]))
        return {agent: action for agent, action in zip(agents, actions)}
