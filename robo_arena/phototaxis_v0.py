"""phototaxis_v0: light seeking among obstacles (see :class:`robo_arena.envs.phototaxis.env.PhototaxisEnv`)."""

from pettingzoo.utils.conversions import parallel_to_aec

from robo_arena.envs.phototaxis.env import PhototaxisEnv

raw_env = PhototaxisEnv


def parallel_env(**kwargs) -> PhototaxisEnv:
    """Phototaxis as a PettingZoo ParallelEnv. Arguments: see PhototaxisEnv."""
    return PhototaxisEnv(**kwargs)


def env(**kwargs):
    """Phototaxis as a PettingZoo AEC env (through ``parallel_to_aec``)."""
    return parallel_to_aec(PhototaxisEnv(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
