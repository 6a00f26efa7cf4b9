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

Works with every sensor preset (``torcs``: rangefinders, angle, track position, speed and
opponents; ``lasers7``: seven rangefinders and the speed; ``lasers7_raw``: seven rangefinders in
metres, no speed) and every action type. ``lasers7_raw`` has no speed entry, so there the driver
needs the kinematic car (``dynamics="kinematic"``, seed 003's): its speed is exactly the sum of
its own commanded increments, clipped to ``[0, max_speed]`` (:mod:`robo_arena.envs.race.kinematic`),
so the driver reckons it per car from the actions it sent since :meth:`RaceBBR.reset` (call it at
every episode start, as ``robo-arena play`` and the harness's ``bbr`` method do). The
``thresholds`` actions (seed 003's GA outputs) are the discrete choices written as outputs that
the thresholds read back as those choices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.race import sensors
from robo_arena.envs.race.actions import FIRST_UP_TO, NOTHING_UP_TO
from robo_arena.envs.race.env import action_controls
from robo_arena.envs.race.kinematic import kinematic_turn_and_accel, next_speed

# Sectors of the opponent sensor straight ahead (bearings -20..+20 deg): sector k covers
# (180 - 10 (k + 1), 180 - 10 k] degrees.
FRONT_SECTORS = np.arange(16, 20)
SECTOR_BEARINGS = np.pi - (np.arange(36) + 0.5) * np.deg2rad(10.0)  # centre of each sector
# action_type="thresholds": an output that reads as each discrete choice (0 nothing, 1, 2)
THRESHOLD_OUTPUTS = np.array([NOTHING_UP_TO / 2, (NOTHING_UP_TO + FIRST_UP_TO) / 2, (FIRST_UP_TO + 1.0) / 2],
                             np.float32)
SENSOR_PRESETS = ("torcs", "lasers7", "lasers7_raw")
ACTION_TYPES = ("continuous", "discrete", "thresholds")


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


# On lasers7_raw (8 m lasers) with the kinematic car (speed steps of 0.5 m/s at 20 Hz: 10 m/s^2
# either way): a 1 m margin to the wall ahead and a cornering cap of 4 (m/s)/sqrt(m), about
# 10.6 m/s when the lasers see their full 8 m, under the 12.2 m/s at which kth_circuit's U-curve
# can still be turned (docs/tasks/race-clean-laps-v1.md). The 50 m lasers' 6 m margin would leave
# 2 m of free distance and the 6 m/s floor, at which the start falls foul of the stall rule.
KINEMATIC_LASER_PARAMS = RaceBBRParams(brake_decel=10.0, safety_margin=1.0, curve_speed=4.0)


class RaceBBR:
    """Batched driver: ``actions = driver.act(observations)`` for an (n, obs) array.

    ``driver(obs_dict)`` maps a PettingZoo observation dict to an action dict.
    """

    def __init__(self, sensors_preset: str = "torcs", action_type: str = "continuous",
                 params: RaceBBRParams = RaceBBRParams(), laser_range: float | None = None,
                 kinematic: tuple[float, float] | None = None):
        """``laser_range``: the lasers' length (m) of a laser preset (None: the preset's
        default); ``kinematic``: ``(speed_step, max_speed)`` of the kinematic car, which
        ``lasers7_raw`` needs (the driver reckons its speed from them)."""
        if sensors_preset not in SENSOR_PRESETS:
            raise ValueError(f"sensors_preset={sensors_preset!r}; allowed: {', '.join(map(repr, SENSOR_PRESETS))}")
        if action_type not in ACTION_TYPES:
            raise ValueError(f"action_type={action_type!r}; allowed: {', '.join(map(repr, ACTION_TYPES))}")
        if sensors_preset == "lasers7_raw" and kinematic is None:
            raise ValueError("sensors_preset='lasers7_raw' has no speed entry: the driver needs the kinematic car "
                             "(kinematic=(speed_step, max_speed), i.e. dynamics='kinematic') to reckon its speed")
        self.preset = sensors_preset
        self.action_type = action_type
        self.params = params
        self.kinematic = kinematic
        if sensors_preset == "torcs":
            self.ray_angles, self.ray_range = sensors.TRACK_RAY_ANGLES, sensors.TORCS_RANGE
        else:
            self.ray_angles = sensors.LASER_RAY_ANGLES
            self.ray_range = sensors.preset_laser_range(sensors_preset, laser_range)
        self.forward_rays = np.abs(self.ray_angles) <= np.deg2rad(10.5)
        self._speeds: dict = {}  # lasers7_raw: each car's reckoned speed (m/s) since reset()

    @classmethod
    def for_env(cls, env, params: RaceBBRParams | None = None) -> "RaceBBR":
        """The driver of ``env``'s sensors, actions and car; ``params`` None: the defaults, or
        :data:`KINEMATIC_LASER_PARAMS` on ``lasers7_raw``."""
        config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
        kinematic = (config.speed_step, config.max_speed) if config.dynamics == "kinematic" else None
        if params is None:
            params = KINEMATIC_LASER_PARAMS if config.sensors == "lasers7_raw" else RaceBBRParams()
        return cls(config.sensors, config.action_type, params, config.laser_range, kinematic)

    def reset(self) -> None:
        """A new episode: every car stands still (the reckoned speeds restart at 0)."""
        self._speeds.clear()

    def act(self, obs: np.ndarray, speed: np.ndarray | None = None) -> np.ndarray:
        """(n, obs_size) observations -> (n, 3) continuous, (n, 2) discrete or (n, 2) thresholds
        actions; ``speed`` (n,) m/s: the cars' speeds where the sensors have none (lasers7_raw)."""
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
            if self.preset == "lasers7":
                rays = obs[:, :7] * self.ray_range
                speed = obs[:, 7] * sensors.SPEED_SCALE
            else:  # lasers7_raw: metres, and the speed the caller reckoned
                if speed is None:
                    raise ValueError("sensors_preset='lasers7_raw' needs the cars' speeds: act(obs, speed)")
                rays = obs[:, :7]
                speed = np.asarray(speed, dtype=np.float64)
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
        choices = np.column_stack([steer_choice, throttle_choice]).astype(np.int64)
        return THRESHOLD_OUTPUTS[choices] if self.action_type == "thresholds" else choices

    def acceleration(self, actions: np.ndarray) -> np.ndarray:
        """(n,) the kinematic car's ``accel`` that these actions of :meth:`act` command, read as
        the environment reads them (:func:`~robo_arena.envs.race.env.action_controls`)."""
        return kinematic_turn_and_accel(action_controls(self.action_type, actions))[1]

    def __call__(self, observations: dict) -> dict:
        agents = list(observations)
        if not agents:
            return {}
        obs = np.stack([observations[a] for a in agents])
        if self.preset != "lasers7_raw":
            actions = self.act(obs)
        else:
            speed_step, max_speed = self.kinematic
            speeds = np.array([self._speeds.get(agent, 0.0) for agent in agents])
            actions = self.act(obs, speeds)
            reckoned = next_speed(speeds, self.acceleration(actions), speed_step, max_speed)
            self._speeds.update(zip(agents, reckoned.tolist()))
        return {agent: action for agent, action in zip(agents, actions)}
