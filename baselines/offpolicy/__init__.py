"""SB3 off-policy baselines beside PPO: SAC and TD3 on continuous race actions, DQN on discrete ones.

They train on the same per-agent slots as PPO (:class:`~baselines.ppo.vec_env.ParallelEnvVecEnv`,
parameter sharing over the cars) and never learn from a waiting slot's fabricated rows
(:class:`~baselines.offpolicy.masked.MaskedReplayBuffer`). See docs/baselines/sb3_offpolicy.md.

* :mod:`~baselines.offpolicy.config`: :class:`OffPolicyConfig` and ``OFFPOLICY_DEFAULTS``;
* :mod:`~baselines.offpolicy.masked`: the masked replay buffer, MaskedSAC / MaskedTD3 /
  MaskedDQN and the flat-discrete adapter DQN needs;
* :mod:`~baselines.offpolicy.model`: build a model, ``save`` / ``load`` without unpickling;
* :mod:`~baselines.offpolicy.harness`: the harness methods ``sac``, ``td3`` and ``dqn``.
"""
