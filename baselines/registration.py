"""This repository's learning methods, registered with the harness.

``pyproject.toml`` names :func:`register` in the entry-point group ``robo_arena.methods``, so
:mod:`robo_arena.bench.registry` calls it the first time a method is looked up (``robo-arena
list``, ``train``, ``bench``, a grid worker). Each method is built only when a run needs it
(its module, and torch for PPO, is imported then), and declares the environments it trains on.
"""

from __future__ import annotations

import importlib

from robo_arena.bench.method_fit import drives
from robo_arena.bench.registry import register_findings, register_method

RACE = ("robo_arena.race_v0",)
PREDATOR_PREY = ("robo_arena.predator_prey_v0",)
ROVER = ("robo_arena.rover_v0",)
PHOTOTAXIS = ("robo_arena.phototaxis_v0",)
ALL_ENVIRONMENTS = RACE + PREDATOR_PREY + ROVER + PHOTOTAXIS  # the environments with PPO_DEFAULTS

_HARNESS = "baselines.harness_methods"
# name -> (factory "module:function", environments, description)
METHODS = {
    "ga-seed003": (f"{_HARNESS}:ga_seed003", RACE, "seed 003's GA, 10 cars a generation, lasers7, discrete actions"),
    "ga-seed003-c5": (f"{_HARNESS}:ga_seed003_c5", RACE, "ga-seed003 with 5 cars a generation"),
    "rankga-seed000": (f"{_HARNESS}:rankga_seed000", RACE, "seed 000's RankGA, 8 cars a race, torcs sensors"),
    **{
        f"rankga-seed000-k{k}": (f"{_HARNESS}:rankga_seed000_k{k}", RACE, f"rankga-seed000 with {k} car{'s' if k > 1 else ''} a race")
        for k in (1, 2, 4, 10, 16)
    },
    "rankga-seed000-centred": (f"{_HARNESS}:rankga_seed000_centred", RACE,
                               "rankga-seed000 with re-centred network inputs"),
    "ga-seed004": (f"{_HARNESS}:ga_seed004", PREDATOR_PREY,
                   "seed 004's GA evolving one side's recurrent network against the other side's BBR"),
    "ga-seed004-light": (f"{_HARNESS}:ga_seed004_light", PREDATOR_PREY, "ga-seed004 with the ambient-light inputs"),
    "ga-seed004-modular": (f"{_HARNESS}:ga_seed004_modular", PREDATOR_PREY,
                           "ga-seed004's modular network with light inputs (setup C)"),
    "coevolution-seed004": (f"{_HARNESS}:coevolution_seed004", PREDATOR_PREY,
                            "seed 004's co-evolution of predators and prey"),
    "ga-seed002": (f"{_HARNESS}:ga_seed002", ROVER, "seed 002's GA on its MLP over the front6 sensors"),
    "ga-seed001-trnn": (f"{_HARNESS}:ga_seed001_trnn", PHOTOTAXIS,
                        "seed 001's GA on its TRNN (PRESEL init, PARTIAL mutation)"),
    "ga-seed001-trnn-random": (f"{_HARNESS}:ga_seed001_trnn_random", PHOTOTAXIS, "ga-seed001-trnn with RANDOM init"),
    "ga-seed001-trnn-total": (f"{_HARNESS}:ga_seed001_trnn_total", PHOTOTAXIS, "ga-seed001-trnn with TOTAL mutation"),
    "ga-seed001-trnn-random-total": (f"{_HARNESS}:ga_seed001_trnn_random_total", PHOTOTAXIS,
                                     "ga-seed001-trnn with RANDOM init and TOTAL mutation"),
    "ga-seed001-pnn": (f"{_HARNESS}:ga_seed001_pnn", PHOTOTAXIS, "seed 001's GA on its plastic PNN"),
    # the papers' methods as literally as their texts allow (docs/baselines/evolution.md, issue 24)
    "ga-seed001-trnn-paper": (f"{_HARNESS}:ga_seed001_trnn_paper", PHOTOTAXIS,
                              "seed 001's TRNN_PRESEL_MUTPAR: designer's signs held fixed, best selected, 200 generations"),
    "ga-seed001-pnn-paper": (f"{_HARNESS}:ga_seed001_pnn_paper", PHOTOTAXIS,
                             "seed 001's PNN: sign-only mutation, best selected, 200 generations"),
    "ga-seed002-paper": (f"{_HARNESS}:ga_seed002_paper", ROVER, "ga-seed002 with 300 ms actions, 100 generations"),
    "coevolution-seed004-paper": (f"{_HARNESS}:coevolution_seed004_paper", PREDATOR_PREY,
                                  "seed 004's co-evolution: 100 = 5 elites x 19 mutants (+5), 4 epochs, depth 1, "
                                  "500 generations"),
    "coevolution-seed004-paper-d10": (f"{_HARNESS}:coevolution_seed004_paper_d10", PREDATOR_PREY,
                                      "coevolution-seed004-paper with a depth-10 hall of fame"),
    "rankga-seed000-paper": (f"{_HARNESS}:rankga_seed000_paper", RACE,
                             "seed 000's RankGA, Table 3 read as R = 50, K = 35, 40 generations"),
    "rankga-seed000-paper-decimal": (f"{_HARNESS}:rankga_seed000_paper_decimal", RACE,
                                     "rankga-seed000-paper with R = 5.0, K = 3.5"),
    "cmaes": ("baselines.es_methods:cmaes", ALL_ENVIRONMENTS,
              "CMA-ES (the cma package; sep-CMA above 1000 genes) on the task's GA controller"),
    "openai-es": ("baselines.es_methods:openai_es", ALL_ENVIRONMENTS,
                  "Salimans et al. 2017's OpenAI-ES on the task's GA controller"),
    "ga-seed003-paper": ("baselines.ga_seed003_paper:ga_seed003_paper", RACE,
                         "seed 003's GA as its text describes it (survival, one child x 10, U(0, 1) mutation)"),
    "ga-seed003-paper-c5": ("baselines.ga_seed003_paper:ga_seed003_paper_c5", RACE,
                            "ga-seed003-paper with 5 cars a generation (the paper's other setting)"),
    **{
        name: (f"baselines.ga_seed003_paper:ga_seed003_paper_{name.split('+')[1].replace('-', '_')}", RACE,
               f"ga-seed003-paper with one deviation: {what}")
        for name, what in (
            ("ga-seed003-paper+distance", "parents by race distance"),
            ("ga-seed003-paper+elite", "the two parents race again"),
            ("ga-seed003-paper+crossover-each", "a crossover per child"),
            ("ga-seed003-paper+uniform11", "mutation draws U(-1, 1)"),
            ("ga-seed003-paper+fixed-p", "p = 0.05 fixed"),
            ("ga-seed003-paper+literal-compare", "replace with probability 1 - p"),
            ("ga-seed003-paper+bias", "bias units"),
        )
    },
    "ppo": ("baselines.ppo.harness:ppo", ALL_ENVIRONMENTS, "SB3 PPO with shared parameters (PPO_DEFAULTS)"),
    "ppo-batched": ("baselines.ppo.harness:ppo_batched", RACE, "ppo with 16 races side by side in one simulation"),
    "ppo-kth": ("baselines.ppo.harness:ppo_kth", RACE, "ppo with seed 003's kth reward and discrete heads"),
    "sac": ("baselines.offpolicy.harness:sac", RACE, "SB3 SAC with shared parameters, continuous actions (SB3 defaults)"),
    "td3": ("baselines.offpolicy.harness:td3", RACE, "SB3 TD3 with shared parameters, continuous actions (SB3 defaults)"),
    "dqn": ("baselines.offpolicy.harness:dqn", RACE, "SB3 DQN with shared parameters, the 3 x 3 discrete actions"),
}


