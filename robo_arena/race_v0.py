"""race_v0: multi-car race on a walled track (see :class:`robo_arena.envs.race.env.RaceEnv`)."""

from pettingzoo.utils.conversions import parallel_to_aec

from robo_arena.envs.race.batch import RaceBatch
from robo_arena.envs.race.env import RaceEnv

raw_env = RaceEnv


def parallel_env(**kwargs) -> RaceEnv:
    """The race as a PettingZoo ParallelEnv. Arguments: see RaceEnv."""
    return RaceEnv(**kwargs)


def env(**kwargs):
    """The race as a PettingZoo AEC env (through ``parallel_to_aec``)."""
    return parallel_to_aec(RaceEnv(**kwargs))


def batch_env(n_races: int = 1, **kwargs) -> RaceBatch:
    """``n_races`` races of ``race_v0(**kwargs)`` side by side, driven with numpy arrays (see
    :class:`~robo_arena.envs.race.batch.RaceBatch`). The arguments are checked as race_v0's;
    ``n_races`` is an int >= 1, and more than one race needs a fixed track (not "random")."""
    return RaceBatch(RaceEnv(**kwargs), n_races)


__all__ = ["batch_env", "env", "parallel_env", "raw_env"]
