"""Sensors of predator_prey_v0, computed for all robots at once (numpy, SI units inside).

* **IR proximity** (Khepera layout, SPEC 9): 8 sensors on the rim at 68, 43, 13, -13, -43,
  -68, -158, 158 degrees (positive = left of the heading), pointing at 90, 45, 10, -10, -45,
  -90, -170, 170 degrees. Each is three rays (its axis and +-15 degrees, an IR emitter's cone)
  against walls, boxes and the other robots' bodies; the nearest hit ``d`` gives the reading
  ``IR_RESPONSE(d)``: 1023 at contact falling to 0 at 5 cm (SPEC 9), normalised to [0, 1].
  The curve between the two is ours (the Khepera's is steep and saturates near contact):

  ======  ====  ====  ====  ====  ====  ====  ====  ====
  d (mm)  0     5     10    15    20    30    40    50
  raw     1023  1000  750   520   330   130   40    0
  ======  ====  ====  ====  ====  ====  ====  ====  ====

  linear in between. So seed 004's collision threshold (max IR >= 1000/1023, Eq. 5) means
  "within 5 mm of something".
* **Rod camera**: a 1-D camera of 10 pixels over ``fov`` radians (36 degrees by default, the
  field of view of the Khepera's K213 linear vision turret), pixel 0 at the left edge. It sees
  the opponents' rods, which are taller than the obstacles (seed 004 4.2): no occlusion and no
  distance, only the bearing: pixel ``k`` is 1 when an opponent's centre lies at a bearing in
  ``(fov/2 - (k + 1) fov/10, fov/2 - k fov/10]``. A rod is a point, so its image has no width
  (a width would tell the distance).
* **Ambient light** (``light_sensors=True``, seed 004 setup B): 8 sensors at the IR
  positions and directions. Each opponent carries a lamp at its centre; a sensor reads
  ``sum over lamps of max(cos a, 0) / (1 + (d / LIGHT_HALF_DISTANCE)^2)``, clipped to [0, 1],
  where ``d`` is the sensor-lamp distance and ``a`` the angle between the sensor's axis and the
  lamp. Walls and boxes block a lamp (the line from the sensor to it is ray-cast); robots do not
  (the lamps sit on top of the robots).
"""

from __future__ import annotations

import numpy as np

from robo_arena.envs.predator_prey import kernels
from robo_arena.sim import compiled
from robo_arena.sim.raycast import EPS_T, cast_rays, ray_circle_distance, segment_table
from robo_arena.sim.robot_kernels import interp_slopes

N_IR = 8
N_PIXELS = 10
N_LIGHT = 8
CENTRE_PIXELS = (4, 5)  # the "central front" pixels of seed 004 (its 4th and 5th, counted from 0)
SENSOR_POSITION_ANGLES = np.deg2rad([68.0, 43.0, 13.0, -13.0, -43.0, -68.0, -158.0, 158.0])
SENSOR_DIRECTIONS = np.deg2rad([90.0, 45.0, 10.0, -10.0, -45.0, -90.0, -170.0, 170.0])
IR_RANGE = 0.05  # m, a reading of 0 from here on
IR_CONE = np.deg2rad([-15.0, 0.0, 15.0])  # rays per IR sensor, relative to its axis
IR_TABLE_DISTANCE = np.array([0.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0]) * 1e-3  # m
IR_TABLE_RAW = np.array([1023.0, 1000.0, 750.0, 520.0, 330.0, 130.0, 40.0, 0.0])
IR_COLLISION = 1000.0 / 1023.0  # seed 004 Eq. 5: max(IR) at or above this counts as touching
LIGHT_HALF_DISTANCE = 0.1  # m, a lamp straight ahead at this distance reads 0.5
_IR_TABLE_VALUE = IR_TABLE_RAW / 1023.0
_IR_TABLE_SLOPES = interp_slopes(IR_TABLE_DISTANCE, _IR_TABLE_VALUE)
_U_HALF = 0.5 + 1e-9  # raycast's segment parameter tolerance, as its kernel rows use it


def ir_response(distance: np.ndarray) -> np.ndarray:
    """Normalised IR reading in [0, 1] at ``distance`` metres (0 beyond IR_RANGE)."""
    return np.interp(distance, IR_TABLE_DISTANCE, _IR_TABLE_VALUE, right=0.0)


