"""The recipes of docs/integrations.md, as a user would run them with clients no one here wrote:
TorchRL's ``PettingZooWrapper`` and Tianshou's ``PettingZooEnv`` roll out on every env, and the
PettingZoo -> SuperSuit -> SB3 tutorial recipe trains 4,096 steps on every env. Each test skips
when its client is not installed (``pip install -e ".[integrations]"`` brings them)."""

import importlib
import inspect

import numpy as np
import pytest

# Small versions of each env (short episodes, so that rollouts cross several of them).
ENVS = {
    "race_v0": dict(n_cars=2, max_cycles=100),
    "predator_prey_v0": dict(max_cycles=100),
    "rover_v0": dict(max_cycles=100),
    "phototaxis_v0": dict(max_cycles=100),
}


def env_module(name: str):
    return importlib.import_module(f"robo_arena.{name}")


# ---------------------------------------------------------------- TorchRL
def numeric_infos(env):
    """The recipe's wrapper for TorchRL, which makes a tensor of every info entry: keep the
    entries whose value at reset is a number or a bool (drops e.g. race's ``lap_times`` list and
    rover's ``route``, None or a letter)."""
    from pettingzoo.utils.wrappers import BaseParallelWrapper

    class NumericInfos(BaseParallelWrapper):
        def reset(self, seed=None, options=None):
            observations, infos = self.env.reset(seed=seed, options=options)
            self.keys = {agent: [k for k, v in info.items() if isinstance(v, (bool, int, float, np.number))]
                         for agent, info in infos.items()}
            return observations, self._keep(infos)

        def step(self, actions):
            *results, infos = self.env.step(actions)
            return (*results, self._keep(infos))

        def _keep(self, infos):
            return {agent: {k: info[k] for k in self.keys[agent]} for agent, info in infos.items()}

    return NumericInfos(env)


@pytest.mark.parametrize("name", ENVS)
def test_torchrl_pettingzoo_wrapper_rolls_out(name):
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    env = PettingZooWrapper(env=numeric_infos(env_module(name).parallel_env(**ENVS[name])), use_mask=True,
                            done_on_any=False, return_state=True, seed=0)
    check_env_specs(env)
    rollout = env.rollout(1000, break_when_any_done=False)  # resets itself at each episode's end
    assert rollout.batch_size == (1000,)
    assert int(rollout["next", "done"].sum()) >= 10  # 1000 steps of episodes of at most 100 steps
    for group, agents in env.group_map.items():
        observations = rollout[group, "observation"]
        assert observations.shape[:2] == (1000, len(agents)) and bool(observations.isfinite().all())


# ---------------------------------------------------------------- Tianshou
@pytest.mark.parametrize("name", ENVS)
def test_tianshou_pettingzoo_env_collects(name):
    pytest.importorskip("tianshou")
    from tianshou.algorithm.algorithm_base import RandomActionPolicy
    from tianshou.algorithm.multiagent.marl import MultiAgentPolicy
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv, PettingZooEnv

    def make():
        return PettingZooEnv(env_module(name).env(**ENVS[name]))

    envs = DummyVectorEnv([make, make])
    probe = make()
    policy = MultiAgentPolicy({agent: RandomActionPolicy(probe.action_space) for agent in probe.agents})
    buffer = VectorReplayBuffer(4000, len(envs))
    result = Collector(policy, envs, buffer).collect(n_step=2000, reset_before_collect=True)
    assert result.n_collected_steps == 2000 and len(buffer) == 2000
    assert result.n_collected_episodes >= 2000 // (100 * len(probe.agents)) - len(envs)
    assert np.isfinite(buffer.obs.obs).all()


# ---------------------------------------------------------------- SuperSuit + SB3
def patched_black_death(ss):
    """SuperSuit's ``black_death_v3`` with the one-line fix (3.9.3-3.11.0 end the episode only when
    every agent is terminated *and* truncated: ``&`` for ``|``), compiled from its own source."""
    from supersuit.multiagent_wrappers import black_death

    source = inspect.getsource(black_death).replace("(terminations & truncations).all()",
                                                    "(terminations | truncations).all()")
    namespace = dict(vars(black_death))
    exec(compile(source, black_death.__file__, "exec"), namespace)
    return namespace["black_death_v3"]


@pytest.fixture
def one_torch_thread():
    """A small MLP trains fastest on one thread (and does not fight the envs for the cores)."""
    torch = pytest.importorskip("torch")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("name", ENVS)
def test_supersuit_sb3_tutorial_recipe_trains(name, one_torch_thread):
    ss = pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.ppo import MlpPolicy

    env = env_module(name).parallel_env(**ENVS[name])
    env.reset(seed=0)
    env = patched_black_death(ss)(env)
    env = ss.pettingzoo_env_to_vec_env_v1(env)
    env = ss.concat_vec_envs_v1(env, 2, num_cpus=1, base_class="stable_baselines3")  # copies the env
    # no PPO(seed=...): SuperSuit's ConcatVecEnv has no seed(); the env.reset(seed=0) above seeds it
    model = PPO(MlpPolicy, env, verbose=0, learning_rate=1e-3, batch_size=256, n_steps=4096 // env.num_envs // 2)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=4096)
    assert model.num_timesteps == 4096
    assert any(not bool((a == b).all()) for a, b in zip(before, model.policy.parameters()))  # it trained
    observations = env.reset()
    actions, _ = model.predict(observations, deterministic=True)
    assert actions.shape == (env.num_envs, *env.action_space.shape)
    env.close()
