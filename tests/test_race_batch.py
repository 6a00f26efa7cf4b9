"""Races side by side in one simulation (race_v0.batch_env, RaceSimulation(n_races=R)) and the PPO VecEnv on it."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from baselines.ppo.config import PPOConfig
from baselines.ppo.race_vec_env import RaceVecEnv
from baselines.ppo.train import load, make_vec_env, save, train_ppo
from baselines.ppo.vec_env import ParallelEnvVecEnv
from robo_arena import race_v0
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.env import RaceEnv
from robo_arena.envs.race.simulation import RACES_PER_SPACE, RaceSimulation
from robo_arena.sim.parallel_env import simulation_calls

LASERS = dict(track="circuit", sensors="lasers7", action_type="discrete", reward="progress", car_collisions=False)


def _controls(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random steering, mostly throttle: cars drive some way and then crash one by one."""
    controls = np.zeros((n, 4))
    controls[:, 0] = rng.uniform(-0.4, 0.4, n)
    controls[:, 1] = rng.uniform(0.3, 1.0, n)
    return controls


@pytest.mark.parametrize("n_races", [3, RACES_PER_SPACE + 2])
def test_identically_driven_races_equal_a_lone_race(n_races):
    """Colliding 4-car races driven alike are bit-identical copies of the lone race: no car
    collides with, or senses, a car of another race (they sit on top of each other), whether
    the races share a pymunk space or not (more than RACES_PER_SPACE races use two)."""
    config = RaceConfig(n_cars=4, sensors="torcs", car_collisions=True, max_laps=1)
    lone, batch = RaceSimulation(config), RaceSimulation(config, n_races=n_races)
    lone.reset(np.random.default_rng(1))
    batch.reset(np.random.default_rng(1))
    assert len(batch.spaces) == -(-n_races // RACES_PER_SPACE)
    rng = np.random.default_rng(0)
    crashes = 0
    for _ in range(400):
        controls = _controls(rng, 4)
        events_lone = lone.step(controls)
        events_batch = batch.step(np.tile(controls, (n_races, 1)))
        crashes += int(events_lone.crashed.sum())
        assert np.array_equal(np.tile(lone.observe(), (n_races, 1)), batch.observe())
        assert np.array_equal(np.tile(events_lone.reward, n_races), events_batch.reward)
        assert np.array_equal(np.tile(lone.race_positions(), n_races), batch.race_positions())
        assert np.array_equal(np.tile(lone.race_distance(), n_races), batch.race_distance())
        rows = np.flatnonzero(batch.alive)[::2]  # a subset's sensors equal the full call's rows
        assert np.array_equal(batch.observe(rows), batch.observe()[rows])
        assert np.array_equal(batch.race_positions(rows), batch.race_positions()[rows])
    assert crashes >= 2  # the comparison covered crashes
    assert np.array_equal(batch.race_steps, [400] * n_races)


def test_reset_races_restarts_only_those_races():
    config = RaceConfig(n_cars=2, sensors="lasers7", car_collisions=False)
    batch, fresh = RaceSimulation(config, n_races=3), RaceSimulation(config)
    batch.reset(np.random.default_rng(0))
    fresh.reset(np.random.default_rng(0))
    rng = np.random.default_rng(2)
    for _ in range(60):
        batch.step(_controls(rng, 6))
    kept = {name: getattr(batch, name)[[0, 1, 4, 5]].copy() for name in ("position", "velocity", "net_distance", "alive")}
    batch.reset_races([1], np.random.default_rng(5))
    for name, before in kept.items():
        assert np.array_equal(getattr(batch, name)[[0, 1, 4, 5]], before), name
    assert np.array_equal(batch.position[2:4], fresh.position)
    assert np.array_equal(batch.race_distance()[2:4], fresh.race_distance())
    assert batch.alive[2:4].all() and not batch.crashed[2:4].any() and batch.lap[2:4].sum() == 0
    assert batch.race_steps.tolist() == [60, 0, 60]
    assert np.array_equal(batch.observe(np.array([5, 2, 3])), batch.observe()[[5, 2, 3]])  # lasers7 rows
    with pytest.raises(ValueError, match=r"race indices must be in \[0, 3\)"):
        batch.reset_races([3], np.random.default_rng(0))


def test_batched_simulation_arguments_are_checked():
    with pytest.raises(ValueError, match="n_races"):
        RaceSimulation(RaceConfig(), n_races=0)
    with pytest.raises(ValueError, match="one fixed track"):
        RaceSimulation(RaceConfig(track="random"), n_races=2)
    # one collision category per race of a space: any number of colliding races fits
    RaceSimulation(RaceConfig(n_cars=2, car_collisions=True), n_races=31).reset(np.random.default_rng(0))


def test_batch_env_is_race_v0_side_by_side():
    """race_v0.batch_env, the public batch API: one race of it is race_v0 itself (observations,
    rewards, infos, race_length), three are checked as race_v0's arguments are."""
    kwargs = dict(n_cars=3, track="circuit", max_laps=2, max_steps=200)
    env, batch = race_v0.parallel_env(**kwargs), race_v0.batch_env(1, **kwargs)
    observations, infos = env.reset(seed=3)
    batch.reset(np.random.default_rng(3))  # the generator race_v0's reset(seed=3) draws from
    assert np.array_equal(batch.observe(), np.stack([observations[a] for a in env.possible_agents]))
    assert batch.infos(range(3)) == [infos[a] for a in env.possible_agents]
    assert batch.race_length == env.race_length == 2 * env.sim.track.length == batch.env.race_length
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        controls = _controls(rng, 3)
        live = list(env.agents)
        steps += 1
        observations, rewards, _, _, infos = env.step({a: controls[env.agent_index[a], :3] for a in live})
        events = batch.step(controls)
        rows = [env.agent_index[a] for a in live]
        assert np.array_equal(batch.observe(np.array(rows)), np.stack([observations[a] for a in live]))
        assert np.array_equal(events.reward[rows], [rewards[a] for a in live])
        assert batch.infos(rows) == [infos[a] for a in live]
    assert batch.crashed.any() and not batch.alive.any() and batch.steps == steps > 10  # every car crashed
    with pytest.raises(ValueError, match="n_cars=17 is not allowed"):
        race_v0.batch_env(2, n_cars=17)
    with pytest.raises(ValueError, match="one fixed track"):
        race_v0.batch_env(2, track="random")
    with pytest.raises(ValueError, match="render_mode must be None"):
        race_v0.batch_env(2, render_mode="rgb_array")
    with pytest.raises(ValueError, match="reset first"):
        race_v0.parallel_env(track="random").race_length


def test_vec_env_with_one_race_matches_the_parallel_env_adapter():
    """Slot for slot, step for step (crashes, waiting slots, race restarts): observations,
    rewards, dones, live masks, terminal observations, truncation flags and episode summaries."""
    kwargs = dict(LASERS, n_cars=8, max_steps=150)
    batched, per_copy = RaceVecEnv(kwargs, n_races=1), ParallelEnvVecEnv([lambda: race_v0.parallel_env(**kwargs)])
    batched.seed(5)
    per_copy.seed(5)
    assert np.array_equal(batched.reset(), per_copy.reset())
    rng = np.random.default_rng(0)
    ended = restarts = truncated = 0
    for step in range(700):
        actions = np.stack([rng.integers(3, size=8), rng.choice(3, p=[0.1, 0.8, 0.1], size=8)], axis=1)
        if step < 150:  # the first race ends at the time limit: two cars stand on the grid till then
            actions[6:] = 0
        batched.step_async(actions)
        per_copy.step_async(actions)
        obs_a, rew_a, done_a, infos_a = batched.step_wait()
        obs_b, rew_b, done_b, infos_b = per_copy.step_wait()
        assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b) and np.array_equal(done_a, done_b)
        assert np.array_equal(batched.step_live, per_copy.step_live)
        for info_a, info_b in zip(infos_a, infos_b):
            if "terminal_observation" in info_b:
                ended += 1
                truncated += info_b["TimeLimit.truncated"]
                assert info_a["TimeLimit.truncated"] == info_b["TimeLimit.truncated"]
                assert np.array_equal(info_a["terminal_observation"], info_b["terminal_observation"])
                assert {k: info_a["episode"][k] for k in "rl"} == {k: info_b["episode"][k] for k in "rl"}
                for key in ("lap", "distance", "race_distance", "crashed", "finished", "clean_laps"):
                    assert info_a[key] == info_b[key], key
            if "env_episode" in info_b:
                restarts += 1
                a, b = info_a["env_episode"], info_b["env_episode"]
                assert (a["r"], a["l"], sorted(a["agent_infos"])) == (b["r"], b["l"], sorted(b["agent_infos"]))
            assert info_a.get("dead_slot") == info_b.get("dead_slot")
    assert restarts >= 4 and ended >= 8 * restarts and 0 < truncated < ended  # crashes and time limits