def sensor_origins(position: np.ndarray, heading: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 8, 2) sensor positions on the rim and (n, 8) world angles of their axes."""
    angle = heading[:, None] + SENSOR_POSITION_ANGLES
    origins = position[:, None, :] + radius * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    return origins, heading[:, None] + SENSOR_DIRECTIONS


def ir_readings(
    position: np.ndarray, heading: np.ndarray, sensed: np.ndarray, radius: float,
    seg_a: np.ndarray, seg_b: np.ndarray,
) -> np.ndarray:
    """(n, 8) normalised IR readings; ``sensed`` (n,) marks the bodies other robots can see."""
    return sense(position, heading, sensed, None, radius, seg_a, seg_b)[0]


def sense(
    position: np.ndarray, heading: np.ndarray, sensed: np.ndarray, lamps: np.ndarray | None, radius: float,
    seg_a: np.ndarray, seg_b: np.ndarray, walls=None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """IR readings (n, 8) and, when ``lamps`` (n, n) marks the lamps robot i senses, light
    readings (n, 8) (else None), with one ray cast for both.

    ``walls`` is :func:`robo_arena.sim.raycast.segment_table` of ``seg_a, seg_b`` where the
    caller keeps one (it is built here otherwise). With the compiled kernels on, the IR
    readings come from :func:`robo_arena.envs.predator_prey.kernels.ir_kernel` (the same
    floats) and only the lamps' rays are cast here.
    """
    if walls is None:
        walls = segment_table(seg_a, seg_b)
    if compiled.enabled():
        state = np.empty((len(position), 3))
        state[:, 0] = heading
        state[:, 1:3] = position
        ir = compiled_ir(state, np.asarray(sensed, dtype=bool), radius, walls)
        if lamps is None:
            return ir, None
        return ir, lamp_light(position, heading, lamps, radius, seg_a, seg_b, walls)
    return _numpy_sense(position, heading, sensed, lamps, radius, seg_a, seg_b, walls)


def compiled_ir(state: np.ndarray, sensed: np.ndarray, radius: float, walls) -> np.ndarray:
    """(n, 8) IR readings by :func:`~robo_arena.envs.predator_prey.kernels.ir_kernel` for robots
    with rows ``heading, x, y, ...`` of ``state``, the walls and boxes of ``walls``
    (:func:`robo_arena.sim.raycast.segment_table`)."""
    ir = np.empty((state.shape[0], N_IR))
    kernels.ir_kernel(state, sensed, radius, radius * radius, SENSOR_POSITION_ANGLES, SENSOR_DIRECTIONS, IR_CONE,
                      walls.full, IR_RANGE, EPS_T, _U_HALF, IR_TABLE_DISTANCE, _IR_TABLE_VALUE, _IR_TABLE_SLOPES, ir)
    return ir


def compiled_observation(state: np.ndarray, alive: np.ndarray, opponents: np.ndarray, radius: float, walls,
                         fov: float, obs: np.ndarray) -> np.ndarray:
    """The IR readings (n, 8) of :func:`compiled_ir` (the ``alive`` robots sensed), returned and
    written into ``obs[:, :8]`` (float32), and the rod camera images of the opponents each robot
    sees (``opponents & alive``, :func:`rod_camera`) into ``obs[:, 8:18]``: one kernel call."""
    ir = np.empty((state.shape[0], N_IR))
    kernels.sense_kernel(state, alive, opponents, radius, radius * radius, SENSOR_POSITION_ANGLES, SENSOR_DIRECTIONS,
                         IR_CONE, walls.full, IR_RANGE, EPS_T, _U_HALF, IR_TABLE_DISTANCE, _IR_TABLE_VALUE,
                         _IR_TABLE_SLOPES, 0.5 * fov, fov / N_PIXELS, N_PIXELS, ir, obs)
    return ir


def lamp_light(position, heading, lamps, radius, seg_a, seg_b, walls) -> np.ndarray:
    """(n, 8) light readings of the lamps ``lamps`` (n, n) marks (see :func:`sense`): the lamps'
    rays of :func:`sense`'s numpy path cast on their own, against ``walls``
    (:func:`robo_arena.sim.raycast.segment_table` of ``seg_a, seg_b``); one call of
    :func:`~robo_arena.envs.predator_prey.kernels.light_kernel` where the kernels are on."""
    n = len(position)
    if compiled.enabled():
        state = np.empty((n, 3))
        state[:, 0] = heading
        state[:, 1:3] = position
        light = np.empty((n, N_LIGHT))
        kernels.light_kernel(state, np.asarray(lamps, dtype=bool), radius, SENSOR_POSITION_ANGLES, SENSOR_DIRECTIONS,
                             walls.full, IR_RANGE, EPS_T, _U_HALF, LIGHT_HALF_DISTANCE, light)
        return light
    origins, axes = sensor_origins(position, heading, radius)
    rows, cosine, lit, lamp_o, lamp_d, lamp_distance = _lamp_rays(position, origins, axes, lamps)
    readings = np.zeros((n, N_LIGHT))
    if len(lamp_o):
        max_range = max(IR_RANGE, float(lamp_distance.max()) + 1e-6)
        distance, _ = cast_rays(lamp_o, lamp_d, seg_a, seg_b, max_range, table=walls)
        _add_light(readings, rows, cosine, lit, distance, lamp_distance)
    return np.minimum(readings, 1.0)


def _add_light(readings, rows, cosine, lit, distance, lamp_distance) -> None:
    """Add each lit sensor-lamp pair whose ray reaches the lamp (``distance`` >= the lamp's)."""
    visible = distance >= lamp_distance - 1e-9
    value = np.zeros(cosine.shape)
    value[lit] = np.where(visible, cosine[lit] / (1.0 + (lamp_distance / LIGHT_HALF_DISTANCE) ** 2), 0.0)
    np.add.at(readings, rows, value)


def _numpy_sense(position, heading, sensed, lamps, radius, seg_a, seg_b, walls):
    """:func:`sense` in numpy: the IR and lamp rays cast together (the reference of the kernel)."""
    n = len(position)
    origins, axes = sensor_origins(position, heading, radius)
    angles = axes[:, :, None] + IR_CONE  # (n, 8, 3)
    rays_o = np.repeat(origins, len(IR_CONE), axis=1).reshape(-1, 2)
    rays_d = np.stack([np.cos(angles), np.sin(angles)], axis=-1).reshape(-1, 2)
    n_ir = len(rays_o)
    light = None if lamps is None else _lamp_rays(position, origins, axes, lamps)
    if light is not None and len(light[3]):
        cast_o = np.concatenate([rays_o, light[3]])
        cast_d = np.concatenate([rays_d, light[4]])
        max_range = max(IR_RANGE, float(light[5].max()) + 1e-6)
    else:
        cast_o, cast_d, max_range = rays_o, rays_d, IR_RANGE
    distance, _ = cast_rays(cast_o, cast_d, seg_a, seg_b, max_range, table=walls)
    ir_distance = distance[:n_ir]
    others = np.flatnonzero(sensed)
    if n > 1 and len(others):
        to_robot = ray_circle_distance(rays_o, rays_d, position[others], radius)  # (n*24, k)
        owner = np.repeat(np.arange(n), N_IR * len(IR_CONE))
        to_robot[owner[:, None] == others[None, :]] = np.inf  # a robot does not see itself
        ir_distance = np.minimum(ir_distance, to_robot.min(axis=1))
    ir = ir_response(ir_distance.reshape(n, N_IR, len(IR_CONE))).max(axis=2)
    if light is None:
        return ir, None
    rows, cosine, lit, _, _, lamp_distance = light
    readings = np.zeros((n, N_LIGHT))
    if len(rows):
        _add_light(readings, rows, cosine, lit, distance[n_ir:], lamp_distance)
    return ir, np.minimum(readings, 1.0)


def _lamp_rays(position, origins, axes, lamps):
    """Rays from each light sensor to each lamp in front of it (cosine > 0)."""
    rows, cols = np.nonzero(lamps)  # robot rows sense the lamp on robot cols
    o = origins[rows]  # (P, 8, 2)
    to_lamp = position[cols][:, None, :] - o
    distance = np.hypot(to_lamp[..., 0], to_lamp[..., 1])
    unit = to_lamp / np.maximum(distance, 1e-12)[..., None]
    axis = np.stack([np.cos(axes[rows]), np.sin(axes[rows])], axis=-1)
    cosine = np.maximum((unit * axis).sum(axis=-1), 0.0)
    lit = cosine > 0.0
    return rows, cosine, lit, o[lit], unit[lit], distance[lit]


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def bearings(position: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(n, n) bearing of robot j seen from robot i, radians in [-pi, pi), > 0 to the left."""
    offset = position[None, :, :] - position[:, None, :]
    return wrap_angle(np.arctan2(offset[..., 1], offset[..., 0]) - heading[:, None])


def rod_pixel_index(bearing: np.ndarray, fov: float) -> np.ndarray:
    """Pixel (0-9, 0 = left edge) in which a rod at ``bearing`` appears, -1 outside the view."""
    half = 0.5 * fov
    k = np.floor((half - bearing) / (fov / N_PIXELS)).astype(np.int64)
    inside = (bearing <= half) & (bearing > -half)
    return np.where(inside, np.clip(k, 0, N_PIXELS - 1), -1)


def rod_camera(bearing: np.ndarray, opponent: np.ndarray, fov: float) -> np.ndarray:
    """(n, 10) binary images; ``opponent`` (n, n) marks which robots' rods robot i can see."""
    pixel = rod_pixel_index(bearing, fov)
    image = np.zeros((len(bearing), N_PIXELS))
    rows, cols = np.nonzero(opponent & (pixel >= 0))
    image[rows, pixel[rows, cols]] = 1.0
    return image


def light_readings(
    position: np.ndarray, heading: np.ndarray, opponent: np.ndarray, radius: float,
    seg_a: np.ndarray, seg_b: np.ndarray,
) -> np.ndarray:
    """(n, 8) ambient-light readings of the lamps carried by each robot's opponents."""
    return sense(position, heading, np.zeros(len(position), bool), opponent, radius, seg_a, seg_b)[1]
