"""Each environment's heuristic policy (its hand-coded behaviour-based controller, BBR), by name.

Every environment keeps its heuristic policy beside it, in ``robo_arena/envs/<env>/heuristic.py``
(as VMAS keeps a scenario's heuristic policy beside the scenario). :data:`HEURISTICS` names each
one as ``"module:Class"``; every class has ``for_env(env)`` and
``__call__({agent: obs}) -> {agent: action}``, the stateful ones also ``reset()`` (called at every
episode start). :func:`heuristic_for_env` builds the one of an environment, importing only its
module. ``robo-arena play ENV --controller bbr`` and the harness's ``bbr`` method drive with them;
:mod:`baselines.bbr` re-exports them as the BBR baselines.
"""

from __future__ import annotations

import importlib

from robo_arena.errors import UserError

HEURISTICS = {
    "race_v0": "robo_arena.envs.race.heuristic:RaceBBR",
    "predator_prey_v0": "robo_arena.envs.predator_prey.heuristic:TeamPolicy",
    "rover_v0": "robo_arena.envs.rover.heuristic:RoverBBR",
    "phototaxis_v0": "robo_arena.envs.phototaxis.heuristic:PhototaxisBBR",
}


def heuristic_for_env(env_name: str, env):
    """The heuristic policy of ``env``, an instance of environment ``env_name`` (e.g. ``"race_v0"``)."""
    if env_name not in HEURISTICS:
        raise UserError(f"no heuristic policy for environment {env_name!r}; known: {sorted(HEURISTICS)}")
    module, attribute = HEURISTICS[env_name].split(":")
    return getattr(importlib.import_module(module), attribute).for_env(env)