def test_vec_env_races_restart_alone_and_count_as_simulation_calls():
    venv = RaceVecEnv(dict(LASERS, n_cars=2, max_steps=30), n_races=3)
    venv.seed(0)
    calls = simulation_calls()
    venv.reset()
    assert simulation_calls() == calls + 1
    straight = np.tile([0, 1], (6, 1))
    straight[2:4] = [2, 1]  # race 1 steers left: it crashes into the wall and restarts first
    restarted = []
    for _ in range(30):
        venv.step_async(straight)
        _, _, dones, infos = venv.step_wait()
        restarted += [slot for slot, info in enumerate(infos) if "env_episode" in info]
        if restarted:
            break
    assert restarted == [2]  # the first slot of race 1 carries the summary
    assert venv.sim.race_steps[1] == 0 and venv.sim.race_steps[0] > 0
    assert venv.live.all() and dones[2:4].all() and not dones[[0, 1, 4, 5]].any()
    assert simulation_calls() > calls + 1
    with pytest.raises(ValueError, match="slot 0 contains NaN"):
        venv.step_async(np.full((6, 2), np.nan))
        venv.step_wait()


def test_batched_config_trains_reproducibly_and_is_refused_elsewhere(tmp_path):
    config = PPOConfig(
        env_kwargs=dict(n_cars=2, sensors="lasers7", action_type="discrete", car_collisions=False, max_steps=40),
        n_envs=2, total_timesteps=512, n_steps=64, batch_size=64, n_epochs=2, seed=3, progress_bar=False,
        batched=True,
    )
    (model_a, curve_a), (model_b, curve_b) = (train_ppo("race_v0", config) for _ in range(2))
    weights_a, weights_b = model_a.policy.state_dict(), model_b.policy.state_dict()
    assert all(torch.equal(weights_a[k], weights_b[k]) for k in weights_a)
    assert curve_a.records and [r["mean_distance"] for r in curve_a.records] == [r["mean_distance"] for r in curve_b.records]
    save(model_a, tmp_path / "batched.zip")
    loaded = load(tmp_path / "batched.zip")
    observation = np.zeros((1, 8), np.float32)
    assert np.array_equal(loaded.predict(observation, deterministic=True)[0], model_a.predict(observation, deterministic=True)[0])
    assert isinstance(make_vec_env("race_v0", config), RaceVecEnv)
    with pytest.raises(ValueError, match="env='race_v0'"):
        make_vec_env("rover_v0", config)
    with pytest.raises(ValueError, match="render_mode must be None"):
        RaceVecEnv(dict(render_mode="rgb_array"))
    with pytest.raises(ValueError, match="PPOConfig.batched"):
        PPOConfig(batched="yes")


