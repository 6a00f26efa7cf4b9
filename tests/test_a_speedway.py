"""Seed 000's A-Speedway reconstruction (``track="a_speedway"``): TORCS's rectangle with a
tight third curve that the BBR driver has to brake for."""

import math

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.envs.race import a_speedway as speedway
from robo_arena.envs.race.heuristic import RaceBBR

T3_START = (speedway.FIRST_STRAIGHT + 2 * speedway.RADIUS * math.pi / 2 + speedway.SIDE_STRAIGHT
            + speedway.BACK_STRAIGHT + (speedway.RADIUS - speedway.TIGHT_RADIUS) * math.pi / 4)
T3_END = T3_START + speedway.TIGHT_RADIUS * math.pi / 2
BRAKING_ZONE = (T3_START - 150.0, T3_END)  # m of race distance: the approach to turn 3 and turn 3


def test_speedway_has_torcs_length_width_and_four_left_curves():
    track = speedway.a_speedway()
    assert track.width == 25.0
    assert abs(track.length - speedway.TORCS_LENGTH) < 0.05  # 1,908.3 m, TORCS's lap (the arcs sampled as chords)
    assert abs(speedway.TORCS_LENGTH - 1908.32) < 0.01
    np.testing.assert_array_equal(track.centreline[0], [0.0, 0.0])
    # four curves: runs of vertices with curvature, all left turns, one of them tight
    curved = np.abs(track.curvature) > 1e-6
    starts = np.flatnonzero(curved & ~np.roll(curved, 1))
    assert len(starts) == 4
    radii = sorted({round(1.0 / float(np.max(np.abs(track.curvature[s:s + 5])))) for s in starts})
    assert radii == [40, 100]
    assert (track.curvature[curved] > 0).all()
    # turn 3 is where the test's braking zone says it is
    s3 = track.cumulative[starts[2]]
    assert abs(s3 - T3_START) < speedway.SPACING


def _drive(brake_allowed) -> dict:
    """The BBR driver alone on the speedway (a wall contact destroys the car); its brake is
    zeroed wherever ``brake_allowed(race_distance)`` is False. Returns the car's last info and
    the race distances where it braked."""
    env = race_v0.parallel_env(n_cars=1, track="a_speedway", crash="destroy", max_laps=1, max_steps=3000)
    observations, infos = env.reset(seed=0)
    driver = RaceBBR.for_env(env)
    info, braked = infos["car_0"], []
    while env.agents:
        action = driver(observations)["car_0"]
        if not brake_allowed(info["race_distance"]):
            action[2] = 0.0
        if action[2] > 0.0:
            braked.append(info["race_distance"])
        observations, _, _, _, infos = env.step({"car_0": action})
        info = infos["car_0"]
    return dict(info, braked=np.array(braked))


def _in_zone(s: float) -> bool:
    return BRAKING_ZONE[0] <= s <= BRAKING_ZONE[1]


def test_bbr_finishes_cleanly_and_brakes_for_the_tight_curve():
    result = _drive(lambda s: True)
    assert result["finished"] and not result["crashed"]
    assert any(_in_zone(s) for s in result["braked"])


def test_bbr_finishes_with_brakes_only_in_the_tight_curve():
    result = _drive(_in_zone)
    assert result["finished"] and not result["crashed"]


@pytest.mark.parametrize("brake_allowed", [lambda s: False, lambda s: not _in_zone(s)], ids=["never", "not-in-turn-3"])
def test_bbr_without_braking_for_the_tight_curve_hits_its_wall(brake_allowed):
    result = _drive(brake_allowed)
    assert result["crashed"] and not result["finished"]
    assert T3_START <= result["race_distance"] <= T3_END + 20.0  # in turn 3 (or sliding out of it)
