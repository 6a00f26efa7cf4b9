"""Off-policy SB3 algorithms that store only real transitions of the per-agent slots.

:class:`~baselines.ppo.vec_env.ParallelEnvVecEnv` keeps one slot per car; after a car ends its
slot waits (zero observation, reward 0, ``done=True``) until its whole race restarts, and
``step_live`` marks those steps False. :class:`MaskedReplayBuffer` keeps one flat ring of
transitions and writes only the rows whose slot was live in the step just taken, so the
critic and the actor never sample a fabricated transition; ``buffer_size`` counts real
transitions. A VecEnv without ``step_live`` stores every row, as SB3's ``ReplayBuffer``.

:class:`MaskedSAC`, :class:`MaskedTD3` and :class:`MaskedDQN` are SB3's algorithms with that
buffer. :class:`FlatDiscreteVecEnv` shows DQN, which takes a ``Discrete`` action space only,
race_v0's ``MultiDiscrete([3, 3])`` (steer x throttle) as ``Discrete(9)``: action ``a`` is the
pair ``(a // 3, a % 3)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3 import DQN, SAC, TD3
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from baselines.ppo.masked import live_mask


class MaskedReplayBuffer(ReplayBuffer):
    """A ReplayBuffer of ``buffer_size`` real transitions: rows of waiting slots are not stored.

    The algorithm passes ``n_envs`` (the VecEnv's slots); the buffer itself is one flat ring
    (SB3's layout with one env), so sampling draws uniformly over the stored transitions.
    """

    mask_source: VecEnv | None = None

    def __init__(self, buffer_size: int, observation_space: spaces.Space, action_space: spaces.Space,
                 device: Any = "auto", n_envs: int = 1, optimize_memory_usage: bool = False,
                 handle_timeout_termination: bool = True):
        if optimize_memory_usage:
            raise ValueError("MaskedReplayBuffer: optimize_memory_usage=True is not supported (next observations "
                             "of different slots share no row)")
        super().__init__(buffer_size, observation_space, action_space, device=device, n_envs=1,
                         handle_timeout_termination=handle_timeout_termination)
        self.n_slots = n_envs

    def add(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray, reward: np.ndarray,
            done: np.ndarray, infos: list[dict[str, Any]]) -> None:
        mask = live_mask(self.mask_source)
        rows = np.arange(self.n_slots) if mask is None else np.flatnonzero(mask)
        if rows.size == 0:
            return
        at = (self.pos + np.arange(rows.size)) % self.buffer_size
        self.observations[at, 0] = np.asarray(obs).reshape((self.n_slots, *self.obs_shape))[rows]
        self.next_observations[at, 0] = np.asarray(next_obs).reshape((self.n_slots, *self.obs_shape))[rows]
        self.actions[at, 0] = np.asarray(action).reshape((self.n_slots, self.action_dim))[rows]
        self.rewards[at, 0] = np.asarray(reward)[rows]
        self.dones[at, 0] = np.asarray(done)[rows]
        if self.handle_timeout_termination:
            self.timeouts[at, 0] = [infos[i].get("TimeLimit.truncated", False) for i in rows.tolist()]
        end = self.pos + rows.size
        self.full = self.full or end >= self.buffer_size
        self.pos = end % self.buffer_size


class _Masked:
    """Makes an off-policy algorithm's replay buffer a :class:`MaskedReplayBuffer` fed by its VecEnv."""

    def __init__(self, *args, **kwargs):
        kwargs["replay_buffer_class"] = MaskedReplayBuffer
        super().__init__(*args, **kwargs)

    def collect_rollouts(self, env, callback, train_freq, replay_buffer, *args, **kwargs):
        replay_buffer.mask_source = env
        return super().collect_rollouts(env, callback, train_freq, replay_buffer, *args, **kwargs)


class MaskedSAC(_Masked, SAC):
    """SB3 SAC with :class:`MaskedReplayBuffer`."""


class MaskedTD3(_Masked, TD3):
    """SB3 TD3 with :class:`MaskedReplayBuffer`."""


class MaskedDQN(_Masked, DQN):
    """SB3 DQN with :class:`MaskedReplayBuffer`."""


MASKED = {"sac": MaskedSAC, "td3": MaskedTD3, "dqn": MaskedDQN}


class FlatDiscreteVecEnv(VecEnvWrapper):
    """A VecEnv with a ``MultiDiscrete`` action space seen as one ``Discrete`` space (C order:
    the last component changes fastest). ``step_live`` and every other attribute are the
    wrapped VecEnv's."""

    def __init__(self, venv: VecEnv):
        if not isinstance(venv.action_space, spaces.MultiDiscrete) or venv.action_space.nvec.ndim != 1:
            raise ValueError(f"FlatDiscreteVecEnv: the action space is {venv.action_space}; it needs a "
                             "one-dimensional MultiDiscrete space")
        self.nvec = venv.action_space.nvec.astype(np.int64)
        super().__init__(venv, action_space=spaces.Discrete(int(np.prod(self.nvec))))

    def components(self, actions: np.ndarray) -> np.ndarray:
        """Flat actions (n,) -> their MultiDiscrete rows (n, len(nvec))."""
        return np.stack(np.unravel_index(np.asarray(actions, dtype=np.int64).reshape(-1), self.nvec), axis=-1)

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.components(actions))

    def step_wait(self):
        return self.venv.step_wait()

    def reset(self):
        return self.venv.reset()