def test_spare_races_recycle_the_slots_of_ended_cars():
    """With a spare race, the slots of crashed cars are handed to a new race as soon as there
    are enough of them: every hand-over is a done=True followed by a grid start's observation,
    every race episode is reported once, and more rows are live than without recycling."""
    kwargs = dict(LASERS, n_cars=2, max_steps=200)
    grid = RaceVecEnv(kwargs, n_races=1)
    grid.seed(0)
    first_obs = grid.reset()  # the two grid slots' first observations
    live_fraction = {}
    for spare in (0, 1):
        venv = RaceVecEnv(kwargs, n_races=2, spare_races=spare)
        venv.seed(0)
        venv.reset()
        rng = np.random.default_rng(1)
        live_rows, reports, handovers = 0, 0, 0
        for _ in range(600):
            before = venv.slot_car.copy()
            venv.step_async(np.stack([rng.integers(3, size=4), np.ones(4, int)], axis=1))
            obs, _, dones, infos = venv.step_wait()
            live_rows += int(venv.step_live.sum())
            reports += sum("env_episode" in info for info in infos)
            for slot in np.flatnonzero((venv.slot_car != before) & (venv.slot_car >= 0)):
                handovers += 1
                assert dones[slot]  # the slot's previous episode ended at or before this step
                assert np.array_equal(obs[slot], first_obs[venv.slot_car[slot] % 2])
        live_fraction[spare] = live_rows / (600 * 4)
        if spare:
            assert handovers >= 10 and reports >= 5
            assert set(np.unique(venv.sim.race[venv.slot_car[venv.slot_car >= 0]])) <= {0, 1, 2}
    assert live_fraction[1] > live_fraction[0]
    with pytest.raises(ValueError, match="spare_races=-1"):
        RaceVecEnv(kwargs, spare_races=-1)


