"""The BBR (baselines/bbr/rover.py) solves rover_v0: the correct route to the zone in both beacon
states, 10 seeds each, without a collision; it keeps its state per rover and per episode."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from baselines.bbr.rover import RoverBBR, run_episode, run_episodes, summary
from robo_arena import rover_v0


@pytest.fixture(scope="module")
def results():
    return run_episodes(rover_v0.parallel_env(), seeds=range(10))


def test_bbr_reaches_the_zone_by_the_correct_route_in_both_beacon_states(results):
    assert len(results) == 20
    for row in results:
        assert row["success"], row
        assert row["route"] == ("A" if row["beacon"] else "B")
        assert row["collisions"] == 0, row


def test_bbr_times_to_the_zone(results):
    lit, unlit = summary(results)
    assert lit["success"] == unlit["success"] == 10
    # Route A is shorter: the lit runs are faster; both well inside the 60 s limit.
    assert 10.0 < lit["mean_time_s"] < unlit["mean_time_s"] < 30.0
    assert unlit["max_time_s"] < 30.0


@pytest.mark.parametrize("beacon", [True, False])
def test_bbr_works_with_the_front6_layout(beacon):
    env = rover_v0.parallel_env(sensors="front6")
    info = run_episode(env, RoverBBR.for_env(env), seed=3, beacon=beacon)["rover_0"]
    assert info["reached_goal"] and info["correct_route"] and info["collisions"] == 0


def test_bbr_detours_round_the_box_and_back_to_the_line():
    env = rover_v0.parallel_env()
    policy = RoverBBR.for_env(env)
    observations, _ = env.reset(seed=0, options={"beacon": True})
    policy.reset()
    modes, off_line = set(), 0
    while env.agents:
        observations, _, _, _, infos = env.step(policy(observations))
        modes.add(int(policy.mode[0]))
        off_line += observations["rover_0"][1] > 0.5
        observations = {a: observations[a] for a in env.agents}
    assert modes == {0, 1, 2, 3, 4}  # followed, waited, detoured, crossed and turned back
    assert off_line > 20  # it left the line to go round the box
    assert infos["rover_0"]["correct_route"] and infos["rover_0"]["collisions"] == 0


def test_bbr_state_is_per_rover_and_reset_per_episode():
    policy = RoverBBR(n_rovers=2, sensor_layout="all8")
    obs = np.zeros((2, 12))
    obs[:, 3:11] = 0.0
    obs[0, 11] = 0.5  # rover 0 sees the lit beacon, rover 1 does not
    policy.act(obs)
    np.testing.assert_array_equal(policy.flag, [True, False])
    obs[0, 11] = 0.0
    policy.act(obs)
    np.testing.assert_array_equal(policy.flag, [True, False])  # the flag is latched
    policy.reset()
    np.testing.assert_array_equal(policy.flag, [False, False])


def test_bbr_call_maps_dicts_by_rover_index():
    env = rover_v0.parallel_env(n_rovers=3)
    policy = RoverBBR.for_env(env)
    observations, _ = env.reset(seed=0)
    actions = policy({"rover_2": observations["rover_2"], "rover_0": observations["rover_0"]})
    assert set(actions) == {"rover_0", "rover_2"}
    assert all(a.shape == (2,) and env.action_space("rover_0").contains(a) for a in actions.values())
    with pytest.raises(ValueError, match="rows"):
        policy.act(np.zeros((2, 12)))
    with pytest.raises(ValueError, match="sensor_layout"):
        RoverBBR(sensor_layout="all6")


def test_script_prints_the_table():
    root = Path(__file__).resolve().parent.parent
    result = subprocess.run([sys.executable, "-m", "baselines.bbr.rover", "--seeds", "2"], capture_output=True,
                            text=True, check=True, cwd=root)
    assert "| lit (route A) | 2 | 2 | 0 |" in result.stdout
    assert "| unlit (route B) | 2 | 2 | 0 |" in result.stdout
