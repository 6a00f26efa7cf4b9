"""The rover's heuristic policy: a hand-coded behaviour-based controller (BBR) for rover_v0,
after seed 002 section II.B.

It lives beside the environment, as VMAS keeps a scenario's heuristic policy beside the
scenario: ``robo-arena play`` and the harness's ``bbr`` method drive with it, and
:mod:`baselines.bbr.rover` re-exports it as the rover's BBR baseline.

:class:`RoverBBR` reads only the observation (3 ground sensors, the six front proximity sensors,
the light sensor), so it works with both sensor layouts, and is batched over rovers (``act``
takes an (n, obs) array and keeps one row of state per rover). Its behaviours, in priority order:

* **Beacon flag** (seed: "the beacon flag is initially set to zero ... when the reading from the
  sensor exceeds a predetermined threshold, the beacon flag is modified to one"): latched when
  the light sensor reads above ``light_threshold``; reset per episode.
* **Obstacle detour** (seed: "when an obstacle appears, a flag is raised ... the robot
  temporarily stops using ground sensor data", the side chosen by "the sensor with the greatest
  reading": an obstacle on the left is passed on the right): when a front sensor (ps0, ps7)
  sees something closer than ``detect_distance``, the rover stops and waits until the obstacle
  has stood still for ``wait_steps`` (ours, for several rovers: a rover ahead moves on, a box
  does not; at most ``max_wait_steps``); if the way is still blocked it starts the detour: it
  keeps the obstacle on the side whose
  sensors read more (left on a tie), turns away on the spot while it is in front, and follows its
  contour at ``follow_distance`` with the side sensors. The detour ends when the ground sensors,
  after seeing only white, see black again (seed: "the shift from white to black"): the rover then
  crosses the line and turns on the spot back to the heading it had on the line before the detour
  (dead reckoning from its own wheel commands, as the e-puck's wheel encoders allow; the boxes
  stand on straight parts of the line), and follows the line again. If the obstacle vanishes
  from the side sensors for ``lost_steps`` (a rover that was in the way has moved on), the rover
  heads back towards the line (dead-reckoned from where the detour began), 45 degrees off the
  line's heading, until it finds it.
* **Line following with the turn chosen by the flag** (seed: "when the flag is set to one, the
  robot is instructed to do a left turn"): the rover follows the *left* edge of the line when the
  flag is set and the right edge otherwise (proportional steering on gs0 or gs2 at the edge), so
  at the junction it takes route A (lit) or route B (unlit) without having to detect the junction.
  When the line is lost it turns towards the side it was last seen on.

``python -m baselines.bbr.rover`` plays it for some seeds and beacon states and prints the table
(success, collisions, time to the zone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robo_arena.envs.rover import sensors
from robo_arena.sim.drive import EPUCK

FOLLOW, DETOUR, CROSS, TURN, WAIT, RETURN = 0, 1, 2, 3, 4, 5  # modes
WHITE = 0.5  # a ground reading above this is the floor, below it the line
# Proximity columns of ps0, ps1, ps2, ps5, ps6, ps7 in the observation's proximity block.
FRONT6_COLUMNS = {"all8": np.array(sensors.FRONT6), "front6": np.arange(6)}
PS0, PS1, PS2, PS5, PS6, PS7 = range(6)  # positions in the front-six block


@dataclass(frozen=True)
class RoverParams:
    cruise: float = 0.7  # forward wheel command while following the line
    follow_gain: float = 0.8  # turn per unit of edge error (ground reading - 0.5)
    search_turn: float = 0.5  # turn while the line is lost
    light_threshold: float = 0.1  # light reading that sets the beacon flag
    detect_distance: float = 0.03  # m: a front obstacle this close starts a detour
    front_clear: float = 0.045  # m: during a detour, turn away on the spot while the front is nearer
    follow_distance: float = 0.025  # m kept between the side sensors and the obstacle
    contour_gain: float = 10.0  # turn per metre of contour-distance error
    contour_speed: float = 0.5  # forward command while following the contour
    max_toward: float = 0.25  # largest turn towards the obstacle (rounds its corners)
    off_line_steps: int = 4  # steps on white before a black reading ends the detour
    wait_steps: int = 8  # steps an obstacle must stand still in front before the rover goes round it
    max_wait_steps: int = 150  # most steps waiting in front of a moving obstacle
    still: float = 0.0005  # m: a front distance changing less than this per step is standing still
    clear_distance: float = 0.045  # m: while waiting, a front this free means the obstacle moved away
    lost_steps: int = 30  # steps without the obstacle in the side sensors before heading back to the line
    return_angle: float = math.radians(45.0)  # heading back to the line, relative to its heading
    pivot: float = 0.5  # largest wheel command of the turn back to the line's heading
    pivot_gain: float = 2.0  # turn per radian of heading error while turning back
    aligned: float = math.radians(3.0)  # heading error that ends the turn back
    cross_steps: int = 12  # most steps spent crossing the line before turning back
    turn_steps: int = 40  # most steps spent turning back


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _wheels(forward: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """Forward speed and turn (> 0 left) -> (n, 2) left, right wheel commands in [-1, 1]."""
    return np.clip(np.column_stack([forward - turn, forward + turn]), -1.0, 1.0)


class RoverBBR:
    """Beacon flag, line following on the flag's side, obstacle detour (see the module docstring)."""

    def __init__(self, n_rovers: int = 1, sensor_layout: str = "all8", control_step: float = 0.064,
                 params: RoverParams = RoverParams()):
        if sensor_layout not in FRONT6_COLUMNS:
            raise ValueError(f"sensor_layout={sensor_layout!r} is not allowed; choose one of {list(FRONT6_COLUMNS)}")
        self.n = n_rovers
        self.params = params
        self.columns = sensors.N_GROUND + FRONT6_COLUMNS[sensor_layout]
        # Dead reckoning: radians of heading change per step and unit of (right - left) command,
        # metres per step and unit of mean command.
        self.turn_rate = EPUCK.max_wheel_speed / EPUCK.axle * control_step
        self.step_length = EPUCK.max_wheel_speed * control_step
        self.reset()

    @classmethod
    def for_env(cls, env, params: RoverParams = RoverParams()) -> RoverBBR:
        config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
        return cls(config.n_rovers, config.sensors, config.control_step, params)

    def reset(self) -> None:
        n = self.n
        self.flag = np.zeros(n, bool)
        self.mode = np.full(n, FOLLOW, np.int64)
        self.side = np.ones(n)  # +1: the obstacle is kept on the left
        self.off_line = np.zeros(n, np.int64)
        self.timer = np.zeros(n, np.int64)
        self.last_turn = np.zeros(n)
        self.waited = np.zeros(n, np.int64)
        self.lost = np.zeros(n, np.int64)  # steps of a detour without the obstacle in sight
        self.front = np.full(n, sensors.PROXIMITY_RANGE)  # front distance in the previous step
        self.heading = np.zeros(n)  # dead-reckoned heading (rad) since the episode's start
        self.line_heading = np.zeros(n)  # heading when the current detour began
        self.position = np.zeros((n, 2))  # dead-reckoned position (m) since the episode's start
        self.line_point = np.zeros((n, 2))  # position when the current detour began

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(n, obs_size) observations -> (n, 2) wheel commands; rows are rovers (state kept per row)."""
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if len(obs) != self.n:
            raise ValueError(f"RoverBBR.act: got {len(obs)} rows of observations, expected {self.n} (one per rover)")
        ground = obs[:, : sensors.N_GROUND]
        distance = sensors.proximity_distance(obs[:, self.columns])  # (n, 6) metres, front six
        self.flag |= obs[:, -1] > self.params.light_threshold
        on_line = ground.min(axis=1) < WHITE
        forward, turn = self._follow(ground, on_line)
        # Each behaviour overrides (forward, turn) for the rovers in its modes, in this order, so
        # that a rover can pass from one mode to the next within a step.
        for behaviour in (self._wait, self._detour, self._rejoin):
            forward, turn = behaviour(ground, on_line, distance, forward, turn)
        wheels = _wheels(forward, turn)
        self._dead_reckon(wheels)
        return wheels

    def _follow(self, ground: np.ndarray, on_line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Edge following: the left edge (gs0) with the flag set, the right edge (gs2) without."""
        p = self.params
        s = np.where(self.flag, 1.0, -1.0)
        edge = np.where(self.flag, ground[:, 0], ground[:, 2])
        turn = -s * p.follow_gain * (edge - 0.5)
        turn = np.where(ground[:, 1] >= WHITE, 2.0 * turn, turn)  # off the middle too: steer harder
        self.last_turn = np.where(on_line & (np.abs(turn) > 0.05), np.sign(turn), self.last_turn)
        turn = np.where(on_line, turn, self.last_turn * p.search_turn)
        forward = np.where(on_line, p.cruise * (1.0 - 0.5 * np.abs(turn)), 0.25)
        return forward, np.clip(turn, -1.0, 1.0)

    def _contour(self, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Follow the obstacle's contour on ``side`` (+1 left): turn away on the spot while it is in
        front, else keep the side sensors at ``follow_distance``."""
        p, left = self.params, self.side > 0
        side90 = np.where(left, distance[:, PS5], distance[:, PS2])
        side46 = np.where(left, distance[:, PS6], distance[:, PS1])
        lateral = np.minimum(side90, side46 * math.cos(math.radians(44.0)))
        front = np.minimum(distance[:, PS0], distance[:, PS7])
        toward = np.clip(p.contour_gain * (lateral - p.follow_distance), -0.6, p.max_toward)
        blocked = front < p.front_clear
        turn = np.where(blocked, -self.side * p.pivot, self.side * toward)
        forward = np.where(blocked, 0.0, p.contour_speed)
        return forward, turn

    def _wait(self, ground, on_line, distance, forward, turn):
        """Obstacle ahead while following: stop until it has stood still for ``wait_steps``, then
        start a detour, keeping it on the side where it is nearer."""
        p = self.params
        front = np.minimum(distance[:, PS0], distance[:, PS7])
        blocked = (self.mode == FOLLOW) & (front < p.detect_distance)
        self.timer = np.where(blocked, 0, self.timer)
        self.waited = np.where(blocked, 0, self.waited)
        self.mode = np.where(blocked, WAIT, self.mode)
        waiting = self.mode == WAIT
        moving = np.abs(front - self.front) > p.still
        self.front = front
        self.waited = np.where(waiting, self.waited + 1, self.waited)
        patience = moving & (self.waited < p.max_wait_steps)
        self.timer = np.where(waiting, np.where(patience, 0, self.timer + 1), self.timer)
        forward = np.where(waiting, 0.0, forward)
        turn = np.where(waiting, 0.0, turn)
        self.mode = np.where(waiting & (front > p.clear_distance), FOLLOW, self.mode)
        start = waiting & (front <= p.clear_distance) & (self.timer >= p.wait_steps)
        left_gap = distance[:, PS7] + distance[:, PS6]  # the obstacle is on the side with less room
        right_gap = distance[:, PS0] + distance[:, PS1]
        self.side = np.where(start, np.where(left_gap <= right_gap, 1.0, -1.0), self.side)
        self.off_line = np.where(start, 0, self.off_line)
        self.lost = np.where(start, 0, self.lost)
        self.line_heading = np.where(start, self.heading, self.line_heading)
        self.line_point = np.where(start[:, None], self.position, self.line_point)
        self.mode = np.where(start, DETOUR, self.mode)
        return forward, turn

    def _detour(self, ground, on_line, distance, forward, turn):
        """Follow the obstacle's contour; if it went out of sight, head back to the line; an
        obstacle in front on the way back starts the detour again. Black after white: cross."""
        p = self.params
        front = np.minimum(distance[:, PS0], distance[:, PS7])
        again = (self.mode == RETURN) & (front < p.detect_distance)
        self.mode = np.where(again, DETOUR, self.mode)
        self.lost = np.where(again, 0, self.lost)
        detour = self.mode == DETOUR
        seen = distance.min(axis=1) < sensors.PROXIMITY_RANGE
        self.lost = np.where(detour, np.where(seen, 0, self.lost + 1), self.lost)
        self.mode = np.where(detour & (self.lost >= p.lost_steps), RETURN, self.mode)
        detour, returning = self.mode == DETOUR, self.mode == RETURN
        off_route = detour | returning
        self.off_line = np.where(off_route & ~on_line, self.off_line + 1, self.off_line)
        found = off_route & (self.off_line >= p.off_line_steps) & (ground[:, 1] < WHITE)
        d_forward, d_turn = self._contour(distance)
        forward = np.where(detour, d_forward, forward)
        turn = np.where(detour, d_turn, turn)
        # Back to the line through line_point along line_heading, 45 degrees to it.
        offset = self.position - self.line_point
        left_of_line = np.cos(self.line_heading) * offset[:, 1] - np.sin(self.line_heading) * offset[:, 0] > 0
        back = self.line_heading + np.where(left_of_line, -p.return_angle, p.return_angle)
        forward = np.where(returning, p.contour_speed, forward)
        turn = np.where(returning, np.clip(p.pivot_gain * _wrap(back - self.heading), -p.pivot, p.pivot), turn)
        self.mode = np.where(found, CROSS, self.mode)
        self.timer = np.where(found, 0, self.timer)
        return forward, turn

    def _rejoin(self, ground, on_line, distance, forward, turn):
        """Cross the line straight on, turn on the spot back to the line's heading, then follow."""
        p = self.params
        crossing = self.mode == CROSS
        self.timer = np.where(crossing, self.timer + 1, self.timer)
        crossed = crossing & ((ground[:, 1] >= WHITE) | (self.timer >= p.cross_steps))
        forward = np.where(crossing, 0.4, forward)
        turn = np.where(crossing, 0.0, turn)
        self.mode = np.where(crossed, TURN, self.mode)
        self.timer = np.where(crossed, 0, self.timer)
        turning = self.mode == TURN
        self.timer = np.where(turning, self.timer + 1, self.timer)
        error = _wrap(self.line_heading - self.heading)
        forward = np.where(turning, 0.0, forward)
        turn = np.where(turning, np.clip(p.pivot_gain * error, -p.pivot, p.pivot), turn)
        self.last_turn = np.where(turning, -self.side, self.last_turn)
        done = turning & ((np.abs(error) < p.aligned) | (self.timer >= p.turn_steps))
        self.mode = np.where(done, FOLLOW, self.mode)
        return forward, turn

    def _dead_reckon(self, wheels: np.ndarray) -> None:
        """Advance the estimated heading and position by one step of the commanded wheels."""
        turned = (wheels[:, 1] - wheels[:, 0]) * self.turn_rate
        middle = self.heading + 0.5 * turned
        advance = 0.5 * (wheels[:, 0] + wheels[:, 1]) * self.step_length
        self.position += advance[:, None] * np.column_stack([np.cos(middle), np.sin(middle)])
        self.heading += turned

    def __call__(self, observations: dict) -> dict:
        """PettingZoo observation dict -> action dict (row k of the state is ``rover_k``)."""
        if not observations:
            return {}
        size = len(next(iter(observations.values())))
        batch = np.zeros((self.n, size))
        rows = [int(agent.rsplit("_", 1)[1]) for agent in observations]
        batch[rows] = [observations[agent] for agent in observations]
        out = self.act(batch)
        return {agent: out[row].astype(np.float32) for agent, row in zip(observations, rows)}
