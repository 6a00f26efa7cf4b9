"""A reconstruction of seed 000's A-Speedway: ``track="a_speedway"``.

Seed 000 (section 4) races on TORCS's A-Speedway, "a free-obstacle oval with a length of 1.9km
with no slopes" (its Fig. 5); its Figs. 6 and 9 show four curves, each with a steering peak and a
shift from 3rd to 2nd gear about the middle of the curve. TORCS's own track file
(``data/tracks/a-speedway/a-speedway.xml``, "Rectangle shaped SpeedWay", width 25 m) lays it out
as four 90 deg left turns of radius 100 m joined by straights of 250 m (start lane 150 m + 100 m),
140 m, 500 m, 140 m and 250 m (100 m + the 150 m before the line): 1,280 m of straights and
4 x 50 pi = 628.3 m of curves, 1,908.3 m a lap.

Our reconstruction keeps that rectangle, its width and three of its curves, and makes the
third curve (at the end of the 500 m back straight, where the car arrives fastest) tight:

* width 25 m and turns 1, 2 and 4 of radius 100 m, as TORCS's file;
* turn 3 of radius :data:`TIGHT_RADIUS` 40 m (ours): our car (grip 1.5) takes it at about
  ``sqrt(1.5 g R)`` = 24 m/s on the axis, far below the ~39 m/s the BBR driver reaches on the straight,
  so a driver must brake there (seed 000's car shifted down instead; ours has no engine
  braking), while a car that only lifts off slides into the outer wall;
* the lap keeps TORCS's length: the back straight grows by half the 94.2 m of arc turn 3 loses
  (500 -> 547.1 m), and the rectangle's closure then sets the straight after turn 3
  (140 -> 200 m) and the pit straight (500 -> 487.1 m), which together give back the rest;
* the start line is where TORCS's is, 250 m before turn 1, with 237.1 m of straight behind it
  for the grid (TORCS: 250 m); the banking of TORCS's file (5-10 deg) is dropped, as seed 000
  says the track has no slopes.

The loop is counter-clockwise and the start line heads +x at the origin.
"""

from __future__ import annotations

import functools
import math

from robo_arena.envs.race.tracks import Track, _Turtle

TORCS_LENGTH = 1280.0 + 4 * 100.0 * math.pi / 2  # m, TORCS's A-Speedway lap (its track file)
WIDTH = 25.0  # m, wall to wall (TORCS's file)
SPACING = 2.0  # m, target centreline sample spacing
RADIUS = 100.0  # m, turns 1, 2 and 4 (TORCS's file)
TIGHT_RADIUS = 40.0  # m, turn 3 (ours)
SIDE_STRAIGHT = 140.0  # m, between turns 1 and 2 (TORCS's file)
BACK_STRAIGHT = 500.0  # m, between turns 2 and 3 (TORCS's file; ours is longer, see _build)
FIRST_STRAIGHT = 250.0  # m, from the start line to turn 1 (TORCS's file)


def _build(tight_radius: float) -> Track:
    """The rectangle with turn 3 of ``tight_radius``. The back straight grows by half the arc
    length turn 3 loses; the closure then lengthens the straight after turn 3 and shortens the
    pit straight so that the straights gain exactly that loss: the lap keeps TORCS's length."""
    back = BACK_STRAIGHT + (RADIUS - tight_radius) * math.pi / 4
    bottom = back + tight_radius - RADIUS  # closure in x: the two long sides match
    down = RADIUS + SIDE_STRAIGHT - tight_radius  # closure in y: the two short sides match
    t = _Turtle(SPACING)
    t.straight(FIRST_STRAIGHT)
    t.arc(RADIUS, math.pi / 2)  # turn 1
    t.straight(SIDE_STRAIGHT)
    t.arc(RADIUS, math.pi / 2)  # turn 2
    t.straight(back)
    t.arc(tight_radius, math.pi / 2)  # turn 3, the tight one
    t.straight(down)
    t.arc(RADIUS, math.pi / 2)  # turn 4
    t.straight(bottom - FIRST_STRAIGHT)
    return Track("a_speedway", t.closed_points(), WIDTH)


@functools.lru_cache(maxsize=None)
def a_speedway() -> Track:
    """Seed 000's A-Speedway: TORCS's 1.9 km rectangle with a tight third curve (see the module)."""
    return _build(TIGHT_RADIUS)
