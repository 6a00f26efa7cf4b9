"""race_v0's ``damage_model="torcs"``: TORCS's rules (robo_arena/envs/race/damage.py), checked
against hand-computed values, and what they charge in a race: nothing for a clean lap or for
riding a wall, TORCS's impulse for a head-on hit."""

import math

import numpy as np
import pymunk
import pytest

from robo_arena import race_v0
from robo_arena.envs.race import damage
from robo_arena.envs.race.car_dynamics import CarSpec
from robo_arena.envs.race.damage import (
    barrier_damage,
    car_collision_impulse,
    car_damage,
    front_factor,
    moves_into,
    point_velocity,
    torcs_damage,
    wall_normal,
)
from robo_arena.sim.world import ROBOT, WALL, Contact
from tests.race_placing import place_car

# the walls' body: a shape holds its body weakly, so the tests keep it alive here
STATIC_BODY = pymunk.Body(body_type=pymunk.Body.STATIC)

COAST = np.array([[0.0, 0.0, 0.0, 0.0]])
MOMENT = 1200.0 * (4.5**2 + 1.9**2) / 12.0  # our car's yaw inertia: 2386 kg m^2


# ---------------------------------------------------------------- the rules, by hand
def test_barrier_damage_of_a_head_on_hit():
    # v . n = 30, |v| = 30: d = 30 * 30 / 30 = 30; 10 * 0.5 * 30**2 = 4500
    assert barrier_damage((30.0, 0.0), (1.0, 0.0)) == 4500
    assert barrier_damage((30.0, 0.0), (-1.0, 0.0)) == 4500  # even in the normal's sign


def test_barrier_damage_of_an_oblique_hit_is_truncated():
    # |v| = hypot(30, 12) = 32.311; d = 12 * 12 / 32.311 = 4.4567; 10 * 0.5 * d**2 = 99.31 -> 99
    assert barrier_damage((30.0, 12.0), (0.0, 1.0)) == 99


def test_barrier_damage_of_a_push_is_zero():
    # 40 m/s along the wall, 3 m/s into it: d = 9 / 40.11 = 0.224; 10 * 0.5 * d**2 = 0.25 -> 0
    assert barrier_damage((40.0, 3.0), (0.0, 1.0)) == 0
    assert barrier_damage((40.0, 0.3), (0.0, 1.0)) == 0


def test_barrier_damage_divides_by_at_least_one_metre_per_second():
    # |v| = 0.9 < 1: d = 0.81 / max(1, 0.9) = 0.81; 100 * 0.5 * 0.81**2 = 32.8 -> 32 (with
    # |v| itself it would be d = 0.9 and 40)
    assert barrier_damage((0.0, 0.9), (0.0, 1.0), k_damage=100.0) == 32
    assert barrier_damage((0.0, 0.9), (0.0, 1.0), k_damage=100.0, skill=0.5) == 16


def test_point_velocity_and_moves_into():
    assert point_velocity((10.0, 0.0), 2.0, (0.0, 1.0)) == (8.0, 0.0)
    assert point_velocity((10.0, 0.0), 2.0, (1.0, 0.0)) == (10.0, 2.0)
    assert moves_into((1.0, 0.5), (1.0, 0.0)) and not moves_into((-1.0, 5.0), (1.0, 0.0))
    assert not moves_into((0.0, 5.0), (1.0, 0.0))  # sliding along is not moving into


def test_car_collision_impulse_of_a_head_on_hit():
    # closing 20 m/s, levers r . n = 2.25 m (the noses), m = 1200 kg, I = 2386 kg m^2, e = 0.01:
    # (1 + e) 20 / (2 / 1200 + 2 * 2.25**2 / 2386) = 20.2 / 0.0059102 = 3417.84 N s
    j = car_collision_impulse(20.0, 2.25, 2.25, 1 / 1200, 1 / 1200, 1 / MOMENT, 1 / MOMENT, 0.01)
    assert j == pytest.approx(3417.84, abs=0.01)
    # TORCS's e = 1 doubles the (1 + e)
    j1 = car_collision_impulse(-20.0, 2.25, 2.25, 1 / 1200, 1 / 1200, 1 / MOMENT, 1 / MOMENT, 1.0)
    assert j1 == pytest.approx(3417.84 * 2 / 1.01, abs=0.01)


