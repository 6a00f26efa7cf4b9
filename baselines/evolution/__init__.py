"""Environment-agnostic ask/tell evolution algorithms (numpy only).

- :class:`RankGA` (seed 000, Algorithm 1): two evaluations per generation.
- :class:`GA` with :meth:`GA.preset` for seeds 001-004: one evaluation per generation.
- :class:`Coevolution` (seed 004): two GAs against each other's hall of fame,
  master fitness and CIAO graphs.
- :class:`CMAES`: the ``cma`` package's CMA-ES (sep-CMA for large genomes; needs the ``es``
  extra) and :class:`OpenAIES`: Salimans et al. 2017's evolution strategy, the standard ES
  baselines.

All maximise fitness, treat NaN as worst, take a ``numpy.random.Generator`` and
checkpoint through ``state_dict()`` / ``load_state_dict()`` (see :mod:`.base`).
"""
from .base import EvolutionStrategy, load_checkpoint, rank_order, save_checkpoint
from .cmaes import CMAES, CMAESConfig
from .coevolution import Coevolution, CoevolutionConfig
from .ga import GA, PRESETS, GAConfig
from .openai_es import OpenAIES, OpenAIESConfig
from .rankga import RankGA, RankGAConfig

__all__ = ["EvolutionStrategy", "RankGA", "RankGAConfig", "GA", "GAConfig", "PRESETS",
           "Coevolution", "CoevolutionConfig", "CMAES", "CMAESConfig", "OpenAIES", "OpenAIESConfig",
           "rank_order", "save_checkpoint", "load_checkpoint"]
