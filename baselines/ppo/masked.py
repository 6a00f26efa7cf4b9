"""SB3 PPO that trains only on real transitions: dead VecEnv slots are masked out.

:class:`~baselines.ppo.vec_env.ParallelEnvVecEnv` keeps a slot per agent; after an agent ends
its slot waits (zero observation, reward 0, ``done=True``) until the whole env copy resets,
and ``step_live`` marks those waiting steps False. :class:`MaskedRolloutBuffer` records that
mask for every row it stores and yields minibatches drawn only from the live rows, so the
policy, value and entropy losses and the per-minibatch advantage normalisation never see a
fabricated transition. Any other VecEnv (without ``step_live``) trains exactly as plain PPO.

Speed: during ``learn()`` :class:`MaskedPPO` turns off torch.distributions' argument checks
(``Distribution.set_default_validate_args(False)``, restored afterwards). SB3 builds two
``Categorical`` distributions (MultiDiscrete) for every forward pass, and validating their
logits and every sampled action costs about a fifth of PPO's own time with 2 x 64 networks;
the results are bit-identical (the checks only raise on invalid input; NaN logits still fail
in sampling). Set ``MaskedPPO.validate_distribution_args = True`` to keep the checks.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.type_aliases import RolloutBufferSamples
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper


def live_mask(env: VecEnv | None) -> np.ndarray | None:
    """The ``step_live`` mask of the innermost VecEnv, or None when it has none."""
    while isinstance(env, VecEnvWrapper):
        env = env.venv
    mask = getattr(env, "step_live", None)
    return None if mask is None else np.asarray(mask, dtype=bool)


class MaskedRolloutBuffer(RolloutBuffer):
    """RolloutBuffer whose ``get()`` yields only rows whose transition was real."""

    mask_source: VecEnv | None = None

    def reset(self) -> None:
        self.live = np.ones((self.buffer_size, self.n_envs), dtype=bool)
        super().reset()

    def add(self, *args, **kwargs) -> None:
        mask = live_mask(self.mask_source)
        self.live[self.pos] = True if mask is None else mask
        super().add(*args, **kwargs)

    @property
    def n_live(self) -> int:
        return int(self.live.sum())

    def get(self, batch_size: int | None = None) -> Generator[RolloutBufferSamples, None, None]:
        if not self.full:
            raise RuntimeError("MaskedRolloutBuffer.get() before the buffer is full")
        if not self.generator_ready:
            for name in ("observations", "actions", "values", "log_probs", "advantages", "returns"):
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
            self.generator_ready = True
        # swap_and_flatten puts row (step, env) at env * buffer_size + step.
        live_rows = np.flatnonzero(self.live.swapaxes(0, 1).reshape(-1))
        indices = live_rows[np.random.permutation(len(live_rows))]
        if batch_size is None:
            batch_size = max(len(indices), 1)
        for start in range(0, len(indices), batch_size):
            yield self._get_samples(indices[start : start + batch_size])


class MaskedPPO(PPO):
    """PPO with :class:`MaskedRolloutBuffer`: learns only from live slots' transitions.

    Same arguments as ``stable_baselines3.PPO`` (``rollout_buffer_class`` is fixed).
    ``logger`` gets ``rollout/live_fraction``: the share of rows that were real.
    """

    validate_distribution_args: bool = False
    """torch.distributions argument checks during ``learn()`` (off: faster, identical results)."""

    def __init__(self, *args, **kwargs):
        kwargs["rollout_buffer_class"] = MaskedRolloutBuffer
        super().__init__(*args, **kwargs)

    def learn(self, *args, **kwargs):
        previous = torch.distributions.Distribution._validate_args  # noqa: SLF001 no public getter in torch
        torch.distributions.Distribution.set_default_validate_args(self.validate_distribution_args)
        try:
            return super().learn(*args, **kwargs)
        finally:
            torch.distributions.Distribution.set_default_validate_args(previous)

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps) -> bool:
        rollout_buffer.mask_source = env
        result = super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        if isinstance(rollout_buffer, MaskedRolloutBuffer):
            self.logger.record("rollout/live_fraction", rollout_buffer.n_live / rollout_buffer.live.size)
        return result
