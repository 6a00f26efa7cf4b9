"""CMAES: the ``cma`` package's CMA-ES (Hansen) behind the project's ask/tell interface.

One ``ask()``/``tell()`` pair is one generation of ``pop_size`` samples of
``cma.CMAEvolutionStrategy``. The search starts at ``x0`` (``init``: one genome, or the first row
of several; zeros without it) with step size ``sigma0``. Fitness is maximised and may have several
criteria (see :mod:`.base`); cma minimises, so it is told each sample's rank (0 = best, NaN rows
last). CMA-ES uses the ranking only, so this gives the same update as telling it the negated
fitness.

Large genomes use sep-CMA (Ros & Hansen 2008, cma's ``CMA_diagonal`` option): a diagonal covariance
matrix, linear time and memory in ``n_params`` and a learning rate about ``n_params`` times larger.
A full covariance matrix has ``n_params**2 / 2`` entries to learn from ``pop_size`` samples a
generation, which the harness budgets cannot feed for the race's 4866-gene network.
``diagonal=None`` picks sep-CMA when ``n_params > SEP_CMA_THRESHOLD``.

Samples are drawn from the algorithm's ``numpy.random.Generator`` (cma's ``randn`` option), so a
run is a function of its seed and cma's global ``numpy.random`` seeding is switched off. cma's own
termination criteria are not consulted: the caller (the harness budget, or ``n_generations``)
decides when to stop.

Checkpoints: cma's state is a Python object that only pickle can store, and checkpoints here never
pickle, so :meth:`CMAES.state_dict` raises ``NotImplementedError``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import EvolutionStrategy

__all__ = ["CMAES", "CMAESConfig", "SEP_CMA_THRESHOLD", "default_pop_size"]

SEP_CMA_THRESHOLD = 1000
"""Genomes with more genes than this use sep-CMA when ``CMAESConfig.diagonal`` is None."""


def default_pop_size(n_params: int) -> int:
    """cma's default population size, ``4 + floor(3 ln n)``."""
    return 4 + int(3 * math.log(n_params))


@dataclass
class CMAESConfig:
    pop_size: int | None = None     # None: cma's default 4 + floor(3 ln n_params)
    n_generations: int = 1000
    sigma0: float = 0.5             # initial step size (std of every gene's sampling)
    diagonal: bool | None = None    # sep-CMA; None: when n_params > SEP_CMA_THRESHOLD


class CMAES(EvolutionStrategy):
    """CMA-ES / sep-CMA-ES of the ``cma`` package; see the module docstring."""

    config_class = CMAESConfig

    def __init__(self, n_params, rng, config=None, init=None):
        super().__init__(n_params, rng, config, init)
        import cma

        c = self.config
        self.pop_size = default_pop_size(self.n_params) if c.pop_size is None else int(c.pop_size)
        self.diagonal = self.n_params > SEP_CMA_THRESHOLD if c.diagonal is None else bool(c.diagonal)
        x0 = np.zeros(self.n_params) if self._init is None else self._init[0]
        options = {"popsize": self.pop_size, "CMA_diagonal": self.diagonal,
                   "randn": lambda *shape: self.rng.standard_normal(shape), "seed": np.nan,
                   "verbose": -9, "verb_log": 0, "verb_disp": 0}
        self.es = cma.CMAEvolutionStrategy(x0, float(c.sigma0), options)
        self._asked: list | None = None

    def _validate_config(self) -> None:
        c = self.config
        if c.pop_size is not None and (not isinstance(c.pop_size, (int, np.integer)) or c.pop_size < 2):
            raise ValueError(f"CMAESConfig.pop_size must be None or an int >= 2, got {c.pop_size!r}")
        if not (isinstance(c.sigma0, (int, float)) and math.isfinite(c.sigma0) and c.sigma0 > 0):
            raise ValueError(f"CMAESConfig.sigma0 must be a finite float > 0, got {c.sigma0!r}")
        if c.diagonal not in (None, True, False):
            raise ValueError(f"CMAESConfig.diagonal={c.diagonal!r}; allowed: None, True, False")

    @property
    def center(self) -> np.ndarray:
        """The distribution mean (cma's ``mean``): the genome CMA-ES currently proposes."""
        return np.array(self.es.mean, dtype=np.float64)

    @property
    def sigma(self) -> float:
        return float(self.es.sigma)

    def _propose(self) -> np.ndarray:
        self._asked = self.es.ask()
        return np.array(self._asked, dtype=np.float64)

    def _receive(self, population, fitness, order) -> bool:
        ranks = np.empty(len(order), dtype=np.float64)
        ranks[order] = np.arange(len(order))
        self.es.tell(self._asked, ranks.tolist())
        self._asked = None
        self.phase = "evolve"
        return True

    def state_dict(self) -> dict:
        raise NotImplementedError("CMAES cannot be checkpointed: cma's state is a Python object that "
                                  "only pickle stores, and checkpoints never pickle")

    def load_state_dict(self, d: dict) -> None:
        raise NotImplementedError("CMAES cannot be checkpointed (see CMAES.state_dict)")
