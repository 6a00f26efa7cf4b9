"""PPO as a harness method: trains on the monitor's environments until the monitor stops it.

* ``ppo``: :data:`PPO_DEFAULTS` (race_v0: 2 race_v0 copies x 8 cars through the
  ParallelEnvVecEnv adapter), the method of the published grids.
* ``ppo-batched`` (race tasks): :data:`BATCHED_RACE` (16 races of 8 cars in one simulation,
  128 steps a rollout, 4 spare races recycling the slots of crashed cars), through
  :class:`~baselines.ppo.race_vec_env.RaceVecEnv` on the monitor's
  :meth:`~robo_arena.bench.monitor.LearningCostMonitor.make_race_batch`: the layout
  ``docs/baselines/ppo.md`` measures learning at least as well per agent-step as the default
  one, at about 4.5x its agent-steps per second (``benchmarks/ppo_throughput.py``).
"""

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
    choice_overrides: dict = {}  # tunable environment arguments set over the defaults' (ppo-kth's reward)

    def settings(self) -> dict:
        """What decides a run besides the task and seed (the run store's key hashes it)."""
        if self.choice_overrides:
            return {"ppo_defaults": PPO_DEFAULTS, "choices": dict(self.choice_overrides)}
        return {"ppo_defaults": PPO_DEFAULTS}

    def train(self, task, monitor, seed: int):
        from stable_baselines3.common.callbacks import BaseCallback

        from baselines.ppo.selfplay import FrozenPolicy
        from baselines.ppo.train import train_ppo

        env_name = task.env_name
        defaults = PPO_DEFAULTS[env_name]
        choices = {key: value for key, value in defaults.env_kwargs.items() if key in task.tunable}
        choices.update(self.choice_overrides)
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


# ppo-batched's layout: races, PPO rollout length, spare races (docs/baselines/ppo.md)
BATCHED_RACE = dict(n_races=16, n_steps=128, spare_races=4)


class PPOBatchedMethod:
    """``ppo`` on race tasks with :data:`BATCHED_RACE`: the task's races side by side in one
    simulation that the monitor counts (:class:`~robo_arena.bench.race_batch.MonitoredRaceBatch`).
    PPO's hyper-parameters are ``PPO_DEFAULTS["race_v0"]``'s but ``n_envs`` and ``n_steps``."""

    name = "ppo-batched"

    def settings(self) -> dict:
        """What decides a run besides the task and seed (the run store's key hashes it)."""
        return {"ppo_defaults": PPO_DEFAULTS["race_v0"], "layout": BATCHED_RACE}

    def train(self, task, monitor, seed: int):
        from baselines.ppo.race_vec_env import RaceVecEnv
        from baselines.ppo.train import train_ppo

        if not task.batched:
            raise ValueError(f"ppo-batched trains on race tasks only; task {task.id} runs {task.env_module} "
                             "(use the ppo method)")
        defaults = PPO_DEFAULTS["race_v0"]
        choices = {key: value for key, value in defaults.env_kwargs.items() if key in task.tunable}
        layout = BATCHED_RACE
        config = defaults.replace(seed=seed, total_timesteps=10**12, progress_bar=False, batched=True,
                                  n_envs=layout["n_races"], n_steps=layout["n_steps"])
        batch = monitor.make_race_batch(layout["n_races"] + layout["spare_races"], **choices)
        vec_env = RaceVecEnv(simulation=batch, n_races=layout["n_races"], spare_races=layout["spare_races"])
        model, _ = train_ppo("race_v0", config, vec_env=vec_env)
        return model


def ppo() -> PPOMethod:
    return PPOMethod()


class PPOKthMethod(PPOMethod):
    """``ppo`` with seed 003's RL set-up (§3.4): the ``kth`` reward (+1 a step, -5r within the
    safe distance, -100r at a crash) on the two discrete heads, on race-clean-laps-v1."""

    name = "ppo-kth"
    choice_overrides = {"reward": "kth", "action_type": "discrete"}


def ppo_kth() -> PPOKthMethod:
    return PPOKthMethod()


def ppo_batched() -> PPOBatchedMethod:
    return PPOBatchedMethod()
