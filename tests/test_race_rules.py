"""Crash modes, car collisions, rewards, gearboxes and starts of race_v0."""

import math

import numpy as np
import pytest

from robo_arena import race_v0
from tests.race_placing import place_car

COAST = np.array([0.0, 0.0, 0.0])


@pytest.mark.parametrize("car_collisions", [True, False])
def test_rear_end_collision_destroys_both_cars_only_when_cars_collide(car_collisions):
    env = race_v0.parallel_env(n_cars=2, car_collisions=car_collisions)
    env.reset(seed=0)
    place_car(env, 0, 30.0)  # parked on the main straight
    place_car(env, 1, 10.0, speed=20.0)  # closing in from behind on the same line
    for _ in range(40):
        if not env.agents:
            break
        _, _, terminations, _, infos = env.step({agent: COAST for agent in env.agents})
    crashed = env.sim.crashed
    if car_collisions:
        assert crashed.all()
    else:
        assert not crashed.any() and env.sim.position[1, 0] > env.sim.position[0, 0]  # drove through


def test_damage_mode_accumulates_and_removes_at_max_damage():
    env = race_v0.parallel_env(n_cars=1, crash="damage", max_damage=1500.0)
    env.reset(seed=0)
    place_car(env, 0, 10.0, heading_offset=math.pi / 2, speed=12.0)  # into the left wall
    for _ in range(10):
        env.step({"car_0": COAST})
    first_hit = env.sim.damage[0]
    assert 0 < first_hit < 1500 and not env.sim.crashed[0]
    assert "car_0" in env.agents
    for _ in range(50):  # hit it again, harder, until the car is removed
        place_car(env, 0, 10.0, heading_offset=math.pi / 2, speed=25.0)
        for _ in range(6):
            _, _, terminations, _, infos = env.step({"car_0": COAST})
            if terminations["car_0"]:
                break
        if terminations["car_0"]:
            break
    assert infos["car_0"]["crashed"] and infos["car_0"]["damage"] >= 1500.0
    assert infos["car_0"]["clean_laps"] == 0


def test_progress_reward_is_metres_along_the_track():
    env = race_v0.parallel_env(n_cars=1, progress_scale=1.0)
    env.reset(seed=0)
    body = env.sim.bodies[0]
    body.velocity = (10.0 * math.cos(body.angle), 10.0 * math.sin(body.angle))  # rolling at 10 m/s
    total = 0.0
    for _ in range(20):
        _, rewards, _, _, infos = env.step({"car_0": COAST})
        total += rewards["car_0"]
    assert total == pytest.approx(infos["car_0"]["distance"], abs=1e-9)
    assert 9.0 < total < 10.0  # 20 steps of 0.05 s at just under 10 m/s


def test_kth_reward_values():
    env = race_v0.parallel_env(n_cars=1, reward="kth", kth_ratio=0.1)
    env.reset(seed=0)
    place_car(env, 0, 20.0)
    _, rewards, *_ = env.step({"car_0": COAST})
    assert rewards["car_0"] == 1.0  # on the axis: 5 m - 0.95 m from the walls
    place_car(env, 0, 20.0, lateral=3.0)  # 1.05 m gap to the left wall
    _, rewards, *_ = env.step({"car_0": COAST})
    assert rewards["car_0"] == pytest.approx(-0.5)
    place_car(env, 0, 20.0, heading_offset=math.pi / 2, speed=10.0)
    while env.agents:
        _, rewards, terminations, _, _ = env.step({"car_0": COAST})
    assert terminations["car_0"] and rewards["car_0"] == pytest.approx(-10.0)


def test_progress_reward_crash_penalty():
    env = race_v0.parallel_env(n_cars=1, crash_penalty=10.0)
    env.reset(seed=0)
    place_car(env, 0, 20.0, heading_offset=math.pi / 2, speed=10.0)
    while env.agents:
        _, rewards, terminations, _, infos = env.step({"car_0": COAST})
    assert terminations["car_0"] and infos["car_0"]["crashed"]
    assert -10.0 - 0.1 < rewards["car_0"] < -10.0 + 0.1  # penalty plus at most a metre of progress


def test_discrete_steering_directions():
    headings = {}
    for steer in (1, 2):  # 1 = right, 2 = left
        env = race_v0.parallel_env(n_cars=1, action_type="discrete")
        env.reset(seed=0)
        for _ in range(8):
            env.step({"car_0": np.array([steer, 1])})
        assert env.agents == ["car_0"]
        headings[steer] = env.sim.heading[0] - env.sim.track.start_heading
    assert headings[1] < -0.05 and headings[2] > 0.05


def test_manual_reverse_gear_drives_backwards():
    env = race_v0.parallel_env(n_cars=1, gearbox="manual")
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, infos = env.step({"car_0": np.array([0.0, 1.0, 0.0, -1.0])})
    forward, _ = env.sim.car_frame_speeds()
    assert forward[0] < -1.0 and infos["car_0"]["distance"] < -1.0
    assert env.sim.gear[0] == -1


def test_automatic_gearbox_shifts_up():
    env = race_v0.parallel_env(n_cars=1, track="oval")
    observations, _ = env.reset(seed=0)
    gears = []
    for _ in range(150):
        observations, *_ = env.step({"car_0": np.array([0.0, 1.0, 0.0])})
        gears.append(round(observations["car_0"][23] * 6))
    assert gears[0] == 1 and max(gears) >= 4 and all(np.diff(gears) >= 0)


@pytest.mark.parametrize("start", ["grid", "spread"])
def test_starts_place_every_car_inside_the_track_apart(start):
    env = race_v0.parallel_env(n_cars=16, start=start)
    env.reset(seed=2)
    sim = env.sim
    assert np.all(np.abs(sim.projection.lateral) < sim.track.width / 2 - 0.95)
    gaps = np.hypot(*(sim.position[:, None] - sim.position[None, :]).transpose(2, 0, 1))
    assert gaps[~np.eye(16, dtype=bool)].min() > 4.6  # no two cars overlap
    if start == "grid":
        assert np.all(sim.s > sim.track.length - 80)  # all behind the start line