def test_car_restarts_start_each_car_anew_in_its_slot_at_once():
    """restart='car': a car that crashes is back at its grid place in the same step (done=True,
    its terminal observation in the info), and driven alike it drives its first episode again
    bit for bit; a car standing still is truncated by its own clock at max_steps, whatever the
    other car did; no slot ever waits, and every car episode is reported on its own slot."""
    venv = RaceVecEnv(dict(LASERS, n_cars=2, max_steps=60), n_races=1, restart="car")
    venv.seed(0)
    first = venv.reset()
    left_and_brake = np.array([[2, 1], [0, 2]])  # car 0 steers left into the wall; car 1 brakes at rest
    observations, rewards, ends = [first[0]], [], []
    for t in range(1, 100):
        venv.step_async(left_and_brake)
        obs, reward, dones, infos = venv.step_wait()
        assert venv.step_live.all() and venv.live.all()
        for slot in np.flatnonzero(dones):
            info = infos[slot]
            summary = info["env_episode"]
            assert list(summary["agent_infos"]) == [f"car_{slot}"] and summary["l"] == info["episode"]["l"]
            assert np.array_equal(obs[slot], first[slot])  # the new car at the start
            assert np.array_equal(venv.sim.observe(np.array([slot]))[0], first[slot])  # as its state says
            ends.append((t, slot, info["episode"]["l"], info["crashed"], info["TimeLimit.truncated"]))
        observations.append(info["terminal_observation"] if dones[0] else obs[0])
        rewards.append(reward[0])
    crash_steps = [t for t, slot, _, crashed, _ in ends if slot == 0]
    first_crash = crash_steps[0]
    assert first_crash < 30 and crash_steps == list(range(first_crash, 100, first_crash))  # each episode alike
    assert all(crashed and not truncated for _, slot, _, crashed, truncated in ends if slot == 0)
    assert np.array_equal(np.stack(observations[first_crash + 1 : 2 * first_crash + 1]),
                          np.stack(observations[1 : first_crash + 1]))
    assert rewards[first_crash : 2 * first_crash] == rewards[:first_crash]  # progress to the same bit
    assert [(t, length, crashed, truncated) for t, slot, length, crashed, truncated in ends if slot == 1] == [
        (60, 60, False, True)]  # its own clock: 60 steps, though car 0 restarted meanwhile
    assert venv.sim.car_steps.tolist() == [99 % first_crash, 39]
    assert venv.sim.race_steps.tolist() == [99]  # the race itself never restarted


