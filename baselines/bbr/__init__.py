"""Hand-coded behaviour-based controllers (BBR), one module per environment.

The controllers are the environments' heuristic policies, which live beside each environment
(:mod:`robo_arena.envs.heuristics`); these modules give them their baseline names and add the
scripts that measure them (``python -m baselines.bbr.rover`` and so on).
:data:`BBR_CONTROLLERS` names each environment's controller class as ``"module:Class"``; every
one has ``for_env(env)`` and ``__call__({agent: obs}) -> {agent: action}``, the stateful ones
also ``reset()`` (called at every episode start). :func:`bbr_for_env` builds the one for an
environment, importing only its module.
"""

from __future__ import annotations

from robo_arena.envs.heuristics import HEURISTICS as BBR_CONTROLLERS
from robo_arena.envs.heuristics import heuristic_for_env


def bbr_for_env(env_name: str, env):
    """The hand-coded controller of ``env`` (an instance of environment ``env_name``)."""
    return heuristic_for_env(env_name, env)


__all__ = ["BBR_CONTROLLERS", "bbr_for_env"]
