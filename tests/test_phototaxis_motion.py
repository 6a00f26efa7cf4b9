"""Motion, blocking and seed 001 Eq. 2: kinematic steps, stuck robots, robots in each other's
way, fitness and rewards."""

import numpy as np
import pytest

from robo_arena import phototaxis_v0
from robo_arena.sim import drive
from robo_arena.sim.drive import KHEPERA

R = KHEPERA.radius
STEP = 0.016  # m, one step at 0.08 m/s for 0.2 s


def _env(start, light=(0.9, 0.7), **kwargs):
    env = phototaxis_v0.parallel_env(**dict(dict(n_obstacles=0, n_robots=len(start)), **kwargs))
    env.reset(seed=0, options={"start": start, "light": light})
    return env


def test_angle_action_turns_then_moves_a_constant_step():
    env = _env({"robot_0": (0.5, 0.4, 0.0)})
    env.step({"robot_0": np.array([0.5])})  # half of the 90 degree maximum: 45 degrees left
    np.testing.assert_allclose(env.sim.heading, [np.pi / 4])
    np.testing.assert_allclose(env.sim.position[0], [0.5 + STEP / np.sqrt(2), 0.4 + STEP / np.sqrt(2)])
    env.step({"robot_0": np.array([0.0])})
    np.testing.assert_allclose(env.sim.position[0], [0.5 + 2 * STEP / np.sqrt(2), 0.4 + 2 * STEP / np.sqrt(2)])


def test_wheel_action_follows_the_differential_drive_arc():
    env = _env({"robot_0": (0.5, 0.4, 0.3)}, action_type="wheels")
    command = np.array([[0.2, 0.9]])
    expected, heading = drive.integrate_pose(np.array([[0.5, 0.4]]), np.array([0.3]),
                                             *drive.wheel_speeds(command, KHEPERA.max_wheel_speed), KHEPERA.axle, 0.2)
    env.step({"robot_0": command[0]})
    np.testing.assert_allclose(env.sim.position, expected, atol=1e-12)
    np.testing.assert_allclose(env.sim.heading, heading, atol=1e-12)
    env.step({"robot_0": np.array([-1.0, 1.0])})  # on the spot
    np.testing.assert_allclose(env.sim.position, expected, atol=1e-12)


def test_a_blocked_move_is_not_made_and_counts_as_stuck():
    env = _env({"robot_0": (1.0 - R - 0.01, 0.4, 0.0)}, light=(0.5, 0.4))  # 1 cm from the right wall
    _, _, _, _, infos = env.step({"robot_0": np.array([0.1])})
    assert infos["robot_0"]["stuck"] and infos["robot_0"]["stuck_steps"] == 1
    np.testing.assert_array_equal(env.sim.position[0], [1.0 - R - 0.01, 0.4])
    assert env.sim.heading[0] == pytest.approx(0.1 * np.pi / 2)  # the turn is made
    _, _, _, _, infos = env.step({"robot_0": np.array([1.0])})  # now facing up and away: free
    assert not infos["robot_0"]["stuck"] and infos["robot_0"]["stuck_steps"] == 1


def test_robots_block_each_other_but_may_follow_each_other():
    # face to face, 1 cm apart: both blocked
    env = _env({"robot_0": (0.3, 0.4, 0.0), "robot_1": (0.3 + 2 * R + 0.01, 0.4, np.pi)})
    _, _, _, _, infos = env.step({"robot_0": np.zeros(1), "robot_1": np.zeros(1)})
    assert infos["robot_0"]["stuck"] and infos["robot_1"]["stuck"]
    # one behind the other, 1 cm apart, same way: the front one leaves room for the back one
    env = _env({"robot_0": (0.3, 0.4, 0.0), "robot_1": (0.3 + 2 * R + 0.01, 0.4, 0.0)})
    _, _, _, _, infos = env.step({"robot_0": np.zeros(1), "robot_1": np.zeros(1)})
    assert not infos["robot_0"]["stuck"] and not infos["robot_1"]["stuck"]
    np.testing.assert_allclose(env.sim.position[:, 0], [0.3 + STEP, 0.3 + 2 * R + 0.01 + STEP])
    # ... unless the front one is blocked by the wall: then both are
    env = _env({"robot_0": (1.0 - 3 * R - 0.015, 0.4, 0.0), "robot_1": (1.0 - R - 0.005, 0.4, 0.0)})
    _, _, _, _, infos = env.step({"robot_0": np.zeros(1), "robot_1": np.zeros(1)})
    assert infos["robot_0"]["stuck"] and infos["robot_1"]["stuck"]


def test_no_robot_ever_overlaps_a_wall_an_obstacle_or_another_robot():
    env = phototaxis_v0.parallel_env(n_robots=4, n_obstacles=15)
    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        stuck = 0
        while env.agents:
            _, _, _, _, infos = env.step({agent: rng.uniform(-1, 1, 1) for agent in env.agents})
            sim = env.sim
            live = sim.position[sim.alive]
            assert (sim.layout.clearance(live) >= R).all()
            gaps = np.hypot(*(live[:, None] - live[None]).transpose(2, 0, 1)) + 9 * np.eye(len(live))
            assert gaps.min() >= 2 * R
            stuck += sum(info["stuck"] for info in infos.values())
        assert stuck > 0  # random driving does run into things


