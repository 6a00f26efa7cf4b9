"""Route logic by scripted driving: a test-only path follower drives a chosen route with the true
pose; the beacon decides whether it was the correct one. Also collisions, the rewards and the end
of the episode."""

import math

import numpy as np
import pytest

from robo_arena import rover_v0

NORTH = math.pi / 2


def _wheels(forward, turn):
    return np.clip(np.array([forward - turn, forward + turn]), -1.0, 1.0)


def drive(env, route=None, rover=0, max_steps=3000):
    """Drive ``rover`` along ``route``'s line ("A", "B"), or straight north when None, until the
    episode ends for it (the others stand still). Returns its rewards and final info."""
    sim, agent = env.sim, f"rover_{rover}"
    floor = sim.floor
    line = floor.routes[route] if route else None
    rewards, info = [], None
    for _ in range(max_steps):
        position, heading = sim.position[rover], sim.heading[rover]
        if line is None:
            error = NORTH - heading
        else:
            s = floor.project(position[None, :], route)[0] + 0.06  # pure pursuit, 6 cm ahead
            target = np.array([np.interp(s, line.arclength, line.points[:, k]) for k in range(2)])
            error = math.atan2(target[1] - position[1], target[0] - position[0]) - heading
        error = (error + math.pi) % (2 * math.pi) - math.pi
        actions = {a: np.zeros(2) for a in env.agents}
        actions[agent] = _wheels(0.6, np.clip(3.0 * error, -1.0, 1.0))
        _, reward, terminations, truncations, infos = env.step(actions)
        rewards.append(reward[agent])
        info = infos[agent]
        if terminations[agent] or truncations[agent]:
            break
    return np.array(rewards), info


def _env(beacon, **kwargs):
    env = rover_v0.parallel_env(**dict(dict(boxes="none", heading_jitter_deg=0.0, start_jitter=0.0), **kwargs))
    env.reset(seed=0, options={"beacon": beacon})
    return env


@pytest.mark.parametrize("route, beacon, correct", [("A", True, True), ("A", False, False),
                                                     ("B", False, True), ("B", True, False)])
def test_the_route_driven_and_the_beacon_decide_correct_route(route, beacon, correct):
    _, info = drive(_env(beacon), route)
    assert info["reached_goal"] and info["route"] == route
    assert info["correct_route"] is correct
    assert info["collisions"] == 0 and info["beacon"] is beacon
    assert info["time_on_line"] > 0.9 * info["elapsed_s"]  # the follower stays on the line


def test_route_a_is_shorter_than_route_b():
    times = {route: drive(_env(route == "A"), route)[1]["elapsed_s"] for route in "AB"}
    assert times["A"] < 0.95 * times["B"]


def test_cutting_across_the_floor_reaches_the_zone_by_no_route():
    _, info = drive(_env(True), None)
    assert info["reached_goal"] and info["route"] is None and info["correct_route"] is False
    assert info["time_on_line"] < 0.5 * info["elapsed_s"]


@pytest.mark.parametrize("seed", range(8))
def test_driving_flat_out_straight_ahead_never_takes_a_route(seed):
    env = rover_v0.parallel_env()
    env.reset(seed=seed, options={"beacon": seed % 2 == 0})
    while env.agents:
        _, _, _, _, infos = env.step({"rover_0": np.array([1.0, 1.0])})
    assert infos["rover_0"]["route"] is None and not infos["rover_0"]["correct_route"]


def test_the_first_branch_taken_is_the_route():
    env = rover_v0.parallel_env(boxes="none", reward="progress")
    env.reset(seed=0, options={"beacon": True, "start": {"rover_0": (0.93, 0.88, math.pi)}})  # on B, facing A
    _, _, _, _, infos = env.step({"rover_0": np.array([0.5, 0.5])})
    assert infos["rover_0"]["route"] == "B" and not infos["rover_0"]["correct_route"]
    frozen = infos["rover_0"]["progress"]
    total = 0.0
    while env.sim.position[0, 0] > 0.45:  # straight across the floor onto route A's line
        _, rewards, _, _, infos = env.step({"rover_0": np.array([0.5, 0.5])})
        total += rewards["rover_0"]
    assert env.sim.floor.branch_at(env.sim.position)[0] == 1  # now on A's own part
    assert infos["rover_0"]["route"] == "B" and not infos["rover_0"]["correct_route"]
    assert infos["rover_0"]["progress"] == frozen and total == 0.0