def test_front_factor_covers_sixty_degrees_either_side_of_the_nose():
    assert front_factor((2.25, 0.0)) == 1.5
    assert front_factor((1.0, 1.7)) == 1.5 and front_factor((1.0, -1.7)) == 1.5  # 59.5 degrees
    assert front_factor((1.0, 1.8)) == 1.0 and front_factor((1.0, -1.8)) == 1.0  # 60.9 degrees
    assert front_factor((-2.25, 0.0)) == 1.0


def test_car_damage_is_a_tenth_of_the_impulse_truncated():
    assert car_damage(3417.84, (2.25, 0.0)) == 512  # 0.1 * 3417.84 * 1.5 = 512.68
    assert car_damage(3417.84, (-2.25, 0.0)) == 341  # 0.1 * 3417.84 * 1.0 = 341.78
    assert car_damage(60.0, (2.25, 0.0)) == 9 and car_damage(6.0, (-2.25, 0.0)) == 0


def test_wall_normal_points_from_the_car_into_the_wall():
    segment = pymunk.Segment(STATIC_BODY, (0.0, 0.0), (10.0, 0.0), 0.1)
    assert wall_normal(segment, (5.0, 3.0)) == pytest.approx((0.0, -1.0))
    assert wall_normal(segment, (5.0, -3.0)) == pytest.approx((0.0, 1.0))


# ------------------------------------------------- the rules applied to a sub-step's contacts
def _car(x=0.0, y=0.0, angle=0.0):
    body = pymunk.Body(1200.0, MOMENT)
    body.position, body.angle = (x, y), angle
    return body


def _wall_contact(car, wall, points, normal=(0.0, 1.0)):
    return Contact(car, wall.body, ROBOT, WALL, 0.0, normal, tuple((p, p) for p in points), 0.0, (None, wall))


def test_each_corner_moving_into_the_wall_is_charged_once():
    car = _car()  # nose along +x, the wall 1 m to its left (y = 1)
    wall = pymunk.Segment(STATIC_BODY, (-50.0, 1.0), (50.0, 1.0), 0.1)
    index, alive = {car: 0}, np.array([True])
    v = np.array([[30.0, 12.0, 0.0]])  # 12 m/s into the wall: 99 a corner (above)
    left_corners = _wall_contact(car, wall, [(2.2, 0.95), (-2.2, 0.95)])
    assert torcs_damage([left_corners], index, [car], v, alive)[0] == 2 * 99
    # the front-left corner touching a second segment as well is charged once, the larger
    second = _wall_contact(car, wall, [(2.2, 0.95)])
    assert torcs_damage([left_corners, second], index, [car], v, alive)[0] == 2 * 99
    # turning fast to the right, the rear corner swings out of the wall: only the nose is charged
    # (rear point velocity: 12 + omega * (-2.2) < 0 for omega = 6)
    spinning = np.array([[30.0, 12.0, 6.0]])
    assert torcs_damage([left_corners], index, [car], spinning, alive)[0] == 99
    # moving away from the wall, or retired: nothing
    assert torcs_damage([left_corners], index, [car], np.array([[30.0, -12.0, 0.0]]), alive)[0] == 0
    assert torcs_damage([left_corners], index, [car], v, np.array([False]))[0] == 0


def test_a_corner_at_a_segment_end_is_charged_by_the_wall_normal():
    """Where a corner passes the end of a wall segment pymunk's normal turns along the wall;
    the charge still follows the segment's own normal (TORCS's barrier normal)."""
    car = _car()
    wall = pymunk.Segment(STATIC_BODY, (2.3, 1.0), (50.0, 1.0), 0.1)
    at_the_end = _wall_contact(car, wall, [(2.2, 0.95)], normal=(1.0, 0.0))
    v = np.array([[30.0, 12.0, 0.0]])
    assert barrier_damage((30.0, 12.0), (1.0, 0.0)) == 3879  # what the arbiter's normal would charge
    assert torcs_damage([at_the_end], {car: 0}, [car], v, np.array([True]))[0] == 99


