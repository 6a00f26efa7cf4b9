"""SAC, TD3 and DQN through the harness: charged by the monitor, seeded, masked, checkpointed."""

import json

import numpy as np
import pytest
import torch
from gymnasium import spaces

from baselines.offpolicy.config import OFFPOLICY_DEFAULTS, OffPolicyConfig
from baselines.offpolicy.masked import FlatDiscreteVecEnv, MaskedDQN, MaskedReplayBuffer, MaskedSAC
from baselines.offpolicy.model import load, read_checkpoint, save
from baselines.ppo.vec_env import ParallelEnvVecEnv
from robo_arena import race_v0
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.methods import check_method, make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task
from robo_arena.cli import main
from robo_arena.errors import UserError

# a few thousand agent-steps; SAC and TD3 make a gradient step per VecEnv step (16 agent-steps)
BUDGETS = {"sac": 1600, "td3": 1600, "dqn": 3000}


def _weights(model) -> dict:
    return {key: value.clone() for key, value in model.policy.state_dict().items()}


@pytest.mark.parametrize("name", ["sac", "td3", "dqn"])
def test_offpolicy_methods_train_through_the_monitor_and_repeat_with_one_seed(name):
    budget = BUDGETS[name]
    result = run_one(RunSpec("race-clean-laps-v0", name, 0, budget=budget, target=1))
    assert result["stop_reason"] == "budget" and not result["solved"] and not result["bypassed"]
    assert budget <= result["agent_steps"] < budget + 16  # the step that spent the budget stopped it
    assert result["env_steps"] == result["agent_steps"]  # 16 copies of one car: one agent-step a copy-step
    assert result["cost"] == result["cars_destroyed"] and result["cost_name"] == "cars_destroyed"
    assert result["episodes"] >= 16  # every copy was reset (and charged) through the monitor
    steps = [s for s, _, _ in result["curve"]]
    assert steps == sorted(steps) and steps[-1] == result["agent_steps"]
    settings = result["run"]["method_config"]["settings"]["offpolicy"]  # the run key hashes the config
    assert settings["algorithm"] == name and settings["hyperparameters"]["learning_rate"] == (
        OFFPOLICY_DEFAULTS[name].hyperparameters["learning_rate"])
    json.dumps(result)  # a valid JSON line
    again = run_one(RunSpec("race-clean-laps-v0", name, 0, budget=budget, target=1))
    assert ((again["cost"], again["env_steps"], again["episodes"], again["curve"])
            == (result["cost"], result["env_steps"], result["episodes"], result["curve"]))
    other = run_one(RunSpec("race-clean-laps-v0", name, 1, budget=budget, target=1))
    assert other["key"] != result["key"]


def test_the_methods_fit_only_the_race_tasks_that_leave_the_action_type_to_them(tmp_path, capsys):
    for name in ("sac", "td3", "dqn"):
        for task in ("race-clean-laps-v0", "race-cars-per-race-v0"):
            check_method(name, task)
        for task in ("hunt-v0", "rover-route-v0", "phototaxis-v0"):
            with pytest.raises(UserError, match=f"{name} fits: race-clean-laps-v0, race-cars-per-race-v0"):
                check_method(name, task)
    out = tmp_path / "refused"
    assert main(["bench", "--methods", "sac", "--tasks", "hunt-v0", "--out", str(out)]) == 2
    assert "does not train on task hunt-v0" in capsys.readouterr().err and not out.exists()
    # a race task that fixes the action type: refused before an environment is made
    import dataclasses

    fixed = dataclasses.replace(get_task("race-clean-laps-v0"), tunable={"n_cars": (1, 8)})
    monitor = LearningCostMonitor(fixed, budget=100)
    with pytest.raises(UserError, match="action_type='continuous'"):
        make_method("sac").train(fixed, monitor, 0)
    assert monitor.record.episodes == 0


class _Live:
    def __init__(self):
        self.step_live = np.ones(4, dtype=bool)


