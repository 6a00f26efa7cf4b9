"""A reconstruction of seed 003's training ground: ``track="kth_circuit"``.

Seed 003 says only that the cars run "in a small racing circuit surrounded with walls" (section
1.2) and that "the training ground with U-curved requires a sharp turn" (section 6.2); its aerial
views (figures 3.1, 3.2) are not in the extracted text. Every dimension below is therefore ours,
chosen for the kinematic car (4.5 m x 1.9 m, ``max_speed`` 15 m/s, 5 deg of heading a step at
20 Hz, so its tightest circle at speed v has radius v / 1.75 s^-1) and for the 8 m lasers:

* width 10 m: a centred car's side lasers read 5 m (inside their 8 m range) and its sides are
  4.05 m from the walls, outside the ``kth`` reward's 2.5 m safe distance;
* the U-curve: a 180 deg left turn of centreline radius 7 m (the smallest a 10 m wide track
  allows is 6 m), the only curve the car cannot take on the axis at full speed (it needs
  v <= 7 x 1.75 = 12.2 m/s there, or a wider line);
* the U-curve is the third feature after the start line: a 40 m straight, a 90 deg left curve
  of radius 15 m (takes any speed up to 26 m/s), a 45 m straight, then the U;
* after it: 15 m, a 90 deg right curve of radius 10 m, a 70 m back straight and two 90 deg left
  curves of radius 15 m (5 m apart) onto the 79 m main straight; the start line is 39 m into
  it, so a grid of 10 cars (42 m) stands on the straight and the last curve's exit.

The loop is counter-clockwise, about 322 m a lap, and the start line heads +x at the origin.
"""

from __future__ import annotations

import functools
import math

from robo_arena.envs.race.tracks import Track, _Turtle

WIDTH = 10.0  # m, wall to wall
SPACING = 1.0  # m, target centreline sample spacing
U_CURVE_RADIUS = 7.0  # m, centreline radius of the 180 deg U-curve
U_CURVE_S = 40.0 + 15.0 * math.pi / 2 + 45.0  # m, from the start line to the U-curve's entry
STRAIGHT_BEFORE_LINE = 39.0  # m of main straight behind the start line


@functools.lru_cache(maxsize=None)
def kth_circuit() -> Track:
    """Seed 003's small walled circuit with a U-curve (dimensions ours; see the module)."""
    t = _Turtle(SPACING)
    t.straight(40.0)
    t.arc(15.0, math.pi / 2)
    t.straight(45.0)
    t.arc(U_CURVE_RADIUS, math.pi)  # the U-curve
    t.straight(15.0)
    t.arc(10.0, -math.pi / 2)
    t.straight(70.0)
    t.arc(15.0, math.pi / 2)
    t.straight(5.0)
    t.arc(15.0, math.pi / 2)
    t.straight(STRAIGHT_BEFORE_LINE)
    return Track("kth_circuit", t.closed_points(), WIDTH)
