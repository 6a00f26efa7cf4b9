"""OpenAIES: the evolution strategy of Salimans et al. 2017 ("Evolution Strategies as a Scalable
Alternative to Reinforcement Learning"), ask/tell, numpy only.

A search distribution N(theta, sigma^2 I) around the mean ``theta``. One ``ask()``/``tell()``
pair is one generation of ``pop_size`` samples in antithetic pairs (§2.2, "mirrored sampling"):
rows ``i`` and ``i + pop_size/2`` are ``theta + sigma eps_i`` and ``theta - sigma eps_i``,
``eps_i ~ N(0, I)``. Fitness shaping (§2.2, their code's ``compute_centered_ranks``): each sample's
fitness is replaced by its centred rank ``u = 0.5 - p / (pop_size - 1)`` (``p`` its position
best-first, ties in population order, NaN rows last), so the best scores 0.5 and the worst -0.5.
The gradient estimate of Algorithm 1/2 is::

    g = 1 / (pop_size * sigma) * sum_i (u_i+ - u_i-) eps_i

and the mean ascends it through the optimiser on ``-g + weight_decay * theta`` (their code's
L2 coefficient): Adam (Kingma & Ba, with bias correction, the paper's choice) or SGD with
momentum ``v = momentum v + (1 - momentum) grad``, ``theta -= learning_rate v``. Their
implementation folds ``1 / sigma`` into the step size; the update here keeps the paper's formula.

The sampling noise ``sigma`` is fixed (the paper does not adapt it). The initial mean is ``init``
(one genome, or the first row of several), zeros without it. ``best_genome`` is the best sample
seen; :attr:`OpenAIES.center` is the mean, the genome the method proposes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import EvolutionStrategy

__all__ = ["OpenAIES", "OpenAIESConfig", "centred_ranks"]


def centred_ranks(order: np.ndarray) -> np.ndarray:
    """Centred ranks in [-0.5, 0.5] from ``order`` (indices best-first, :func:`.base.rank_order`)."""
    n = len(order)
    shaped = np.empty(n, dtype=np.float64)
    shaped[order] = 0.5 - np.arange(n) / (n - 1)
    return shaped


@dataclass
class OpenAIESConfig:
    pop_size: int = 40              # even: pop_size / 2 antithetic pairs
    n_generations: int = 1000
    sigma: float = 0.1              # std of the perturbations
    learning_rate: float = 0.05     # Adam step size / SGD learning rate
    optimizer: str = "adam"         # "adam" | "sgd"
    momentum: float = 0.9           # "sgd"
    beta1: float = 0.9              # "adam"
    beta2: float = 0.999            # "adam"
    epsilon: float = 1e-8           # "adam"
    weight_decay: float = 0.005     # L2 coefficient on theta


class OpenAIES(EvolutionStrategy):
    """Salimans et al. 2017's ES with antithetic sampling and centred ranks; see the module docstring."""

    config_class = OpenAIESConfig

    def __init__(self, n_params, rng, config=None, init=None):
        super().__init__(n_params, rng, config, init)
        self.theta = np.zeros(self.n_params) if self._init is None else self._init[0].copy()
        self.m = np.zeros(self.n_params)  # Adam first moment / SGD velocity
        self.v = np.zeros(self.n_params)  # Adam second moment
        self.steps = 0
        self.noise: np.ndarray | None = None  # (pop_size / 2, n_params) of the pending generation

    def _validate_config(self) -> None:
        c = self.config
        if not isinstance(c.pop_size, (int, np.integer)) or c.pop_size < 2 or c.pop_size % 2:
            raise ValueError(f"OpenAIESConfig.pop_size must be an even int >= 2, got {c.pop_size!r}")
        if c.optimizer not in ("adam", "sgd"):
            raise ValueError(f"OpenAIESConfig.optimizer={c.optimizer!r}; allowed: 'adam', 'sgd'")
        for field in ("sigma", "learning_rate", "epsilon"):
            value = getattr(c, field)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"OpenAIESConfig.{field} must be a finite float > 0, got {value!r}")
        for field in ("momentum", "beta1", "beta2"):
            if not 0.0 <= getattr(c, field) < 1.0:
                raise ValueError(f"OpenAIESConfig.{field} must be in [0, 1), got {getattr(c, field)!r}")
        if not c.weight_decay >= 0:
            raise ValueError(f"OpenAIESConfig.weight_decay must be >= 0, got {c.weight_decay!r}")

    @property
    def center(self) -> np.ndarray:
        """The distribution mean theta."""
        return self.theta.copy()

    def _propose(self) -> np.ndarray:
        c = self.config
        self.noise = self.rng.standard_normal((c.pop_size // 2, self.n_params))
        return np.concatenate([self.theta + c.sigma * self.noise, self.theta - c.sigma * self.noise])

    def gradient(self, order: np.ndarray) -> np.ndarray:
        """The ascent direction g of the module docstring for the pending noise and ``order``."""
        c = self.config
        u = centred_ranks(order)
        half = c.pop_size // 2
        return (u[:half] - u[half:]) @ self.noise / (c.pop_size * c.sigma)

    def _receive(self, population, fitness, order) -> bool:
        c = self.config
        grad = -self.gradient(order) + c.weight_decay * self.theta  # minimised
        self.steps += 1
        if c.optimizer == "adam":
            self.m = c.beta1 * self.m + (1 - c.beta1) * grad
            self.v = c.beta2 * self.v + (1 - c.beta2) * grad**2
            a = c.learning_rate * math.sqrt(1 - c.beta2**self.steps) / (1 - c.beta1**self.steps)
            self.theta = self.theta - a * self.m / (np.sqrt(self.v) + c.epsilon)
        else:
            self.m = c.momentum * self.m + (1 - c.momentum) * grad
            self.theta = self.theta - c.learning_rate * self.m
        self.noise = None
        self.phase = "evolve"
        return True

    def _extra_state(self) -> dict:
        return {"theta": self.theta, "m": self.m, "v": self.v, "steps": self.steps, "noise": self.noise}

    def _load_extra_state(self, d: dict) -> None:
        self.theta, self.m, self.v = d["theta"], d["m"], d["v"]
        self.steps, self.noise = int(d["steps"]), d["noise"]