def test_a_car_car_hit_charges_each_car_at_its_contact_point():
    a, b = _car(0.0), _car(4.5, angle=math.pi)  # nose to nose
    faces = (((2.25, 0.9), (2.25, 0.9)), ((2.25, -0.9), (2.25, -0.9)))  # the noses' corners
    hit = Contact(a, b, ROBOT, ROBOT, 0.0, (1.0, 0.0), faces, 0.01, (None, None))
    velocities = np.array([[10.0, 0.0, 0.0], [-10.0, 0.0, 0.0]])
    charged = torcs_damage([hit], {a: 0, b: 1}, [a, b], velocities, np.array([True, True]))
    assert charged.tolist() == [512.0, 512.0]  # both noses: 1.5 x 341.78
    # hit in the back by the other's nose: 341 for the struck car, 512 for the other
    a.angle = math.pi
    charged = torcs_damage([hit], {a: 0, b: 1}, [a, b], velocities, np.array([True, True]))
    assert charged.tolist() == [341.0, 512.0]
    apart = torcs_damage([hit], {a: 0, b: 1}, [a, b], -velocities, np.array([True, True]))
    assert apart.tolist() == [0.0, 0.0]


# ------------------------------------------------------------------------ in a race
def _env(damage_model, n_cars):
    env = race_v0.parallel_env(n_cars=n_cars, track="a_speedway", crash="damage", damage_model=damage_model,
                               max_laps=1)
    env.reset(seed=0)
    return env


def test_a_head_on_hit_costs_torcs_impulse():
    """Two cars nose to nose on the start straight, 0.1 m apart, each at 10 m/s: one hit at a
    closing speed of 20 m/s costs each int(0.1 x 1.5 x 3417.8) = 512 (within 1 %: the speed the
    cars lose coasting in the sub-step, and where on the noses the contact points lie)."""
    env = _env("torcs", 2)
    place_car(env, 0, 100.0, speed=10.0)
    place_car(env, 1, 104.6, heading_offset=math.pi, speed=10.0)
    expected = int(0.1 * 1.5 * car_collision_impulse(20.0, 2.25, 2.25, 1 / 1200, 1 / 1200, 1 / MOMENT,
                                                     1 / MOMENT, 0.01))
    assert CarSpec().moment == pytest.approx(MOMENT) and expected == 512
    first = env.sim.step(np.repeat(COAST, 2, axis=0))
    assert first.contact.all()
    assert env.sim.damage == pytest.approx([expected, expected], rel=0.01)
    for _ in range(20):  # the cars stop against each other: no further charge
        env.sim.step(np.repeat(COAST, 2, axis=0))
    assert env.sim.damage == pytest.approx([expected, expected], rel=0.01)


@pytest.mark.parametrize("damage_model, free", [("torcs", True), ("impulse", False)])
def test_riding_a_curved_wall_costs_nothing_per_step(damage_model, free):
    """A car at 45 m/s along the outer wall of turn 1 (radius 112.5 m), flat out and steering
    straight, so the wall carries all of the 18 m/s^2 that hold it in the curve: in contact at
    every step for 25 steps; under "torcs" not one point, under "impulse" hundreds a step."""
    env = _env(damage_model, 1)
    place_car(env, 0, 265.0, lateral=-11.40, speed=45.0)
    sim, charges = env.sim, []
    for _ in range(25):
        before = float(sim.damage[0])
        events = sim.step(np.array([[0.0, 1.0, 0.0, 0.0]]))
        assert events.contact[0] and sim.alive[0]
        charges.append(float(sim.damage[0]) - before)
    assert float(np.hypot(*sim.velocity[0])) > 40.0  # still riding, not stopped
    if free:
        assert charges == [0.0] * 25
    else:
        assert min(charges[1:]) > 0.0 and sum(charges) > 2000.0


def test_the_rule_reads_the_velocities_set_before_the_sub_step(monkeypatch):
    """The approach speed is the one pymunk solved from: a spy on the damage rule sees, for the
    first sub-step of the head-on hit, the cars' 10 m/s towards each other (not the ~0 after)."""
    seen = []
    original = damage.torcs_damage

    def spy(contacts, body_index, bodies, velocities, alive):
        seen.append(velocities.copy())
        return original(contacts, body_index, bodies, velocities, alive)

    monkeypatch.setattr("robo_arena.envs.race.simulation.torcs_damage", spy)
    env = _env("torcs", 2)
    place_car(env, 0, 100.0, speed=10.0)
    place_car(env, 1, 104.6, heading_offset=math.pi, speed=10.0)
    env.sim.step(np.repeat(COAST, 2, axis=0))
    speeds = np.hypot(seen[0][:, 0], seen[0][:, 1])
    assert speeds == pytest.approx([10.0, 10.0], rel=0.01)
    assert float(np.hypot(*env.sim.velocity[0])) < 1.0
