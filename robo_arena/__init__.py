"""robo_arena: multi-agent robot environments with baselines and a learning-cost harness.

Importing the package registers every environment in PettingZoo's registry, so that
``pettingzoo.make("parallel", "robo_arena/Race-v0", n_cars=8)`` works. The versioned
modules (``from robo_arena import race_v0``) give the classic ``env`` / ``parallel_env`` /
``raw_env`` trio. ``__version__`` is the installed distribution's version (pyproject.toml).
"""

from importlib import metadata as _metadata

import pettingzoo as _pettingzoo

try:
    __version__ = _metadata.version("robo-arena")
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

# (registry id, module) for every environment version.
_ENVIRONMENTS = {
    "robo_arena/Race-v0": "robo_arena.race_v0",
    "robo_arena/PredatorPrey-v0": "robo_arena.predator_prey_v0",
    "robo_arena/Rover-v0": "robo_arena.rover_v0",
    "robo_arena/Phototaxis-v0": "robo_arena.phototaxis_v0",
}


def _register_all() -> None:
    for env_id, module in _ENVIRONMENTS.items():
        if env_id not in _pettingzoo.parallel_registry:
            _pettingzoo.register("parallel", env_id, entry_point=f"{module}:parallel_env")
        if env_id not in _pettingzoo.aec_registry:
            _pettingzoo.register("aec", env_id, entry_point=f"{module}:env")


_register_all()
