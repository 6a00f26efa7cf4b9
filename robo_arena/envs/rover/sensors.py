"""Sensors of rover_v0, computed for all rovers at once (numpy, SI units inside).

Facts from SPEC 9 (e-puck); the interpolation between the documented points and the light
model are ours.

* **Proximity ps0-ps7**: on the rim at -17, -46, -90, -151, +151, +90, +46, +17 degrees from
  forward (positive = left, so ps0 is front-right and ps7 front-left; the e-puck numbers them
  clockwise), each pointing outwards along its radius. Each is three rays (its axis and +-15
  degrees, an IR emitter's cone) against the walls, the boxes and the other rovers' bodies; the
  nearest hit ``d`` (m from the sensor) gives the raw reading, linear between the points

  ======  ====  ====  ===  ===  ==
  d (cm)  0     1     2    4    7
  raw     4095  1466  384  158  67
  ======  ====  ====  ===  ===  ==

  and 0 beyond 7 cm, divided by 4095. ``sensors="front6"`` keeps ps0, ps1, ps2, ps5, ps6, ps7
  (seed 002's six front sensors).
* **Ground gs0-gs2**: three downward sensors 3 cm ahead of the centre, at +1 cm (gs0, left),
  0 (gs1) and -1 cm (gs2, right) across the heading. Each reads the floor's reflectance at
  its point: 0 on the black line, 1 on the white floor, a linear ramp over the sensor's 4 mm
  spot across the line's edge (:meth:`~robo_arena.envs.rover.arena.Floor.reflectance`), so
  "low over the line, high off it", as on the e-puck. A geometric test, not physics.
* **Light**: one sensor on top of the robot (omnidirectional, like a photo-resistor looking
  up), reading ``1 / (1 + (d / LIGHT_HALF_DISTANCE)^2)`` for a lit beacon at distance ``d``
  and 0 when the beacon is unlit. The beacon stands above the boxes, so nothing blocks it.
"""

from __future__ import annotations

import numpy as np

from robo_arena.sim.raycast import ray_circle_distance

N_PROXIMITY = 8
N_GROUND = 3
PROXIMITY_ANGLES = np.deg2rad([-17.0, -46.0, -90.0, -151.0, 151.0, 90.0, 46.0, 17.0])  # ps0..ps7
FRONT6 = (0, 1, 2, 5, 6, 7)  # seed 002's six front sensors
PROXIMITY_RANGE = 0.07  # m, a reading of 0 from here on
PROXIMITY_CONE = np.deg2rad([-15.0, 0.0, 15.0])  # rays per sensor, relative to its axis
PROXIMITY_TABLE_DISTANCE = np.array([0.0, 0.01, 0.02, 0.04, 0.07])  # m
PROXIMITY_TABLE_RAW = np.array([4095.0, 1466.0, 384.0, 158.0, 67.0])
GROUND_FORWARD = 0.03  # m, ground sensors ahead of the robot's centre
GROUND_LATERAL = np.array([0.01, 0.0, -0.01])  # m, gs0 (left), gs1, gs2 (right); > 0 = left
LIGHT_HALF_DISTANCE = 0.25  # m, a lit beacon this far away reads 0.5


def proximity_response(distance: np.ndarray) -> np.ndarray:
    """Normalised proximity reading in [0, 1] at ``distance`` metres (0 from PROXIMITY_RANGE on)."""
    reading = np.interp(distance, PROXIMITY_TABLE_DISTANCE, PROXIMITY_TABLE_RAW / 4095.0)
    return np.where(distance < PROXIMITY_RANGE, reading, 0.0)


def proximity_distance(reading: np.ndarray) -> np.ndarray:
    """Inverse of :func:`proximity_response`: metres for a reading (PROXIMITY_RANGE for 0)."""
    raw = PROXIMITY_TABLE_RAW / 4095.0
    return np.interp(reading, raw[::-1], PROXIMITY_TABLE_DISTANCE[::-1], left=PROXIMITY_RANGE)


