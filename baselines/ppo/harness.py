"""PPO as a harness method: trains on the monitor's environments until the monitor stops it."""

from __future__ import annotations

from baselines.ppo.config import PPO_DEFAULTS


class PPOMethod:
    """SB3 PPO with shared parameters and the per-environment defaults of :data:`PPO_DEFAULTS`.

    The environment arguments of the defaults that the task lets a method choose (cars at
    once, sensors, actions, reward) are taken; everything else is the task's. The training
    budget is the monitor's: ``total_timesteps`` is set out of reach and the monitor's
    ``TrainingStopped`` ends ``learn()``. On hunt-v0 the predator learns against the BBR prey
    (on evade-v0 the prey against the BBR predator: the task's ``extra["role"]``) and offers a
    frozen copy of its current policy for the monitor's evaluations.
    """

    name = "ppo"

    def train(self, task, monitor, seed: int):
        from stable_baselines3.common.callbacks import BaseCallback

        from baselines.ppo.selfplay import FrozenPolicy
        from baselines.ppo.train import train_ppo

        env_name = task.env_module.rsplit(".", 1)[-1]
        defaults = PPO_DEFAULTS[env_name]
        choices = {key: value for key, value in defaults.env_kwargs.items() if key in task.tunable}
        config = defaults.replace(seed=seed, total_timesteps=10**12, progress_bar=False)
        if defaults.role is not None and "role" in task.extra:  # e.g. evade-v0: the prey learns
            config = config.replace(role=task.extra["role"])

        class _Holder(BaseCallback):  # gives the monitor the model being trained
            def _on_step(self) -> bool:
                return True

        holder = _Holder()
        if task.evaluation is not None:
            monitor.register_controller(lambda: FrozenPolicy(holder.model))
        model, _ = train_ppo(lambda: monitor.make_env(**choices), config, callback=holder)
        return model


def ppo() -> PPOMethod:
    return PPOMethod()
