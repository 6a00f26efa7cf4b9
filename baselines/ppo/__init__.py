"""SB3 PPO with parameter sharing over same-role agents (see docs/baselines/ppo.md).

* :class:`~baselines.ppo.vec_env.ParallelEnvVecEnv`: a PettingZoo ParallelEnv as an SB3 VecEnv,
  one slot per agent; ended agents' slots wait, marked in ``step_live``.
* :class:`~baselines.ppo.race_vec_env.RaceVecEnv`: race_v0 copies as races of one simulation
  (the same slots, one physics and sensor call a step for every car; ``PPOConfig(batched=True)``).
* :class:`~baselines.ppo.masked.MaskedPPO`: PPO that drops the waiting rows from its batches.
* :class:`~baselines.ppo.config.PPOConfig` and ``PPO_DEFAULTS``; :func:`~baselines.ppo.train.train_ppo`,
  :func:`~baselines.ppo.train.save`, :func:`~baselines.ppo.train.load`.
"""

from baselines.ppo.config import PPO_DEFAULTS, PPOConfig, default_config
from baselines.ppo.masked import MaskedPPO, MaskedRolloutBuffer
from baselines.ppo.race_vec_env import RaceVecEnv
from baselines.ppo.vec_env import ParallelEnvVecEnv

__all__ = [
    "PPO_DEFAULTS", "MaskedPPO", "MaskedRolloutBuffer", "PPOConfig", "ParallelEnvVecEnv", "RaceVecEnv", "default_config",
]