def rectangles(inner, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners (2, 1 + k) of the rectangle ``inner`` (column 0) and the ``boxes``
    (k, 4), each ``xmin, ymin, xmax, ymax``, in the layout :func:`cast_in_boxes` takes."""
    rows = np.vstack([np.asarray(inner, dtype=np.float64).reshape(1, 4), np.asarray(boxes, dtype=np.float64).reshape(-1, 4)])
    return rows[:, :2].T.copy(), rows[:, 2:].T.copy()


def cast_in_boxes(origins: np.ndarray, directions: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  max_range: float) -> np.ndarray:
    """(R,) distance along each unit ray to the nearest face: the inside of the rectangle in
    column 0 of ``lo``/``hi`` (:func:`rectangles`), which holds the rays, or the outside of one of
    the boxes in the other columns (0 for a ray that starts inside a box); ``max_range`` if
    nothing is nearer.

    The slab method, for rectangles whose sides are parallel to the axes, as the floor's walls and
    boxes are: the same distances as :func:`robo_arena.sim.raycast.cast_rays` on their edges (a
    test checks it), with a third of the numpy calls.
    """
    ox, oy = origins[:, 0:1], origins[:, 1:2]
    with np.errstate(divide="ignore", invalid="ignore"):
        ix, iy = 1.0 / directions[:, 0:1], 1.0 / directions[:, 1:2]  # +-inf for axis-parallel rays
        tx1, tx2 = (lo[0] - ox) * ix, (hi[0] - ox) * ix  # (R, 1 + k); NaN (0 * inf) is ignored by fmin/fmax
        ty1, ty2 = (lo[1] - oy) * iy, (hi[1] - oy) * iy
    near = np.fmax(np.fmin(tx1, tx2), np.fmin(ty1, ty2))
    far = np.fmin(np.fmax(tx1, tx2), np.fmax(ty1, ty2))
    near_box = np.maximum(near[:, 1:], 0.0)
    to_box = np.where(far[:, 1:] >= near_box, near_box, np.inf)
    nearest = np.minimum(far[:, 0], to_box.min(axis=1, initial=max_range))
    return np.minimum(nearest, max_range)


class ProximityRays:
    """The fixed ray fan of the 8 proximity sensors (24 rays per robot), cast for all robots
    against a walled floor ``inner`` = (xmin, ymin, xmax, ymax) with axis-aligned ``boxes`` (k, 4)."""

    def __init__(self, radius: float, inner, boxes: np.ndarray):
        self.radius = radius
        self.lo, self.hi = rectangles(inner, boxes)
        rim = np.repeat(PROXIMITY_ANGLES, len(PROXIMITY_CONE))  # each ray starts where its sensor sits
        ray = rim + np.tile(PROXIMITY_CONE, N_PROXIMITY)
        self.rim_points = radius * np.stack([np.cos(rim), np.sin(rim)])  # (2, 24) in the robot frame
        self.ray_directions = np.stack([np.cos(ray), np.sin(ray)])
        self.response_table = PROXIMITY_TABLE_RAW / 4095.0
        # A rover whose centre is farther than this from every face reads 0 on every sensor.
        self.reach = radius + PROXIMITY_RANGE
        self.inner_lo, self.inner_hi = self.lo[:, 0] + self.reach, self.hi[:, 0] - self.reach
        self.box_lo, self.box_hi = self.lo[:, 1:] - self.reach, self.hi[:, 1:] + self.reach

    def _anything_near(self, position: np.ndarray, sensed: np.ndarray) -> bool:
        """Whether some rover is within ``reach`` of a wall, a box or a sensed rover (else all read 0)."""
        if ((position < self.inner_lo) | (position > self.inner_hi)).any():
            return True
        x, y = position[:, 0:1], position[:, 1:2]
        if ((x > self.box_lo[0]) & (x < self.box_hi[0]) & (y > self.box_lo[1]) & (y < self.box_hi[1])).any():
            return True
        if len(position) > 1 and sensed.any():
            d2 = ((position[:, None, :] - position[None, sensed, :]) ** 2).sum(axis=2)  # (n, sensed)
            itself = np.eye(len(position), dtype=bool)[:, sensed]
            return bool(((d2 < (self.reach + self.radius) ** 2) & ~itself).any())
        return False

    def read(self, position: np.ndarray, heading: np.ndarray, sensed: np.ndarray) -> np.ndarray:
        """(n, 8) normalised readings against the walls, the boxes and the bodies of the rovers
        marked in ``sensed`` (n,)."""
        n = len(position)
        if not self._anything_near(position, sensed):
            return np.zeros((n, N_PROXIMITY))
        c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
        (rx, ry), (ux, uy) = self.rim_points, self.ray_directions
        origins = np.empty((n, len(rx), 2))
        origins[..., 0] = position[:, 0:1] + c * rx - s * ry
        origins[..., 1] = position[:, 1:2] + s * rx + c * ry
        directions = np.empty((n, len(rx), 2))
        directions[..., 0] = c * ux - s * uy
        directions[..., 1] = s * ux + c * uy
        origins, directions = origins.reshape(-1, 2), directions.reshape(-1, 2)
        distance = cast_in_boxes(origins, directions, self.lo, self.hi, PROXIMITY_RANGE)
        others = np.flatnonzero(sensed)
        if n > 1 and len(others):
            to_robot = ray_circle_distance(origins, directions, position[others], self.radius)
            owner = np.repeat(np.arange(n), len(rx))
            to_robot[owner[:, None] == others[None, :]] = np.inf  # a robot does not see itself
            distance = np.minimum(distance, to_robot.min(axis=1))
        # The nearest of a sensor's rays gives the largest reading (the response falls with distance).
        nearest = distance.reshape(n, N_PROXIMITY, len(PROXIMITY_CONE)).min(axis=2)
        reading = np.interp(nearest, PROXIMITY_TABLE_DISTANCE, self.response_table)
        return np.where(nearest < PROXIMITY_RANGE, reading, 0.0)


def ground_points(position: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(n, 3, 2) floor points under gs0, gs1, gs2."""
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    x = position[:, None, 0] + GROUND_FORWARD * c - GROUND_LATERAL * s
    y = position[:, None, 1] + GROUND_FORWARD * s + GROUND_LATERAL * c
    return np.stack([x, y], axis=-1)


def light_reading(position: np.ndarray, beacon: np.ndarray, lit: bool) -> np.ndarray:
    """(n,) light sensor readings of a beacon at ``beacon`` (2,)."""
    if not lit:
        return np.zeros(len(position))
    d2 = ((position - beacon) ** 2).sum(axis=1)
    return 1.0 / (1.0 + d2 / LIGHT_HALF_DISTANCE**2)
