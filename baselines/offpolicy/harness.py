"""SAC, TD3 and DQN as harness methods: they train on the monitor's race_v0 copies until it stops them.

Each trains one policy shared by every car of ``n_envs`` monitored race_v0 copies (the slots
of :class:`~baselines.ppo.vec_env.ParallelEnvVecEnv`, as the ``ppo`` method does), with the
defaults of :data:`~baselines.offpolicy.config.OFFPOLICY_DEFAULTS`; of their environment
choices only those the task lets a method make are taken. The monitor counts what training
costs and ends ``learn()`` with ``TrainingStopped``. The methods fit the race tasks whose
action type is the method's choice (``baselines.registration``); any other task is refused.
"""

from __future__ import annotations

from baselines.offpolicy.config import OFFPOLICY_DEFAULTS, TOTAL_TIMESTEPS, OffPolicyConfig
from robo_arena.errors import UserError


class OffPolicyMethod:
    """An SB3 off-policy algorithm with shared parameters over the race's cars."""

    def __init__(self, config: OffPolicyConfig):
        self.config = config
        self.name = config.algorithm

    def settings(self) -> dict:
        """What decides a run besides the task and seed (the run store's key hashes it)."""
        return {"offpolicy": self.config.to_dict()}

    def choices(self, task) -> dict:
        """The environment choices the task lets the method make (its action type must be one)."""
        allowed = task.tunable.get("action_type", ())
        wanted = self.config.env_kwargs["action_type"]
        if not task.env_module.endswith("race_v0") or wanted not in allowed:
            raise UserError(f"method {self.name!r} needs race_v0 with action_type={wanted!r} as the method's "
                            f"choice; task {task.id} runs {task.env_module} with action_type choices "
                            f"{list(allowed) or 'none'}")
        return {key: value for key, value in self.config.env_kwargs.items() if key in task.tunable}

    def build(self, task, monitor, seed: int):
        """The seeded model on ``config.n_envs`` monitored copies of the task's environment (the
        VecEnv is ``model.env``; ``model.robo_arena_offpolicy`` holds what :func:`~baselines.offpolicy.model.save` stores)."""
        from baselines.offpolicy.model import build_model, wrap_for
        from baselines.ppo.vec_env import ParallelEnvVecEnv

        choices = self.choices(task)
        vec_env = wrap_for(self.config, ParallelEnvVecEnv(
            [lambda: monitor.make_env(**choices) for _ in range(self.config.n_envs)]))
        model = build_model(self.config, vec_env, seed, monitor.budget)
        model.robo_arena_offpolicy = {"config": self.config.to_dict(), "env_kwargs": {**task.env_kwargs, **choices},
                                      "budget": monitor.budget}
        return model

    def train(self, task, monitor, seed: int):
        model = self.build(task, monitor, seed)
        try:
            model.learn(total_timesteps=TOTAL_TIMESTEPS)
        finally:
            model.env.close()
        return model


def sac() -> OffPolicyMethod:
    return OffPolicyMethod(OFFPOLICY_DEFAULTS["sac"])


def td3() -> OffPolicyMethod:
    return OffPolicyMethod(OFFPOLICY_DEFAULTS["td3"])


def dqn() -> OffPolicyMethod:
    return OffPolicyMethod(OFFPOLICY_DEFAULTS["dqn"])