def test_straight_to_the_light_scores_fitness_1_and_rewards_sum_to_the_fitness():
    env = _env({"robot_0": (0.2, 0.4, 0.0)}, light=(0.6, 0.4))
    total, steps = 0.0, 0
    while env.agents:
        _, rewards, terminations, truncations, infos = env.step({"robot_0": np.zeros(1)})
        total += rewards["robot_0"]
        steps += 1
    # 0.4 m to go, reached within 5 cm: after ceil(0.35 / 0.016) = 22 steps
    assert terminations["robot_0"] and not truncations["robot_0"] and steps == 22
    info = infos["robot_0"]
    assert info["reached_light"] and info["elapsed_steps"] == 22 and info["distance_to_light"] <= 0.05
    assert info["fitness"] == pytest.approx(1.0) and total == pytest.approx(1.0)


def test_stuck_and_aimless_steps_do_not_count():
    # pressed against the wall, the light behind: no step counts
    env = _env({"robot_0": (1.0 - R - 0.005, 0.4, 0.0)}, light=(0.5, 0.4), max_steps=20)
    while env.agents:
        _, rewards, _, truncations, infos = env.step({"robot_0": np.zeros(1)})
    assert truncations["robot_0"] and infos["robot_0"]["stuck_steps"] == 20 and infos["robot_0"]["fitness"] == 0.0
    # driving across the light's line of sight (closer by less than 4 mm a step) does not count
    env = _env({"robot_0": (0.2, 0.1, 0.0)}, light=(0.2, 0.7), max_steps=10)
    while env.agents:
        _, _, _, _, infos = env.step({"robot_0": np.zeros(1)})
    assert infos["robot_0"]["progress_steps"] == 0 and infos["robot_0"]["fitness"] == 0.0
    # five steps toward the light, then a 90 degree turn and five across its line of sight: 0.5
    env = _env({"robot_0": (0.5, 0.4, 0.0)}, light=(0.95, 0.4), max_steps=10)
    total = 0.0
    for k in range(10):
        _, rewards, _, _, infos = env.step({"robot_0": np.array([0.0 if k < 5 else (2.0 if k == 5 else 0.0)])})
        total += rewards["robot_0"]
    assert infos["robot_0"]["fitness"] == pytest.approx(0.5) and total == pytest.approx(0.5)


def test_progress_reward_is_the_fraction_of_the_start_distance_gained():
    env = _env({"robot_0": (0.2, 0.4, 0.0)}, light=(0.6, 0.4), reward="progress", max_steps=10)
    total = 0.0
    while env.agents:
        _, rewards, _, _, _ = env.step({"robot_0": np.zeros(1)})
        total += rewards["robot_0"]
    assert total == pytest.approx(10 * STEP / 0.4)
    env = _env({"robot_0": (0.2, 0.4, 0.0)}, light=(0.6, 0.4), reward="progress")
    total = 0.0
    while env.agents:
        _, rewards, _, _, infos = env.step({"robot_0": np.zeros(1)})
        total += rewards["robot_0"]
    gained = (0.4 - infos["robot_0"]["distance_to_light"]) / 0.4
    assert infos["robot_0"]["reached_light"] and total == pytest.approx(gained + 1.0)


def test_several_robots_score_separately_and_the_run_ends_when_all_reached_the_light():
    start = {"robot_0": (0.2, 0.4, 0.0), "robot_1": (0.2, 0.6, -np.pi / 2 + 0.3), "robot_2": (0.8, 0.1, np.pi)}
    env = _env(start, light=(0.5, 0.4))
    finished = {}
    for _ in range(200):
        if not env.agents:
            break
        bearing = {a: np.arctan2(0.4 - env.sim.position[i, 1], 0.5 - env.sim.position[i, 0]) - env.sim.heading[i]
                   for i, a in enumerate(env.possible_agents)}
        actions = {a: np.array([np.angle(np.exp(1j * bearing[a])) / (np.pi / 2)]) for a in env.agents}
        _, _, terminations, _, infos = env.step(actions)
        finished.update({a: infos[a] for a, done in terminations.items() if done})
    assert env.agents == [] and set(finished) == set(start)
    assert all(info["reached_light"] and 0.0 < info["fitness"] <= 1.0 for info in finished.values())
    assert len({info["elapsed_steps"] for info in finished.values()}) > 1


def test_overlap_test_agrees_with_the_clearance():
    rng = np.random.default_rng(1)
    env = phototaxis_v0.parallel_env(n_obstacles=20)
    for seed in range(5):
        env.reset(seed=seed)
        layout = env.sim.layout
        points = rng.uniform((0.0, 0.0), (layout.width, layout.height), size=(2000, 2))
        np.testing.assert_array_equal(layout.overlaps(points, R), layout.clearance(points) < R)
