"""PettingZoo plumbing shared by every robo_arena environment.

:class:`SimulationEnv` holds what each environment's adapter would otherwise repeat: one
observation and one action space for all agents (built once, returned by the space
methods), the single generator seeded by ``reset(seed=...)``, the guards that make
``step()`` before ``reset()`` or after the episode's end a clear error, and the lazily built
renderer. A subclass sets ``metadata``, ``possible_agents``, ``_observation_space``,
``_action_space`` and ``render_mode``, and implements ``reset``, ``step`` and
``_make_renderer`` (the renderer must have ``draw(sim)``, ``close()`` and the attribute
named by ``_renderer_key``, which tells when the scene changed and the renderer is rebuilt).

Adapters whose simulation keeps its agents in rows ``0 .. n - 1`` (``sim.n``, ``sim.observe()``
returning an (n, obs) array, ``agent_index`` mapping a name to its row, ``_infos(agents)``) can
also use :meth:`SimulationEnv._start_episode`, :meth:`SimulationEnv._step_commands` and
:meth:`SimulationEnv._step_results`, which hold the reset and step plumbing around the
simulation's own reset and step.

Every accepted ``reset()`` and ``step()`` of every robo_arena environment in the process is
also counted (:func:`simulation_calls`): the harness's monitor compares that count with the
calls that went through its own wrappers, so that a method which steps an environment behind
the monitor's back (``env.unwrapped.step``, or an environment it built itself) is caught.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from robo_arena.sim.validation import check_action_batch, check_seed


_calls_in_process = 0  # accepted resets and steps of every SimulationEnv in this process


def simulation_calls() -> int:
    """How many resets and steps every robo_arena environment of this process has accepted."""
    return _calls_in_process


def record_simulation_call() -> None:
    """Count one reset or step of a simulation (the race's
    :class:`~robo_arena.envs.race.simulation.RaceSimulation` counts its own, however it is
    driven), so that :func:`simulation_calls` sees it too."""
    global _calls_in_process
    _calls_in_process += 1


class SimulationEnv(ParallelEnv):
    """Base of the environments' PettingZoo adapters (see the module docstring)."""

    _observation_space: spaces.Space
    _action_space: spaces.Space
    _renderer_key = "track"  # attribute shared by the renderer and the simulation

    def __init__(self):
        self.agents: list[str] = []
        self.np_random, _ = seeding.np_random(None)
        self._has_reset = False
        self._renderer = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_space

    @property
    def _name(self) -> str:
        return self.metadata["name"]

    def _seed(self, seed: int | None) -> None:
        """Reseed on ``reset(seed=s)``; a reset without a seed continues the generator.
        A seed that is not None or a whole number >= 0 raises UserError (see :func:`check_seed`)."""
        seed = check_seed(seed, self._name)
        if seed is not None or not self._has_reset:
            self.np_random, _ = seeding.np_random(seed)
        self._has_reset = True
        record_simulation_call()

    def _check_can_step(self) -> None:
        if not self._has_reset:
            raise RuntimeError(f"{self._name}: step() called before reset(); call env.reset(seed=...) first")
        if not self.agents:
            raise RuntimeError(f"{self._name}: step() called after the episode ended; call reset() first")
        record_simulation_call()

    def _start_episode(self) -> tuple[dict, dict]:
        """After the simulation's reset: every agent is live; returns ``reset()``'s observations and infos."""
        self.agents = list(self.possible_agents)
        observations = self.sim.observe()
        obs = {agent: observations[i] for i, agent in enumerate(self.agents)}
        if self.render_mode == "human":
            self.render()
        return obs, self._infos(self.agents)

    def _step_commands(self, actions: dict, width: int) -> tuple[list[str], list[int], np.ndarray]:
        """Check one step's ``actions`` (see :func:`check_action_batch`) and lay them out by row.

        Returns the stepping agents, their rows and an (n, ``width``) array of their actions
        (zeros in the rows of agents that are no longer live).
        """
        self._check_can_step()
        stepping = self.agents
        batch = check_action_batch(actions, stepping, self.possible_agents, self._action_space)
        rows = [self.agent_index[agent] for agent in stepping]
        commands = np.zeros((self.sim.n, width))
        commands[rows] = batch
        return stepping, rows, commands

    def _step_results(self, stepping: list[str], rows: list[int], observations: np.ndarray, reward: list,
                      ended: list, truncate_all: bool, episode_over: bool) -> tuple[dict, dict, dict, dict, dict]:
        """``step()``'s five dicts for the agents that stepped, from per-row lists.

        ``ended[i]``: row i terminated; ``truncate_all``: the time limit truncates every agent
        that did not terminate; ``episode_over``: no agent stays live.
        """
        obs = {agent: observations[i] for agent, i in zip(stepping, rows)}
        rewards = {agent: reward[i] for agent, i in zip(stepping, rows)}
        terminations = {agent: ended[i] for agent, i in zip(stepping, rows)}
        truncations = {agent: truncate_all and not ended[i] for agent, i in zip(stepping, rows)}
        infos = self._infos(stepping)
        self.agents = [] if episode_over else [a for a, i in zip(stepping, rows) if not ended[i]]
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _make_renderer(self):
        raise NotImplementedError

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn(f"{self._name}: render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if not self._has_reset:
            raise RuntimeError(f"{self._name}: render() called before reset()")
        key = getattr(self.sim, self._renderer_key)
        if self._renderer is None or getattr(self._renderer, self._renderer_key) is not key:
            self.close()
            self._renderer = self._make_renderer()
        return self._renderer.draw(self.sim)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
