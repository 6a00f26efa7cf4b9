"""Seed 003's genetic algorithm as its §3.3 and §3.5.1 describe it (``ga-seed003-paper``).

Each generation, k cars drive at once; when all are destroyed, the two that survived longest
are the parents. ``Crossover(father, mother)`` makes one child, each weight from one parent or
the other with even odds; that child is replicated k times and each copy goes through
``Mutate``, which replaces each weight by ``RandomFloat(0 to 1)`` with probability p. No car
of one generation is kept into the next (no elites): the next generation is the k mutated
copies.

The paper leaves open, and this module fixes (each choice named in :class:`KthGAConfig` and on
``docs/baselines/evolution.md``):

* how p changes: "with a probability value p" (§3.5.1) and "changing the mutation probability
  if the car gets stuck" (§6.2). :func:`mutation_probability` lowers p as results improve:
  ``p = max(p_min, p_max * 2 ** -laps)``, ``laps`` the clean laps of the last generation's
  longest survivor; a generation whose best car is stuck before a lap again gets ``p_max``;
* the pseudocode's comparison ``if (p < RandomFloat(0 to 1)) replace`` replaces a weight with
  probability 1 - p; the prose says "with a probability value p it replaces". ``compare=
  "prose"`` (the default) replaces with probability p; ``compare="literal"`` with 1 - p;
* the first generation's weights: "randomly generate weights" (§3.3), no range given:
  U(init_low, init_high), by default U(-1, 1) (U(0, 1), the mutation's range, makes every
  output of a bias-free sigmoid network on non-negative laser distances saturate near 1);
* ties in survival (cars destroyed in the same step): broken by the ``tiebreak`` array
  :meth:`KthGA.tell` is given (the harness passes the race distance), then by slot order.

Variants switch one deviation at a time (``baselines.ga_seed003_paper``): ``n_elite`` > 0 keeps
the two parents into the next generation unmutated; ``children="each"`` draws a fresh crossover
for every child; ``replace_low``/``replace_high`` change the mutation's range; ``p_min ==
p_max`` fixes p.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.errors import UserError

COMPARES = ("prose", "literal")
CHILDREN = ("one", "each")


@dataclass(frozen=True)
class KthGAConfig:
    """Seed 003's GA; every field's source is on docs/baselines/evolution.md."""

    cars: int = 10  # k cars a generation (§3.3: "5 or 10 cars"; Table 4.2's faster: 10)
    n_elite: int = 0  # cars kept unmutated into the next generation (the paper: none)
    children: str = "one"  # "one": one crossover child replicated k times (§3.5.1); "each"
    init_low: float = -1.0
    init_high: float = 1.0
    replace_low: float = 0.0  # Mutate's RandomFloat(0 to 1)
    replace_high: float = 1.0
    p_max: float = 0.05  # mutation probability while no car has lapped
    p_min: float = 0.001  # its floor (about 5 of the 2x64 network's 4,672 weights a child)
    compare: str = "prose"  # "prose": replace with probability p; "literal": with 1 - p

    def __post_init__(self) -> None:
        if not isinstance(self.cars, (int, np.integer)) or isinstance(self.cars, bool) or self.cars < 2:
            raise UserError(f"cars={self.cars!r} is not allowed; allowed: a whole number >= 2 (two parents)")
        if not isinstance(self.n_elite, (int, np.integer)) or not 0 <= self.n_elite <= min(2, self.cars - 1):
            raise UserError(f"n_elite={self.n_elite!r} is not allowed; allowed: 0, 1 or 2 (at most the parents), "
                            f"fewer than cars={self.cars}")
        if self.children not in CHILDREN:
            raise UserError(f"children={self.children!r} is not allowed; allowed: {list(CHILDREN)}")
        if self.compare not in COMPARES:
            raise UserError(f"compare={self.compare!r} is not allowed; allowed: {list(COMPARES)}")
        if not (self.init_low < self.init_high and self.replace_low < self.replace_high):
            raise UserError(f"need init_low < init_high and replace_low < replace_high; got "
                            f"({self.init_low!r}, {self.init_high!r}), ({self.replace_low!r}, {self.replace_high!r})")
        if not 0.0 <= self.p_min <= self.p_max <= 1.0:
            raise UserError(f"p_min={self.p_min!r}, p_max={self.p_max!r} are not allowed; allowed: "
                            "0 <= p_min <= p_max <= 1")


def mutation_probability(config: KthGAConfig, laps: int) -> float:
    """p for the next generation: ``p_max`` halved for each clean lap the last generation's
    longest survivor drove, never below ``p_min``."""
    return max(config.p_min, config.p_max * 0.5 ** max(int(laps), 0))


class KthGA:
    """Ask/tell form of seed 003's GA: :meth:`ask` gives the k genomes to race,
    :meth:`tell` takes how long each survived (and the tie-break and laps)."""

    def __init__(self, n_params: int, rng: np.random.Generator, config: KthGAConfig = KthGAConfig()):
        self.n_params = int(n_params)
        self.rng = rng
        self.config = config
        self.generation = 0
        self.p = config.p_max
        self.parents: np.ndarray | None = None  # (2, n_params), longest survivor first
        self.population = rng.uniform(config.init_low, config.init_high, size=(config.cars, self.n_params))

    def ask(self) -> np.ndarray:
        """This generation's k genomes (a copy)."""
        return self.population.copy()

    def tell(self, survival, tiebreak=None, laps=None) -> None:
        """``survival[i]``: how long car i stayed on the track; ``tiebreak[i]`` orders cars that
        survived equally (larger first; then the lower slot); ``laps[i]``: its clean laps (sets p)."""
        k = self.config.cars
        survival = np.asarray(survival, float)
        tiebreak = np.zeros(k) if tiebreak is None else np.asarray(tiebreak, float)
        laps = np.zeros(k) if laps is None else np.asarray(laps)
        for name, values in (("survival", survival), ("tiebreak", tiebreak), ("laps", laps)):
            if values.shape != (k,):
                raise ValueError(f"{name} must have one value per car ({k}), got shape {values.shape}")
        order = np.lexsort((np.arange(k), -tiebreak, -survival))  # longest first, ties: tiebreak, slot
        self.parents = self.population[order[:2]].copy()
        self.p = mutation_probability(self.config, int(laps[order[0]]))
        self.population = self._next_generation()
        self.generation += 1

    def crossover(self) -> np.ndarray:
        """One child of the two parents: each weight from the father or the mother, even odds."""
        father, mother = self.parents
        return np.where(self.rng.integers(0, 2, size=self.n_params) == 1, father, mother)

    def mutate(self, genomes: np.ndarray) -> np.ndarray:
        """Each weight replaced by U(replace_low, replace_high) with probability p (``compare=
        "prose"``) or 1 - p (``"literal"``: the pseudocode's ``p < RandomFloat``)."""
        c = self.config
        draws = self.rng.random(genomes.shape)
        replace = draws < self.p if c.compare == "prose" else self.p < draws
        fresh = self.rng.uniform(c.replace_low, c.replace_high, size=genomes.shape)
        return np.where(replace, fresh, genomes)

    def _next_generation(self) -> np.ndarray:
        c = self.config
        n_children = c.cars - c.n_elite
        if c.children == "one":
            children = np.repeat(self.crossover()[None], n_children, axis=0)
        else:
            children = np.stack([self.crossover() for _ in range(n_children)])
        return np.concatenate([self.parents[: c.n_elite], self.mutate(children)])
