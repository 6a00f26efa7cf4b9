"""The race's BBR baseline: the heuristic driver that lives beside race_v0.

:class:`RaceBBR` and :class:`RaceBBRParams` are :mod:`robo_arena.envs.race.heuristic`'s own
classes under the names the baselines have always used.
"""

from robo_arena.envs.race.heuristic import FRONT_SECTORS, SECTOR_BEARINGS, RaceBBR, RaceBBRParams

__all__ = ["FRONT_SECTORS", "SECTOR_BEARINGS", "RaceBBR", "RaceBBRParams"]