def test_the_replay_buffer_stores_only_the_rows_of_live_slots():
    source = _Live()
    buffer = MaskedReplayBuffer(5, spaces.Box(-1, 1, (2,)), spaces.Box(-1, 1, (1,)), device="cpu", n_envs=4)
    buffer.mask_source = source
    obs = np.arange(8, dtype=np.float32).reshape(4, 2)
    infos = [{}, {}, {"TimeLimit.truncated": True}, {}]
    source.step_live[:] = [True, False, True, False]
    buffer.add(obs, obs + 100, np.arange(4.0).reshape(4, 1), np.arange(4.0), np.array([0, 1, 1, 1]), infos)
    assert buffer.pos == 2 and not buffer.full and buffer.size() == 2
    np.testing.assert_array_equal(buffer.observations[:2, 0], obs[[0, 2]])
    np.testing.assert_array_equal(buffer.next_observations[:2, 0], obs[[0, 2]] + 100)
    np.testing.assert_array_equal(buffer.rewards[:2, 0], [0.0, 2.0])
    np.testing.assert_array_equal(buffer.timeouts[:2, 0], [0.0, 1.0])
    source.step_live[:] = True  # 4 more rows: the ring of 5 wraps
    buffer.add(obs + 10, obs, np.zeros((4, 1)), np.full(4, 7.0), np.zeros(4), [{}] * 4)
    assert buffer.full and buffer.pos == 1
    np.testing.assert_array_equal(buffer.observations[0, 0], obs[3] + 10)  # the oldest row replaced
    np.testing.assert_array_equal(buffer.observations[1, 0], obs[2])
    sample = buffer.sample(64)
    assert sample.observations.shape == (64, 2) and set(sample.rewards.flatten().tolist()) <= {2.0, 7.0}


def test_a_run_with_waiting_slots_never_stores_a_waiting_row():
    """8 cars a copy: crashed cars' slots wait (zero observations) until their race restarts;
    the buffer holds exactly the live rows, and no zero observation."""
    config = OFFPOLICY_DEFAULTS["dqn"]
    venv = FlatDiscreteVecEnv(ParallelEnvVecEnv(
        [lambda: race_v0.parallel_env(n_cars=8, sensors="lasers7", action_type="discrete", max_steps=200)] * 2))
    live_rows = []

    from stable_baselines3.common.callbacks import BaseCallback

    class Count(BaseCallback):
        def _on_step(self):
            live_rows.append(int(venv.venv.step_live.sum()))
            return True

    model = MaskedDQN("MlpPolicy", venv, seed=0, device="cpu", **config.sb3_kwargs(16 * 120))
    model.learn(total_timesteps=16 * 120, callback=Count())
    buffer = model.replay_buffer
    assert min(live_rows) < 16  # some slots waited
    assert buffer.pos == sum(live_rows) < 16 * 120
    assert not (buffer.observations[: buffer.pos, 0] == 0).all(axis=-1).any()


def test_flat_discrete_actions_are_the_steer_throttle_pairs():
    env = race_v0.parallel_env(n_cars=1, action_type="discrete")
    venv = FlatDiscreteVecEnv(ParallelEnvVecEnv(env))
    assert venv.action_space == spaces.Discrete(9)
    np.testing.assert_array_equal(venv.components(np.arange(9)), [[s, t] for s in range(3) for t in range(3)])
    with pytest.raises(ValueError, match="MultiDiscrete"):
        FlatDiscreteVecEnv(ParallelEnvVecEnv(race_v0.parallel_env(n_cars=1, action_type="continuous")))


