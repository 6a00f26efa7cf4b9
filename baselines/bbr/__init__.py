"""Hand-coded behaviour-based controllers (BBR), one module per environment.

:data:`BBR_CONTROLLERS` names each environment's controller class as ``"module:Class"``; every
one has ``for_env(env)`` and ``__call__({agent: obs}) -> {agent: action}``, the stateful ones
also ``reset()`` (called at every episode start).
:func:`bbr_for_env` builds the one for an environment, importing only its module.
"""

from __future__ import annotations

import importlib

BBR_CONTROLLERS = {
    "race_v0": "baselines.bbr.race:RaceBBR",
    "predator_prey_v0": "baselines.bbr.predator_prey:TeamPolicy",
    "rover_v0": "baselines.bbr.rover:RoverBBR",
    "phototaxis_v0": "baselines.bbr.phototaxis:PhototaxisBBR",
}


def bbr_for_env(env_name: str, env):
    """The hand-coded controller of ``env`` (an instance of environment ``env_name``)."""
    if env_name not in BBR_CONTROLLERS:
        raise ValueError(f"no BBR controller for {env_name!r}; known: {sorted(BBR_CONTROLLERS)}")
    module, attribute = BBR_CONTROLLERS[env_name].split(":")
    return getattr(importlib.import_module(module), attribute).for_env(env)