def test_car_restarts_are_refused_where_cars_could_interact():
    with pytest.raises(ValueError, match="restart='nope'; allowed: 'race'"):
        RaceVecEnv(dict(LASERS), restart="nope")
    with pytest.raises(ValueError, match="car_collisions=False and sensors='lasers7'"):
        RaceVecEnv(dict(LASERS, car_collisions=True), restart="car")
    with pytest.raises(ValueError, match="got car_collisions=False, sensors='torcs'"):
        RaceVecEnv(dict(LASERS, sensors="torcs", action_type="continuous"), restart="car")
    with pytest.raises(ValueError, match="spare_races must be 0"):
        RaceVecEnv(dict(LASERS), spare_races=1, restart="car")
    with pytest.raises(ValueError, match="needs PPOConfig.batched=True"):
        make_vec_env("race_v0", PPOConfig(n_envs=1), restart="car")
    charged_by_races = SimpleNamespace(n_races=1, env=RaceEnv(**LASERS))  # like the harness's monitored batch
    with pytest.raises(ValueError, match=r"needs a simulation with reset_cars\(\); SimpleNamespace has none"):
        RaceVecEnv(simulation=charged_by_races, n_races=1, restart="car")
    colliding = RaceSimulation(RaceConfig(track="circuit", n_cars=2, car_collisions=True))
    colliding.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match="reset_cars needs car_collisions=False"):
        colliding.reset_cars([0], np.random.default_rng(0))
    ghosts = RaceSimulation(RaceConfig(track="circuit", n_cars=2, car_collisions=False), n_races=2)
    ghosts.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"car indices must be in \[0, 4\)"):
        ghosts.reset_cars([4], np.random.default_rng(0))
    at_start = ghosts.position.copy(), ghosts.heading.copy(), ghosts.projection.s.copy()
    for _ in range(20):
        ghosts.step(np.tile([0.3, 1.0, 0.0, 0.0], (4, 1)))
    ghosts.reset_cars([3], np.random.default_rng(0))  # race 1's second car: back on its own place
    assert [np.array_equal(now[3], then[3]) for now, then in
            zip((ghosts.position, ghosts.heading, ghosts.projection.s), at_start)] == [True] * 3
    assert not np.array_equal(ghosts.position[2], at_start[0][2])
    spread = RaceSimulation(RaceConfig(track="circuit", n_cars=2, car_collisions=False, start="spread"), n_races=2)
    spread.reset(np.random.default_rng(0))
    before = spread.position.copy()
    spread.reset_cars([1, 2], np.random.default_rng(1))  # one phase each, on the centreline
    assert np.array_equal(spread.position[[0, 3]], before[[0, 3]])
    assert not np.allclose(spread.position[[1, 2]], before[[1, 2]])
    assert np.allclose(spread.projection.lateral[[1, 2]], 0.0, atol=1e-9) and spread.alive.all()


def test_car_restarts_train_reproducibly_on_live_rows_only():
    config = PPOConfig(
        env_kwargs=dict(n_cars=2, sensors="lasers7", action_type="discrete", car_collisions=False, max_steps=40),
        n_envs=2, total_timesteps=512, n_steps=64, batch_size=64, n_epochs=2, seed=3, progress_bar=False,
        batched=True,
    )
    (model_a, curve_a), (model_b, curve_b) = (train_ppo("race_v0", config, restart="car") for _ in range(2))
    weights_a, weights_b = model_a.policy.state_dict(), model_b.policy.state_dict()
    assert all(torch.equal(weights_a[k], weights_b[k]) for k in weights_a)
    assert [r["mean_distance"] for r in curve_a.records] == [r["mean_distance"] for r in curve_b.records]
    assert len(curve_a.records) >= 512 // 40  # one record per car episode
    assert model_a.rollout_buffer.live.all()