def test_route_is_none_before_the_junction():
    env = _env(True)
    for _ in range(10):
        _, _, _, _, infos = env.step({"rover_0": np.array([0.5, 0.5])})
    assert infos["rover_0"]["route"] is None and infos["rover_0"]["progress"] > 0.0


def test_fitness_is_paid_once_at_the_end_with_the_bonus_for_the_correct_route():
    lit_rewards, lit = drive(_env(True), "A")
    unlit_rewards, unlit = drive(_env(False), "A")
    for rewards, info in ((lit_rewards, lit), (unlit_rewards, unlit)):
        assert np.all(rewards[:-1] == 0.0) and rewards[-1] == pytest.approx(info["fitness"])
    # Same trajectory, same Eq. 1 mean m and Eq. 3 penalty: 1.25 m - P against m - P.
    assert len(lit_rewards) == len(unlit_rewards)
    mean = (lit["fitness"] - unlit["fitness"]) / 0.25
    assert 0.2 < mean < 0.6  # V ~ 0.6, little turning, on the line, nothing near
    assert lit["fitness"] > unlit["fitness"] > 0.0


def test_fitness_rewards_line_following_over_spinning():
    env = _env(True, max_seconds=5.0)
    while env.agents:
        _, _, _, _, infos = env.step({"rover_0": np.array([-1.0, 1.0])})
    spinning = infos["rover_0"]["fitness"]
    _, info = drive(_env(True, max_seconds=5.0), "A")
    assert spinning == pytest.approx(0.0, abs=1e-12) and info["fitness"] > 0.2


def test_progress_reward_sums_to_the_route_covered_plus_the_goal_bonus():
    env = _env(True, reward="progress")
    start = env.sim.progress()[0]
    rewards, info = drive(env, "A")
    assert info["progress"] > 0.93  # the zone's edge is 8 cm before the line's end
    assert rewards.sum() == pytest.approx(info["progress"] - start + 1.0)
    wrong_rewards, wrong = drive(_env(True, reward="progress"), "B")
    assert wrong["reached_goal"] and not wrong["correct_route"]
    assert wrong_rewards.sum() < 0.3  # frozen on the wrong branch, no bonus


def _collide(poses, commands, steps, **kwargs):
    env = rover_v0.parallel_env(**dict(dict(n_rovers=len(poses)), **kwargs))
    env.reset(seed=0, options={"start": {f"rover_{i}": p for i, p in enumerate(poses)}})
    infos = None
    for command_list, n in zip(commands, steps):
        for _ in range(n):
            _, _, _, _, infos = env.step({f"rover_{i}": np.array(c) for i, c in enumerate(command_list)})
    return [infos[f"rover_{i}"]["collisions"] for i in range(len(poses))]


def test_touching_a_box_counts_one_collision_per_contact():
    below_box_a = (0.45, 1.06 - 0.0355 - 0.01, NORTH)  # 1 cm below the box on route A
    assert _collide([below_box_a], [[(0.0, 0.0)]], [20]) == [0]
    assert _collide([below_box_a], [[(0.5, 0.5)]], [30]) == [1]  # pushing against it is one event
    assert _collide([below_box_a], [[(0.5, 0.5)], [(-0.5, -0.5)], [(0.5, 0.5)]], [20, 10, 20]) == [2]


def test_rovers_and_walls_count_as_collisions():
    head_on = [(0.3, 0.3, 0.0), (0.3 + 0.09, 0.3, math.pi)]
    assert _collide(head_on, [[(0.5, 0.5), (0.5, 0.5)]], [20], boxes="none") == [1, 1]
    into_wall = [(1.4 - 0.0355 - 0.01, 0.8, 0.0)]
    assert _collide(into_wall, [[(0.8, 0.8)]], [20]) == [1]


def test_a_rover_in_the_zone_terminates_and_leaves_the_others_running():
    env = rover_v0.parallel_env(n_rovers=2, boxes="none")
    env.reset(seed=0, options={"start": {"rover_0": (0.65, 1.55, NORTH), "rover_1": (0.65, 0.3, NORTH)}})
    for _ in range(5):
        _, _, terminations, truncations, infos = env.step({a: np.array([0.5, 0.5]) for a in env.agents})
        if terminations.get("rover_0"):
            break
    assert terminations == {"rover_0": True, "rover_1": False} and not any(truncations.values())
    assert infos["rover_0"]["reached_goal"] and not infos["rover_1"]["reached_goal"]
    assert env.agents == ["rover_1"]
    parked = env.sim.position[0].copy()
    env.step({"rover_1": np.array([0.5, 0.5])})
    np.testing.assert_array_equal(env.sim.position[0], parked)
