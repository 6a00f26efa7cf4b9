"""GA: a generational genetic algorithm with elitism, and presets for seeds 001-004.

One ``ask()``/``tell()`` pair is one generation (``pop_size`` evaluations), except for the
optional PRESEL pre-selection round of seed 001 (``phase == "presel"``, ``presel_candidates``
evaluations once, before generation 0). The next population is: the ``n_elite`` best rows,
bit-identical (re-evaluated, so noisy or opponent-dependent fitness is refreshed), then
``pop_size - n_elite`` offspring. ``generation`` counts evaluated populations (the initial one
included), as in seed 004's Listing 1.

Offspring: ``selection`` picks parents ("tournament": best of ``tournament_size`` drawn with
replacement; "truncation": uniformly from the ``n_parents`` best, two distinct ones for
crossover; "equal_share": each of the
``n_parents`` best gets an equal block of offspring, in rank order, as seed 004's
"19 copies per elite individual"). With probability ``crossover_rate`` a child is the
``crossover`` ("uniform", "one_point", "none") of two parents, otherwise a copy of the first;
then ``mutation`` acts per gene with probability ``mutation_rate``:
"gaussian" w += N(0, mutation_scale); "uniform" w += u R, R ~ U[-mutation_scale,
mutation_scale], u ~ U[0, 1] (or ``mutation_u`` if set) (seed 001 Eq. 1); "reset" w ~
U[init_low, init_high] (seed 003). ``mutable = (start, stop)`` limits mutation to those genes
(seed 001's PNN: "the mutation refers only to sign changes", its sign genes). ``bounds`` clips
every offspring gene when set; ``presel_fixed`` (seed 001's PRESEL: a sign and a strength per
synapse, the sign chosen a priori) clips each gene at 0 on its preselected sign's side, so a
strength can shrink to 0 but a sign never changes.

Sources: seed 001 Sec. 2.5 (Khepera navigation), seed 002 Sec. III.B (e-puck rover), seed 003
Sec. 3.5 (KTH thesis, GA vs RL driving), seed 004 Sec. 4.1 and Listing 1 (predator-prey).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .base import EvolutionStrategy

__all__ = ["GA", "GAConfig", "PRESETS"]


@dataclass
class GAConfig:
    pop_size: int = 80
    n_generations: int = 100
    n_elite: int = 12
    selection: str = "tournament"      # "tournament" | "truncation" | "equal_share"
    tournament_size: int = 5
    n_parents: int = 2                 # truncation / equal_share: how many of the best breed
    crossover: str = "one_point"       # "uniform" | "one_point" | "none"
    crossover_rate: float = 0.9
    mutation: str = "uniform"          # "gaussian" | "uniform" | "reset"
    mutation_rate: float = 0.03        # per-gene probability
    mutation_scale: float = 1.0        # gaussian std / uniform half-width R
    mutation_u: float | None = None    # "uniform": fixed u instead of u ~ U[0, 1]
    init_mode: str = "uniform"         # "uniform" U[init_low, init_high] | "presel"
    init_low: float = -1.0
    init_high: float = 1.0
    bounds: tuple | None = (-1.0, 1.0)  # clip offspring genes, or None
    presel_sign: tuple | None = None    # init_mode "presel": a-priori sign per gene (+1/-1)
    presel_candidates: int = 100        # init_mode "presel" without a sign: candidates evaluated once
    presel_fixed: bool = False          # init_mode "presel": signs held fixed (a strength never crosses 0)
    mutable: tuple | None = None        # (start, stop): only genes [start, stop) mutate; None: all


PRESETS = {
    # seed 002: pop 80, 100 generations, elite 12 (10-20 %), crossover 90 %, mutation 3 %.
    "seed002": dict(pop_size=80, n_generations=100, n_elite=12, selection="tournament",
                    tournament_size=5, crossover="one_point", crossover_rate=0.9,
                    mutation="uniform", mutation_rate=0.03, mutation_scale=1.0, mutation_u=1.0,
                    init_mode="uniform", init_low=-1.0, init_high=1.0, bounds=(-1.0, 1.0)),
    # seed 003: k cars a generation, the two longest survivors breed, uniform crossover,
    # a gene is replaced by a fresh random value with probability p; parents kept.
    "seed003": dict(pop_size=10, n_generations=1000, n_elite=2, selection="truncation",
                    n_parents=2, crossover="uniform", crossover_rate=1.0, mutation="reset",
                    mutation_rate=0.05, init_mode="uniform", init_low=-1.0, init_high=1.0, bounds=None),
    # seed 004: 100 individuals, 5 elites + 19 mutants of each, w += 0.05 N(0, 1), no crossover.
    "seed004": dict(pop_size=100, n_generations=500, n_elite=5, selection="equal_share",
                    n_parents=5, crossover="none", crossover_rate=0.0, mutation="gaussian",
                    mutation_rate=1.0, mutation_scale=0.05, init_mode="uniform", init_low=-1.0,
                    init_high=1.0, bounds=None),
    # seed 001: 30 genotypes, 200 generations, RANDOM init U[-2, 2], mutation rate 50 %,
    # PARTIAL mutation w += u R, R ~ U[-0.25, 0.25] (TOTAL: mutation_scale=2.0; PRESEL:
    # init_mode="presel"). No crossover is described; one elite keeps the best.
    "seed001": dict(pop_size=30, n_generations=200, n_elite=1, selection="tournament",
                    tournament_size=2, crossover="none", crossover_rate=0.0, mutation="uniform",
                    mutation_rate=0.5, mutation_scale=0.25, init_mode="uniform", init_low=-2.0,
                    init_high=2.0, bounds=None),
}


class GA(EvolutionStrategy):
    """Elitist generational GA; see the module docstring for operators and presets."""

    config_class = GAConfig

    def __init__(self, n_params, rng, config=None, init=None):
        super().__init__(n_params, rng, config, init)
        self.population: np.ndarray | None = None  # best-first after each tell
        self.fitness: np.ndarray | None = None
        self.sign: np.ndarray | None = None if self.config.presel_sign is None else \
            np.asarray(self.config.presel_sign, dtype=np.float64)
        if self.config.init_mode == "presel" and self.sign is None:
            self.phase = "presel"

    @classmethod
    def preset(cls, name: str, n_params: int, rng: np.random.Generator, init=None, **overrides) -> "GA":
        """A GA with seed ``name``'s operators; GAConfig fields in ``overrides`` win."""
        if name not in PRESETS:
            raise ValueError(f"GA.preset: name={name!r} is unknown; allowed: {sorted(PRESETS)}")
        return cls(n_params, rng, replace(GAConfig(**PRESETS[name]), **overrides), init)

    def _validate_config(self) -> None:
        c = self.config
        choices = {"selection": ("tournament", "truncation", "equal_share"),
                   "crossover": ("uniform", "one_point", "none"),
                   "mutation": ("gaussian", "uniform", "reset"), "init_mode": ("uniform", "presel")}
        for field, allowed in choices.items():
            if getattr(c, field) not in allowed:
                raise ValueError(f"GAConfig.{field}={getattr(c, field)!r}; allowed: {allowed}")
        if not isinstance(c.pop_size, (int, np.integer)) or c.pop_size < 2:
            raise ValueError(f"GAConfig.pop_size must be an int >= 2, got {c.pop_size!r}")
        if not 0 <= c.n_elite < c.pop_size:
            raise ValueError(f"GAConfig.n_elite must be in [0, pop_size), got {c.n_elite!r}")
        if not 1 <= c.n_parents <= c.pop_size or c.tournament_size < 1:
            raise ValueError(f"GAConfig.n_parents / tournament_size out of range: {c.n_parents!r}, {c.tournament_size!r}")
        for field in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= getattr(c, field) <= 1.0:
                raise ValueError(f"GAConfig.{field} must be in [0, 1], got {getattr(c, field)!r}")
        if not c.init_low < c.init_high or c.mutation_scale < 0:
            raise ValueError(f"GAConfig: need init_low < init_high and mutation_scale >= 0, got "
                             f"{c.init_low!r}, {c.init_high!r}, {c.mutation_scale!r}")
        if c.presel_sign is not None and (len(c.presel_sign) != self.n_params
                                          or not np.isin(c.presel_sign, (-1, 1)).all()):
            raise ValueError(f"GAConfig.presel_sign must be {self.n_params} values of +1/-1")
        if c.presel_fixed and (c.init_mode != "presel" or c.presel_sign is None):
            raise ValueError("GAConfig.presel_fixed needs init_mode='presel' and a presel_sign to hold fixed")
        if c.mutable is not None and (len(c.mutable) != 2 or not 0 <= c.mutable[0] < c.mutable[1] <= self.n_params):
            raise ValueError(f"GAConfig.mutable must be (start, stop) with 0 <= start < stop <= {self.n_params}, "
                             f"got {c.mutable!r}")

    def _random(self, n: int) -> np.ndarray:
        c = self.config
        if c.init_mode == "presel" and self.sign is not None:  # seed 001: U[0, 2] with preselected sign
            return self.sign * self.rng.uniform(0.0, c.init_high, size=(n, self.n_params))
        return self.rng.uniform(c.init_low, c.init_high, size=(n, self.n_params))

    def _propose(self) -> np.ndarray:
        c = self.config
        if self.phase == "presel":  # random signs x U[0, high]; the best one's sign is kept
            return self.rng.uniform(-c.init_high, c.init_high, size=(c.presel_candidates, self.n_params))
        if self.phase == "init":
            return self._seeded(self._random(c.pop_size))
        n_kids = c.pop_size - c.n_elite
        first = self._select(n_kids)
        kids = self.population[first]
        if c.crossover != "none":
            if c.selection == "truncation" and c.n_parents > 1:  # two distinct parents
                second = (first + self.rng.integers(1, c.n_parents, size=n_kids)) % c.n_parents
            else:
                second = self._select(n_kids)
            kids = self._crossover(kids, self.population[second])
        kids = self._mutate(kids)
        if c.bounds is not None:
            kids = np.clip(kids, c.bounds[0], c.bounds[1])
        if c.presel_fixed:
            kids = self.sign * np.maximum(self.sign * kids, 0.0)
        return np.concatenate([self.population[: c.n_elite], kids])

    def _select(self, n: int) -> np.ndarray:
        c, rng = self.config, self.rng
        if c.selection == "equal_share":  # best-first, so row index == rank
            return np.repeat(np.arange(c.n_parents), -(-n // c.n_parents))[:n]
        if c.selection == "truncation":
            return rng.integers(0, c.n_parents, size=n)
        return rng.integers(0, len(self.population), size=(n, c.tournament_size)).min(axis=1)

    def _crossover(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        n, g = a.shape
        if self.config.crossover == "uniform":
            take_b = self.rng.random((n, g)) < 0.5
        else:  # one point: genes [cut, g) from b, cut in 1..g-1
            cut = self.rng.integers(1, max(g, 2), size=n)
            take_b = np.arange(g)[None, :] >= cut[:, None]
        take_b &= (self.rng.random(n) < self.config.crossover_rate)[:, None]
        return np.where(take_b, b, a)

    def _mutate(self, x: np.ndarray) -> np.ndarray:
        c, rng = self.config, self.rng
        hit = rng.random(x.shape) < c.mutation_rate
        if c.mutable is not None:
            start, stop = c.mutable
            hit[:, :start] = False
            hit[:, stop:] = False
        if c.mutation == "gaussian":
            step = rng.normal(0.0, c.mutation_scale, size=x.shape)
        elif c.mutation == "uniform":
            u = rng.random(x.shape) if c.mutation_u is None else c.mutation_u
            step = u * rng.uniform(-c.mutation_scale, c.mutation_scale, size=x.shape)
        else:
            return np.where(hit, rng.uniform(c.init_low, c.init_high, size=x.shape), x)
        return np.where(hit, x + step, x)

    def _receive(self, population, fitness, order) -> bool:
        if self.phase == "presel":
            self.sign = np.where(population[order[0]] < 0, -1.0, 1.0)
            self._init = population[order[:1]] if self._init is None else self._init
            self.phase = "init"
            return False
        self.population, self.fitness = population[order], fitness[order]
        self.phase = "evolve"
        return True

    def _extra_state(self) -> dict:
        return {"population": self.population, "fitness": self.fitness, "sign": self.sign}

    def _load_extra_state(self, d: dict) -> None:
        self.population, self.fitness, self.sign = d["population"], d["fitness"], d["sign"]