def _trained(name: str, task_id: str = "race-clean-laps-v0"):
    task = get_task(task_id, target=1)
    method = make_method(name)
    monitor = LearningCostMonitor(task, budget=BUDGETS[name] // 2)
    model = method.build(task, monitor, 0)
    with pytest.raises(TrainingStopped):
        model.learn(total_timesteps=10**9)
    return model


@pytest.mark.parametrize("name, cls", [("sac", MaskedSAC), ("dqn", MaskedDQN)])
def test_save_load_roundtrip_without_unpickling(name, cls, tmp_path, monkeypatch):
    from stable_baselines3.common import save_util

    model = _trained(name)
    path = tmp_path / f"{name}.zip"
    save(model, path)
    stored = read_checkpoint(path)
    assert OffPolicyConfig.from_dict(stored["config"]) == OFFPOLICY_DEFAULTS[name]
    assert stored["env_kwargs"]["crash"] == "destroy" and stored["env_kwargs"]["n_cars"] == 1

    def no_unpickling(*args, **kwargs):
        raise AssertionError("load() tried to unpickle an object from the checkpoint")

    monkeypatch.setattr(save_util.cloudpickle, "loads", no_unpickling)
    monkeypatch.setattr(save_util.pickle, "loads", no_unpickling)
    loaded = load(path)
    assert isinstance(loaded, cls)
    wa, wb = _weights(model), _weights(loaded)
    assert wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)
    if name == "sac":  # the learned entropy coefficient too
        assert torch.equal(model.log_ent_coef, loaded.log_ent_coef) and model.log_ent_coef.item() != 0.0
    obs = np.random.default_rng(0).uniform(0, 1, (5, 8)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])


def test_load_rejects_foreign_files(tmp_path):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not an SB3 checkpoint written by"):
        load(bad)
    plain = tmp_path / "plain.zip"
    MaskedDQN("MlpPolicy", FlatDiscreteVecEnv(ParallelEnvVecEnv(race_v0.parallel_env(n_cars=1, action_type="discrete"))),
              buffer_size=10).save(plain)  # an SB3 zip without our configuration
    with pytest.raises(ValueError, match="only checkpoints written by"):
        load(plain)


def test_dqn_explores_over_a_tenth_of_the_runs_budget():
    from baselines.offpolicy.config import TOTAL_TIMESTEPS

    task = get_task("race-clean-laps-v0", target=1)
    model = make_method("dqn").build(task, LearningCostMonitor(task, budget=3000), 0)
    model.env.close()
    eps = [model.exploration_schedule(1 - steps / TOTAL_TIMESTEPS) for steps in (0, 150, 300, 2000)]
    assert eps == pytest.approx([1.0, 0.525, 0.05, 0.05], rel=1e-3)  # SB3's default: 10 % of the run


def test_learning_curves_are_plotted_from_the_monitors_records(tmp_path):
    from baselines.offpolicy.curves import cut, main as curves_main, runs_of

    from pathlib import Path

    from robo_arena.bench.grid import load_results

    published = Path(__file__).resolve().parents[1] / "results" / "published" / "race-clean-laps-v0"
    template = next(r for r in load_results(published) if r["method"] == "ppo")  # a valid record to vary

    def record(method, seed, budget, curve, solved=False):
        return {**template, "task": "race-clean-laps-v0[target=1]", "method": method, "seed": seed, "budget": budget,
                "solved": solved, "agent_steps": curve[-1][0], "best_progress": curve[-1][2], "curve": curve}

    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    ours.mkdir(), theirs.mkdir()
    lines = [record("sac", 0, 4000, [(0, 0, 0), (2000, 3, 0), (4000, 5, 0)]),
             {**record("sac", 1, 4000, [(0, 0, 0)]), "task": "race-cars-per-race-v0"}]
    (ours / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    ppo = record("ppo", 0, 10**6, [(0, 0, 0), (3000, 9, 0), (90000, 70, 1)], solved=True)
    (theirs / "results.jsonl").write_text(json.dumps(ppo) + "\n" + json.dumps({**ppo, "method": "bbr"}) + "\n")
    assert [r["seed"] for r in runs_of(ours, "race-clean-laps-v0[target=1]")] == [0]
    assert [r["method"] for r in runs_of(theirs, "race-clean-laps-v0[target=1]", ["ppo"])] == ["ppo"]
    assert cut(ppo, 4000) == [(0, 0, 0), (3000, 9, 0)]  # compared over the main runs' budget only
    out = tmp_path / "curves.png"
    assert curves_main([str(ours), "--task", "race-clean-laps-v0[target=1]", "--compare", f"{theirs}:ppo",
                        "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SystemExit):
        curves_main([str(ours), "--task", "hunt-v0", "--out", str(out)])  # no run of that task