class LazyFactory:
    """Builds a method from ``"module:function"``, importing the module only when called."""

    def __init__(self, path: str):
        self.path = path

    def __call__(self):
        module, function = self.path.split(":")
        return getattr(importlib.import_module(module), function)()

    def __repr__(self) -> str:
        return f"LazyFactory({self.path!r})"


# Methods that fit only some tasks of their environment: seed 003's lasers7 sensors and 5 or 10
# cars a race are not tunable in race-cars-per-race-v0 (torcs sensors, 1 to 16 cars in powers of
# 2), and the monitor's race batch of ppo-batched serves clean-laps tasks only.
# The evolution strategies run the task's own GA method around them: on the tasks that have one
# (baselines.es_methods.TASK_RECIPES).
# The off-policy methods choose their action type (continuous or discrete): the race tasks that
# leave it to the method.
OFFPOLICY_TASKS = ("race-clean-laps-v0", "race-cars-per-race-v0")
ES_TASKS = ("race-clean-laps-v0", "race-cars-per-race-v0", "hunt-v0", "evade-v0", "rover-route-v0", "phototaxis-v0",
            "hunt-v1", "evade-v1", "race-cars-per-race-v1", "race-clean-laps-v1", "race-cars-per-race-v2")
TASKS_ONLY = {
    "cmaes": ES_TASKS,
    "openai-es": ES_TASKS,
    "ga-seed003": ("race-clean-laps-v0",),
    "ga-seed003-c5": ("race-clean-laps-v0",),
    "ppo-batched": ("race-clean-laps-v0",),
    **{name: ("race-clean-laps-v1",) for name in METHODS if name.startswith("ga-seed003-paper")},
    "ppo-kth": ("race-clean-laps-v1",),
    **{name: OFFPOLICY_TASKS for name in ("sac", "td3", "dqn")},
}

# Methods that drive only some settings of their environment (robo_arena.bench.method_fit): the
# RankGA network reads the 60 torcs sensors and drives the continuous pedals (not
# race-clean-laps-v1's fixed lasers7_raw).
RANKGA_DRIVES = (drives("robo_arena.race_v0", sensors=("torcs",), action_type=("continuous",)),)
DRIVES = {name: RANKGA_DRIVES for name in METHODS if name.startswith("rankga-seed000")}


def register() -> None:
    """Register every method of :data:`METHODS` (the ``robo_arena.methods`` entry point), and the
    papers' findings (:data:`baselines.findings.PAPER_FINDINGS`, imported when the results page
    is built) for the results page."""
    for name, (path, envs, description) in METHODS.items():
        register_method(name, LazyFactory(path), envs=envs, tasks=TASKS_ONLY.get(name), description=description,
                        drives=DRIVES.get(name, ()))
    register_findings("baselines", "baselines.findings:PAPER_FINDINGS")
