"""rover_v0: the beacon line-following e-puck rover (see :class:`robo_arena.envs.rover.env.RoverEnv`)."""

from pettingzoo.utils.conversions import parallel_to_aec

from robo_arena.envs.rover.env import RoverEnv

raw_env = RoverEnv


def parallel_env(**kwargs) -> RoverEnv:
    """The rover as a PettingZoo ParallelEnv. Arguments: see RoverEnv."""
    return RoverEnv(**kwargs)


def env(**kwargs):
    """The rover as a PettingZoo AEC env (through ``parallel_to_aec``)."""
    return parallel_to_aec(RoverEnv(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
