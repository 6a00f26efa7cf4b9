"""A compiled fast path of :func:`robo_arena.sim.validation.check_action_batch` for the robot
environments whose agents share one ``Box`` action space (predator_prey_v0, rover_v0, phototaxis_v0).

:func:`box_actions_into` lays out one step's actions when every one is well formed (a float
numpy array of the space's shape, finite): each row is checked and clipped to the Box by one
kernel call, the float64 floats :func:`~robo_arena.sim.validation.check_action_batch` gives.
For anything else it returns False and writes nothing the caller keeps: the caller then runs
the shared checks, whose errors name the agent and the problem. ``check_action_batch`` keeps its
own numpy fast path for race_v0.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from robo_arena.sim import compiled
from robo_arena.sim.compiled import njit

_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))


@njit
def clip_row_kernel(value, low, high, out, row):
    """``out[row] = min(max(value, low), high)`` in float64; False (and ``out`` partly written)
    if ``value`` holds NaN or infinity."""
    for k in range(value.shape[0]):
        x = np.float64(value[k])
        if not math.isfinite(x):
            return False
        x = x if x >= low[k] else low[k]
        out[row, k] = x if x <= high[k] else high[k]
    return True


class BoxBounds:
    """A 1-d Box space's bounds as float64 arrays (a float32 bound widens exactly)."""

    def __init__(self, space: spaces.Box):
        self.shape = space.shape
        self.low = np.asarray(space.low, dtype=np.float64).reshape(-1).copy()
        self.high = np.asarray(space.high, dtype=np.float64).reshape(-1).copy()


def box_actions_into(actions, live_agents: list, rows: list, bounds: BoxBounds, out: np.ndarray) -> bool:
    """Write each live agent's clipped action into ``out[row]`` (rows of ``out`` not in ``rows``
    are left alone); False if ``actions`` is not a dict holding exactly the live agents' float
    numpy arrays of the space's shape with finite values."""
    if type(actions) is not dict or len(actions) != len(live_agents):
        return False
    shape, low, high = bounds.shape, bounds.low, bounds.high
    for agent, row in zip(live_agents, rows):
        value = actions.get(agent)
        if type(value) is not np.ndarray or value.shape != shape or value.dtype not in _FLOATS:
            return False
        if not clip_row_kernel(value, low, high, out, row):
            return False
    return True


class BoxActionFastPath:
    """A :class:`~robo_arena.sim.parallel_env.SimulationEnv` mixin (listed before it) whose
    agents share one 1-d ``Box`` action space: ``_step_commands`` takes :func:`box_actions_into`
    when every action is well formed, the shared checks otherwise. The environment sets
    ``self._bounds = BoxBounds(its action space)``."""

    def _step_commands(self, actions: dict, width: int) -> tuple[list[str], list[int], np.ndarray]:
        if compiled.enabled() and self._has_reset and self.agents:
            stepping = self.agents
            rows = [self.agent_index[agent] for agent in stepping]
            commands = np.zeros((self.sim.n, width))
            if box_actions_into(actions, stepping, rows, self._bounds, commands):
                self._check_can_step()
                return stepping, rows, commands
        return super()._step_commands(actions, width)
