"""Seed 004's fitness of an epoch, measured from what predator_prey_v0 returns (§4.1, §6 Eq. 4-5).

With ``T`` the epoch's length in motor cycles and ``Tc`` the cycle (1..T) of the contact (``T``
when the prey is not caught):

* predator, Eq. 4: ``f_pred = 1 - Tc / T`` (the mean over the prey with several prey);
* prey, Eq. 4: ``f_prey = Tc / T``;
* prey, Eq. 5: ``f_ov = 1/T sum_{t=1..Tc} I (v1 + v2 - 1) sqrt(1 - |v1 - v2|)``, with ``v1, v2``
  the prey's wheel commands of cycle ``t`` mapped to [0, 1] (0 full backward, 1 full forward)
  and ``I = 1`` when the largest of its IR readings after the cycle is below 1000/1023, else 0
  (the mean over the prey with several prey).

Eq. 5 is computed here from the actions sent and the observations returned, whatever reward the
environment was built with (it is the running sum ``reward="avoidance"`` adds to the prey's
reward). :func:`play_epoch` plays one epoch of a :class:`~robo_arena.envs.predator_prey.heuristic.TeamPolicy`
and returns all three.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robo_arena.envs.predator_prey import sensors


@dataclass(frozen=True)
class EpochFitness:
    predator: float  # Eq. 4: 1 - Tc / T
    prey: float  # Eq. 4: Tc / T
    prey_avoidance: float  # Eq. 5: f_ov
    time_to_contact: float  # Tc (cycles), the mean over the prey


def avoidance_term(wheels: np.ndarray, ir_after: np.ndarray, max_cycles: int) -> float:
    """One cycle's share of Eq. 5: ``I (v1 + v2 - 1) sqrt(1 - |v1 - v2|) / T`` for wheel
    commands ``wheels`` (2,) in [-1, 1] (clipped as the environment clips them) and the IR
    readings ``ir_after`` (8,) after the cycle."""
    v = 0.5 * (np.clip(np.asarray(wheels, dtype=np.float64), -1.0, 1.0) + 1.0)
    free = float(np.max(ir_after) < sensors.IR_COLLISION)
    return free * (v[0] + v[1] - 1.0) * np.sqrt(1.0 - abs(v[0] - v[1])) / max_cycles


def play_epoch(env, policy, seed: int, swap_starts: bool = False, start: dict | None = None) -> EpochFitness:
    """Play one epoch of ``policy`` (``reset()``, ``{agent: obs} -> {agent: wheels}``) in
    ``env`` (a predator_prey_v0 parallel env) from ``reset(seed=seed, options=...)`` with
    ``swap_starts`` and, if given, the exact ``start`` poses (the env's ``start`` option)."""
    config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    T = config.max_cycles
    options = {"swap_starts": bool(swap_starts), **({"start": start} if start is not None else {})}
    observations, infos = env.reset(seed=seed, options=options)
    policy.reset()
    final = dict(infos)
    avoidance = {agent: 0.0 for agent in env.possible_agents if agent.startswith("prey_")}
    for _ in range(T + 1):  # capped: an epoch ends by max_cycles
        if not env.agents:
            break
        actions = policy({agent: observations[agent] for agent in env.agents})
        observations, _, _, _, infos = env.step(actions)
        final.update(infos)
        for agent in avoidance:
            if agent in actions:
                avoidance[agent] += avoidance_term(actions[agent], observations[agent][: sensors.N_IR], T)
    prey = [agent for agent in final if agent.startswith("prey_")]
    tc = np.array([final[agent]["time_to_contact"] for agent in prey], dtype=np.float64)
    return EpochFitness(
        predator=float(np.mean(1.0 - tc / T)),
        prey=float(np.mean(tc / T)),
        prey_avoidance=float(np.mean([avoidance[agent] for agent in prey])),
        time_to_contact=float(np.mean(tc)),
    )
