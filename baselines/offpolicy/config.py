"""The off-policy methods' configuration: one frozen dataclass and the defaults of each algorithm.

Hyper-parameters are Stable-Baselines3's own defaults (SB3 2.9's ``SAC``, ``TD3`` and ``DQN``
constructors), with three named exceptions that SB3 leaves to the user:

* TD3's exploration noise: SB3's default is none, which leaves a deterministic policy with no
  exploration after the warm-up; the rl-zoo's ``NormalActionNoise`` with sigma 0.1 (its TD3
  setting for most continuous tasks) is used.
* DQN's epsilon schedule: SB3 decays it over ``exploration_fraction`` (0.1) of the
  ``total_timesteps`` given to ``learn()``; the harness stops training by the monitor, not by
  ``total_timesteps``, so the decay is over the same fraction of the run's budget (the
  monitor's, in agent-steps: here every slot-step is an agent-step).
* The layout: 16 copies of one car (16 slots of one shared policy), so no slot ever waits for
  its race's last car (with PPO's 2 copies of 8 cars a car that keeps driving holds 7 waiting
  slots, and SB3's gradient step per VecEnv step is then paid for by a few real transitions).
  The environment choices are PPO's (``PPO_DEFAULTS["race_v0"]``) where the task lets a method
  make them: lasers7 sensors, the ``progress`` reward; continuous actions for SAC and TD3, the
  3 x 3 discrete actions (as one ``Discrete(9)``) for DQN. SB3's ``train_freq`` and
  ``gradient_steps`` count VecEnv steps, so SAC and TD3 make one gradient step per 16
  agent-steps, DQN one per 64.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

ALGORITHMS = ("sac", "td3", "dqn")
ACTION_TYPE = {"sac": "continuous", "td3": "continuous", "dqn": "discrete"}
TOTAL_TIMESTEPS = 10**12  # learn()'s horizon: out of reach, the monitor stops training


@dataclass(frozen=True)
class OffPolicyConfig:
    """Everything an off-policy run needs besides the task and the seed."""

    algorithm: str
    """sac, td3 or dqn."""
    env_kwargs: dict[str, Any]
    """The race_v0 arguments the method asks for (only those the task lets it choose are taken)."""
    hyperparameters: dict[str, Any]
    """Keyword arguments of the SB3 constructor (SB3's defaults, listed in full)."""
    net_arch: list[int]
    """Hidden layers of the actor and the critic (or of the Q-network)."""
    n_envs: int = 16
    """Copies of the environment stepped together; slots = copies x cars."""
    action_noise_sigma: float | None = None
    """TD3: standard deviation of the Gaussian exploration noise on the [-1, 1]-scaled action."""
    exploration_fraction: float | None = None
    """DQN: the share of the run's budget over which epsilon falls from exploration_initial_eps
    to exploration_final_eps."""
    torch_threads: int = 1
    """torch.set_num_threads; 1 keeps runs bit-reproducible."""
    device: str = "cpu"
    """Torch device (small networks: the CPU)."""

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"OffPolicyConfig.algorithm={self.algorithm!r}; allowed: {list(ALGORITHMS)}")
        if not isinstance(self.n_envs, int) or isinstance(self.n_envs, bool) or self.n_envs < 1:
            raise ValueError(f"OffPolicyConfig.n_envs={self.n_envs!r}; must be an integer >= 1")
        if not self.net_arch or any(not isinstance(w, int) or w < 1 for w in self.net_arch):
            raise ValueError(f"OffPolicyConfig.net_arch={self.net_arch!r}; must be a non-empty list of positive ints")
        if (self.algorithm == "dqn") != (self.exploration_fraction is not None):
            raise ValueError(f"OffPolicyConfig.exploration_fraction={self.exploration_fraction!r}: DQN needs it "
                             "(a number in (0, 1]), SAC and TD3 take None")
        if self.exploration_fraction is not None and not 0 < self.exploration_fraction <= 1:
            raise ValueError(f"OffPolicyConfig.exploration_fraction={self.exploration_fraction!r}; allowed: (0, 1]")

    def replace(self, **changes) -> "OffPolicyConfig":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "OffPolicyConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"OffPolicyConfig: unknown fields {unknown}; allowed: {sorted(names)}")
        return cls(**data)

    def sb3_kwargs(self, budget: int) -> dict[str, Any]:
        """The constructor's keyword arguments for a run of ``budget`` slot-steps (DQN's
        exploration_fraction of the budget as SB3's fraction of :data:`TOTAL_TIMESTEPS`)."""
        kwargs = dict(self.hyperparameters)
        if self.exploration_fraction is not None:
            kwargs["exploration_fraction"] = self.exploration_fraction * budget / TOTAL_TIMESTEPS
        return kwargs


def _race_env(algorithm: str) -> dict[str, Any]:
    """PPO_DEFAULTS["race_v0"]'s environment choices with the algorithm's action type."""
    return dict(n_cars=1, sensors="lasers7", action_type=ACTION_TYPE[algorithm], reward="progress")


# SB3 2.9's defaults, written out so that a change of SB3's defaults cannot change a run silently
_SAC = dict(learning_rate=3e-4, buffer_size=1_000_000, learning_starts=100, batch_size=256, tau=0.005,
            gamma=0.99, train_freq=1, gradient_steps=1, ent_coef="auto", target_update_interval=1,
            target_entropy="auto")
_TD3 = dict(learning_rate=1e-3, buffer_size=1_000_000, learning_starts=100, batch_size=256, tau=0.005,
            gamma=0.99, train_freq=1, gradient_steps=1, policy_delay=2, target_policy_noise=0.2,
            target_noise_clip=0.5)
_DQN = dict(learning_rate=1e-4, buffer_size=1_000_000, learning_starts=100, batch_size=32, tau=1.0,
            gamma=0.99, train_freq=4, gradient_steps=1, target_update_interval=10_000,
            exploration_initial_eps=1.0, exploration_final_eps=0.05, max_grad_norm=10)

OFFPOLICY_DEFAULTS: dict[str, OffPolicyConfig] = {
    "sac": OffPolicyConfig("sac", _race_env("sac"), _SAC, net_arch=[256, 256]),
    "td3": OffPolicyConfig("td3", _race_env("td3"), _TD3, net_arch=[400, 300], action_noise_sigma=0.1),
    "dqn": OffPolicyConfig("dqn", _race_env("dqn"), _DQN, net_arch=[64, 64], exploration_fraction=0.1),
}
