"""PPO baseline: the ParallelEnv -> VecEnv adapter, dead-slot masking, seeding, save/load, CLI."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces
from pettingzoo import ParallelEnv

from baselines.ppo.config import PPO_DEFAULTS, PPOConfig, field_docs
from baselines.ppo.masked import MaskedPPO
from baselines.ppo.train import build_model, load, main, read_saved_config, save, train_ppo
from baselines.ppo.vec_env import ParallelEnvVecEnv


class ScriptedEnv(ParallelEnv):
    """Three agents; a0 terminates after 2 steps, a1 after 4, a2 is truncated at max_steps=6.

    Observations are ``[agent id + 1, step, 1]`` (never all zero), reward 1 a step; every
    step's action dict is recorded in ``received``.
    """

    metadata = {"name": "scripted_v0"}
    render_mode = None

    def __init__(self, end_at=None, max_steps=6):
        self.possible_agents = ["a0", "a1", "a2"]
        self.end_at = {"a0": 2, "a1": 4} if end_at is None else end_at
        self.max_steps = max_steps
        self.received: list[dict] = []
        self.resets: list[int | None] = []
        self.closed = False
        self.rng = np.random.default_rng()

    def observation_space(self, agent):
        return spaces.Box(-10.0, 10.0, (3,), np.float32)

    def action_space(self, agent):
        return spaces.Discrete(2)

    def _obs(self, agent):
        return np.array([self.possible_agents.index(agent) + 1, self.t, 1], np.float32)

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.resets.append(seed)
        self.t = 0
        self.agents = list(self.possible_agents)
        return {a: self._obs(a) for a in self.agents}, {a: {"distance": 0.0} for a in self.agents}

    def step(self, actions):
        extra = set(actions) - set(self.agents)
        if extra:
            raise ValueError(f"action for agents that are not alive: {sorted(extra)}")
        self.received.append(dict(actions))
        self.t += 1
        stepping = list(self.agents)
        obs = {a: self._obs(a) for a in stepping}
        rew = {a: 1.0 for a in stepping}
        term = {a: self.end_at.get(a) == self.t for a in stepping}
        trunc = {a: self.t >= self.max_steps and not term[a] for a in stepping}
        info = {a: {"distance": float(self.t)} for a in stepping}
        self.agents = [a for a in stepping if not (term[a] or trunc[a])]
        return obs, rew, term, trunc, info

    def close(self):
        self.closed = True


def _step(venv, action=0):
    return venv.step(np.full(venv.num_envs, action))


def test_dead_agent_gets_no_action_and_slot_waits_masked():
    env = ScriptedEnv()
    venv = ParallelEnvVecEnv(env)
    assert venv.num_envs == 3
    obs = venv.reset()
    assert obs.shape == (3, 3) and np.all(obs[:, 2] == 1)
    for t in range(1, 7):
        obs, rew, done, info = _step(venv)
        if t == 2:  # a0 terminates: done with its terminal observation, no bootstrap
            assert done[0] and not info[0]["TimeLimit.truncated"]
            np.testing.assert_array_equal(info[0]["terminal_observation"], [1, 2, 1])
            assert info[0]["episode"]["l"] == 2 and info[0]["episode"]["r"] == 2.0
            assert np.all(obs[0] == 0) and not venv.live[0]
            assert venv.step_live.tolist() == [True, True, True]  # this transition was real
        if 2 < t:  # a0's slot is dead: no action sent, masked, zero obs, reward 0
            assert "a0" not in env.received[t - 1]
            assert done[0] and info[0]["dead_slot"] is True and rew[0] == 0.0
            assert "terminal_observation" not in info[0] and "episode" not in info[0]
            assert not venv.step_live[0]
        if 4 < t:
            assert "a1" not in env.received[t - 1] and not venv.step_live[1]
        if t < 6:
            assert len(env.resets) == 1
    # t = 6: a2 truncated -> bootstrap flag; then the copy resets at once.
    assert done[2] and info[2]["TimeLimit.truncated"] is True
    np.testing.assert_array_equal(info[2]["terminal_observation"], [3, 6, 1])
    assert len(env.resets) == 2
    summary = info[0]["env_episode"]
    assert summary["l"] == 6 and set(summary["agent_infos"]) == {"a0", "a1", "a2"}
    assert summary["agent_infos"]["a1"]["distance"] == 4.0
    assert venv.live.all() and np.all(obs[:, 1] == 0)  # first observations of the new episode
    obs, rew, done, info = _step(venv)
    assert set(env.received[-1]) == {"a0", "a1", "a2"} and not done.any()
    venv.close()
    assert env.closed


def test_terminated_does_not_bootstrap_truncated_does():
    venv = ParallelEnvVecEnv(ScriptedEnv(end_at={"a0": 6}, max_steps=6))
    venv.reset()
    for _ in range(6):
        obs, rew, done, info = _step(venv)
    assert done.all()
    assert info[0]["TimeLimit.truncated"] is False  # terminated at the time limit: no bootstrap
    assert info[1]["TimeLimit.truncated"] is True and info[2]["TimeLimit.truncated"] is True
    assert all("terminal_observation" in i for i in info)


def test_default_reset_waits_for_every_agent():
    venv = ParallelEnvVecEnv(ScriptedEnv())
    venv.reset()
    infos = [_step(venv)[3] for _ in range(6)]
    assert all("cut_short" not in i for step in infos for i in step)
    assert "env_episode" in infos[5][0] and "cut_short" not in infos[5][0]["env_episode"]


@pytest.mark.parametrize("reset_below, cut_at, ended", [(2, 4, ["a0", "a1"]), (3, 2, ["a0"])])
def test_reset_below_truncates_the_last_agents_and_resets(reset_below, cut_at, ended):
    env = ScriptedEnv()
    venv = ParallelEnvVecEnv(env, reset_below=reset_below)
    venv.reset()
    for t in range(1, cut_at + 1):
        obs, rew, done, info = _step(venv)
        if t < cut_at:
            assert len(env.resets) == 1 and not any(i.get("cut_short") for i in info)
    # fewer than reset_below agents left: the rest is truncated (bootstrapped), the copy resets
    cut = [a for a in env.possible_agents if a not in ended]
    assert len(env.resets) == 2 and done.all() and venv.live.all()
    for j, agent in enumerate(env.possible_agents):
        if agent in cut:
            assert info[j]["cut_short"] is True and info[j]["TimeLimit.truncated"] is True
            np.testing.assert_array_equal(info[j]["terminal_observation"], [j + 1, cut_at, 1])
            assert info[j]["episode"]["l"] == cut_at and rew[j] == 1.0
        elif agent == ended[-1]:  # terminated this very step: a real end, no bootstrap
            assert info[j]["TimeLimit.truncated"] is False and "cut_short" not in info[j]
    summary = info[0]["env_episode"]
    assert summary["l"] == cut_at and summary["cut_short"] == len(cut)
    assert all(summary["agent_infos"][a]["cut_short"] and not summary["agent_infos"][a]["terminated"] for a in cut)
    assert all("cut_short" not in summary["agent_infos"][a] for a in ended)
    np.testing.assert_array_equal(obs[:, 1], 0)  # the new episode's first observations
    _step(venv)
    assert set(env.received[-1]) == {"a0", "a1", "a2"}


def test_reset_below_is_validated_and_reaches_the_curve():
    for bad in (0, 4, 1.5, True):
        with pytest.raises(ValueError, match="reset_below"):
            ParallelEnvVecEnv(ScriptedEnv(), reset_below=bad)
    _, curve = train_ppo(ScriptedEnv, TINY, reset_below=3)  # a0 ends at step 2: a1, a2 are cut
    assert curve.records and all(r["cut_short"] == 2 and r["env_steps"] == 2 for r in curve.records)
    _, curve = train_ppo(ScriptedEnv, TINY)
    assert curve.records and all("cut_short" not in r and r["env_steps"] == 6 for r in curve.records)


def test_spare_copies_recycle_the_slots_of_ended_agents():
    venv = ParallelEnvVecEnv([ScriptedEnv, ScriptedEnv], spare_copies=1)
    envs = venv.envs
    assert venv.num_envs == 6 and len(envs) == 3
    venv.reset()
    assert [len(e.resets) for e in envs] == [1, 1, 0]  # the spare copy waits
    for _ in range(4):
        obs, rew, done, info = _step(venv)
    # step 4: a1 ends in both copies; slots 0, 3 (a0, ended at step 2), 1 and 4 are free:
    # the spare copy starts its episode in the three lowest, slots 0, 1, 3.
    assert [len(e.resets) for e in envs] == [1, 1, 1]
    assert done[1] and not info[1]["TimeLimit.truncated"]
    np.testing.assert_array_equal(info[1]["terminal_observation"], [2, 4, 1])  # copy 0's a1
    np.testing.assert_array_equal(obs[[0, 1, 3]], [[1, 0, 1], [2, 0, 1], [3, 0, 1]])  # copy 2's first obs
    assert venv.live.tolist() == [True, True, True, True, False, True]
    obs, rew, done, info = venv.step(np.array([1, 0, 0, 1, 0, 0]))
    assert envs[2].received[-1] == {"a0": 1, "a1": 0, "a2": 1}  # slot 0 -> a0, 1 -> a1, 3 -> a2
    assert envs[0].received[-1] == {"a2": 0} and envs[1].received[-1] == {"a2": 0}
    assert venv.step_live.tolist() == [True, True, True, True, False, True]
    assert not done[[0, 1, 2, 3, 5]].any() and done[4] and info[4]["dead_slot"]
    obs, rew, done, info = _step(venv)  # step 6: copies 0 and 1 end; copy 2's a0 ends (its step 2)
    summaries = [i["env_episode"] for i in info if "env_episode" in i]
    assert [s["l"] for s in summaries] == [6, 6] and all("cut_short" not in s for s in summaries)
    assert info[2]["TimeLimit.truncated"] is True and info[5]["TimeLimit.truncated"] is True
    np.testing.assert_array_equal(info[0]["terminal_observation"], [1, 2, 1])  # copy 2's a0
    # free now: 0, 2, 4, 5; the lowest idle copy (0) starts in slots 0, 2, 4
    assert [len(e.resets) for e in envs] == [2, 1, 1]
    assert venv.live.tolist() == [True, True, True, True, True, False]
    np.testing.assert_array_equal(obs[[0, 2, 4]], [[1, 0, 1], [2, 0, 1], [3, 0, 1]])
    with pytest.raises(ValueError, match="factories"):
        ParallelEnvVecEnv([ScriptedEnv(), ScriptedEnv()], spare_copies=1)
    with pytest.raises(ValueError, match="spare_copies"):
        ParallelEnvVecEnv([ScriptedEnv], spare_copies=-1)


def test_spare_copies_raise_the_live_fraction_and_train_masked():
    def live_fraction(**kwargs):
        venv = ParallelEnvVecEnv([ScriptedEnv, ScriptedEnv], **kwargs)
        venv.reset()
        return np.mean([_step(venv) and venv.step_live.mean() for _ in range(60)])

    assert live_fraction() == pytest.approx(12 / 18)  # a0: 2 of 6 steps, a1: 4, a2: 6
    assert live_fraction(spare_copies=2) > 0.8
    venv = ParallelEnvVecEnv([ScriptedEnv, ScriptedEnv], spare_copies=2)
    torch.set_num_threads(1)
    model = MaskedPPO("MlpPolicy", venv, n_steps=12, batch_size=8, n_epochs=1, seed=0)
    model.learn(total_timesteps=12 * venv.num_envs)
    rows = np.concatenate([s.observations.numpy() for s in model.rollout_buffer.get(batch_size=7)])
    assert len(rows) == model.rollout_buffer.n_live > 12 * 6 * 0.8
    assert np.all(rows[:, 2] == 1)  # no zero (dead-slot) observation reached a minibatch


def test_masked_ppo_trains_only_on_live_rows():
    venv = ParallelEnvVecEnv([ScriptedEnv, ScriptedEnv])
    torch.set_num_threads(1)
    model = MaskedPPO("MlpPolicy", venv, n_steps=12, batch_size=8, n_epochs=1, seed=0)
    model.learn(total_timesteps=12 * venv.num_envs)
    buffer = model.rollout_buffer
    # per 6-step episode: a0 live 2 steps, a1 4, a2 6 -> 12 live rows of 18 per copy
    assert buffer.live.shape == (12, 6)
    assert buffer.n_live == 2 * 2 * (2 + 4 + 6)
    rows = np.concatenate([s.observations.numpy() for s in buffer.get(batch_size=7)])
    assert len(rows) == buffer.n_live
    assert np.all(rows[:, 2] == 1)  # no zero (dead-slot) observation reached a minibatch
    venv.close()


def test_distribution_checks_are_off_in_learn_only_and_change_nothing(monkeypatch):
    from torch.distributions import Distribution

    seen = []
    original = MaskedPPO.collect_rollouts

    def spy(self, *args, **kwargs):
        seen.append(Distribution._validate_args)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(MaskedPPO, "collect_rollouts", spy)
    torch.set_num_threads(1)
    weights, before = {}, Distribution._validate_args
    for validate in (True, False):
        monkeypatch.setattr(MaskedPPO, "validate_distribution_args", validate)
        model = MaskedPPO("MlpPolicy", ParallelEnvVecEnv([ScriptedEnv, ScriptedEnv]), n_steps=12, batch_size=8,
                          n_epochs=2, seed=0)
        model.learn(total_timesteps=24 * 6)
        weights[validate] = _weights(model)
        assert Distribution._validate_args is before  # restored after learn()
    assert seen == [True, True, False, False]
    assert all(torch.equal(weights[True][k], weights[False][k]) for k in weights[True])


def test_opponent_policy_drives_other_agents():
    env = ScriptedEnv()
    seen = []

    def opponent(obs):
        seen.append(sorted(obs))
        return {a: 1 for a in obs}

    venv = ParallelEnvVecEnv(env, agents=["a1", "a2"], opponent_policy=opponent)
    assert venv.num_envs == 2
    venv.reset()
    _step(venv)
    assert env.received[-1] == {"a0": 1, "a1": 0, "a2": 0}
    _step(venv)
    _step(venv)  # a0 ended at step 2: the opponent is not asked for it any more
    assert seen == [["a0"], ["a0"]] and "a0" not in env.received[-1]
    with pytest.raises(ValueError, match="opponent_policy"):
        ParallelEnvVecEnv(ScriptedEnv(), agents=["a1"])


def test_seed_reaches_the_env_copies():
    envs = [ScriptedEnv(), ScriptedEnv()]
    venv = ParallelEnvVecEnv(envs)
    venv.seed(7)
    venv.reset()
    assert [e.resets for e in envs] == [[7], [8]]
    for _ in range(6):
        _step(venv)
    assert [e.resets for e in envs] == [[7, None], [8, None]]  # later resets continue the RNG


TINY = PPOConfig(
    env_kwargs=dict(n_cars=2, sensors="lasers7", action_type="discrete", car_collisions=False, max_steps=40),
    n_envs=1, total_timesteps=256, n_steps=64, batch_size=32, n_epochs=2, seed=3, progress_bar=False,
)


def _weights(model):
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


def test_one_seed_gives_identical_weights_race():
    model_a, curve_a = train_ppo("race_v0", TINY)
    model_b, curve_b = train_ppo("race_v0", TINY)
    model_c, _ = train_ppo("race_v0", TINY.replace(seed=4))
    wa, wb, wc = _weights(model_a), _weights(model_b), _weights(model_c)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert not all(torch.equal(wa[k], wc[k]) for k in wa)
    assert curve_a.records == [{**r, "wall_s": a["wall_s"]} for r, a in zip(curve_b.records, curve_a.records)]
    assert curve_a.records and curve_a.records[0]["env_steps"] <= 40


def test_one_seed_gives_identical_weights_with_spare_copies():
    config = TINY.replace(n_envs=2, total_timesteps=512)
    (model_a, curve_a), (model_b, curve_b) = (train_ppo("race_v0", config, spare_copies=1) for _ in range(2))
    wa, wb = _weights(model_a), _weights(model_b)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert curve_a.records == [{**r, "wall_s": a["wall_s"]} for r, a in zip(curve_b.records, curve_a.records)]
    assert curve_a.records and all("cut_short" not in r for r in curve_a.records)


def test_save_load_roundtrip_without_unpickling(tmp_path, monkeypatch):
    from stable_baselines3.common import save_util

    model, _ = train_ppo("race_v0", TINY)
    path = tmp_path / "ppo.zip"
    save(model, path)
    env_name, config = read_saved_config(path)
    assert env_name == "race_v0" and config == TINY

    def no_unpickling(*args, **kwargs):
        raise AssertionError("load() tried to unpickle an object from the checkpoint")

    monkeypatch.setattr(save_util.cloudpickle, "loads", no_unpickling)
    monkeypatch.setattr(save_util.pickle, "loads", no_unpickling)
    loaded = load(path)
    assert isinstance(loaded, MaskedPPO) and loaded.clip_range(1.0) == TINY.clip_range
    obs = np.random.default_rng(0).uniform(0, 1, (5, 8)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    wa, wb = _weights(model), _weights(loaded)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_load_rejects_foreign_files(tmp_path):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not an SB3 PPO checkpoint"):
        load(bad)
    venv = ParallelEnvVecEnv(ScriptedEnv())
    plain = tmp_path / "plain.zip"
    MaskedPPO("MlpPolicy", venv, n_steps=8, batch_size=8).save(plain)  # SB3 zip without our config
    with pytest.raises(ValueError, match="only checkpoints written by"):
        load(plain)


def test_close_is_idempotent_and_closes_copies():
    envs = [ScriptedEnv(), ScriptedEnv()]
    with ParallelEnvVecEnv(envs) as venv:
        venv.reset()
    assert all(e.closed for e in envs)
    venv.close()


def test_config_defaults_and_validation():
    race = PPO_DEFAULTS["race_v0"]
    assert race.net_arch == [64, 64] and race.env_kwargs["track"] == "circuit"
    docs = field_docs()
    assert "total_timesteps" in docs and "net_arch" in docs
    with pytest.raises(ValueError, match="n_steps"):
        PPOConfig(n_steps=0)
    with pytest.raises(ValueError, match="activation"):
        PPOConfig(activation="gelu")
    assert race.replace(env_kwargs={"n_cars": 2}).env_kwargs["track"] == "circuit"


def test_tensorboard_is_optional():
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        venv = ParallelEnvVecEnv(ScriptedEnv())
        with pytest.raises(ImportError, match="pip install tensorboard"):
            build_model(venv, TINY.replace(tensorboard_log="tb"))
    else:
        pytest.skip("tensorboard is installed")


def test_cli_trains_and_saves(tmp_path, capsys):
    path = tmp_path / "cli.zip"
    curve = tmp_path / "curve.csv"
    argv = ["--total-timesteps", "256", "--n-envs", "1", "--n-steps", "64", "--batch-size", "64",
            "--n-epochs", "1", "--no-progress-bar", "--save", str(path), "--curve", str(curve),
            "--env-kwargs", '{"n_cars": 2, "max_steps": 30}']
    assert main(argv) == 0
    assert path.exists() and curve.exists() and curve.with_suffix(".png").exists()
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "total-timesteps" in capsys.readouterr().out
    batched = ["--batched", "--restart", "car", "--total-timesteps", "256", "--n-envs", "2", "--n-steps", "64",
               "--batch-size", "64", "--n-epochs", "1", "--no-progress-bar", "--curve", str(tmp_path / "car.csv"),
               "--env-kwargs", '{"n_cars": 2, "max_steps": 30}']
    assert main(batched) == 0
    rows = (tmp_path / "car.csv").read_text().splitlines()
    assert len(rows) - 1 >= 256 // 30  # a record per car episode: at least one per slot and time limit
    with pytest.raises(SystemExit) as exit_info:  # refused by the argument checks, before training
        main(["--restart", "car", "--total-timesteps", "64", "--n-envs", "1", "--n-steps", "64"])
    assert exit_info.value.code == 2 and "--restart car needs --batched" in capsys.readouterr().err
