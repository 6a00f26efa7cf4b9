"""Input adapters: race_v0 observations -> network inputs.

They read race_v0's sensor ranges, so they live outside :mod:`baselines.controllers` (the
controllers know no environment; ``lint-imports`` checks it).

race_v0 normalises every sensor by its full range (rangefinders and opponent sensors by 200 m,
lasers by 50 m, speed by 100 m/s; :mod:`robo_arena.envs.race.sensors`). On the small
``circuit`` (about 8 m wide, the furthest wall seen ahead about 40 m away) that leaves the
signals a sigmoid network must react to tiny and offset: along a lap a side rangefinder
varies by 0.005, a forward one by at most 0.13, and the 36 opponent sectors sit at 1.0
whenever no car is near. Summed through weights of a few units the constant opponent block
saturates every hidden sigmoid, and the network's outputs hardly depend on what it sees
(over a lap of observations a random RankGA genome's outputs vary by 0.02, against 0.46
between genomes; ``benchmarks/race_input_probe.py``).

``race_inputs(obs, sensors, "centred")`` re-centres them (the same for every genome, no
learned parameters):

=======================  ==============================================================
observation              centred input
=======================  ==============================================================
angle (/ pi)             radians
track position           unchanged, [-1, 1]
rangefinders, lasers     ``2 min(d, 50 m) / 50 m - 1``: -1 at the wall, +1 at 50 m or more
speedX, speedY           ``v / 25 m/s`` (speedX ``- 1``: -1 at rest, 0 at 25 m/s)
gear (/ 6)               unchanged
opponent sectors         proximity ``1 - d / 200 m``: 0 when no car is in the sector
=======================  ==============================================================

``"unit"`` passes the observation through unchanged (race_v0's normalisation).
"""

from __future__ import annotations

import numpy as np

from robo_arena.envs.race.sensors import LASER_RANGE, SPEED_SCALE, TORCS_RANGE

RACE_INPUTS = ("unit", "centred")
CENTRED_WALL_RANGE = 50.0  # m: rangefinder distances beyond this read +1
CENTRED_SPEED = 25.0  # m/s: speedX at this speed reads 0


def race_inputs(obs, sensors: str, inputs: str = "unit") -> np.ndarray:
    """(..., n) race_v0 observations of preset ``sensors`` -> network inputs (see the module docstring)."""
    if inputs not in RACE_INPUTS:
        raise ValueError(f"race_inputs: inputs={inputs!r} is not allowed; choose one of {RACE_INPUTS}")
    obs = np.asarray(obs, np.float64)
    if inputs == "unit":
        return obs
    x = obs.copy()
    if sensors == "torcs":
        _check_size(obs, 60, sensors)
        x[..., 0] = obs[..., 0] * np.pi
        x[..., 2:21] = _centred_walls(obs[..., 2:21] * TORCS_RANGE)
        x[..., 21] = obs[..., 21] * (SPEED_SCALE / CENTRED_SPEED) - 1.0
        x[..., 22] = obs[..., 22] * (SPEED_SCALE / CENTRED_SPEED)
        x[..., 24:60] = 1.0 - obs[..., 24:60]
    elif sensors == "lasers7":
        _check_size(obs, 8, sensors)
        x[..., :7] = _centred_walls(obs[..., :7] * LASER_RANGE)
        x[..., 7] = obs[..., 7] * (SPEED_SCALE / CENTRED_SPEED) - 1.0
    else:
        raise ValueError(f"race_inputs: sensors={sensors!r} is not allowed; choose 'torcs' or 'lasers7'")
    return x


def _centred_walls(metres: np.ndarray) -> np.ndarray:
    return 2.0 * np.minimum(metres, CENTRED_WALL_RANGE) / CENTRED_WALL_RANGE - 1.0


def _check_size(obs: np.ndarray, n: int, sensors: str) -> None:
    if obs.shape[-1] != n:
        raise ValueError(f"race_inputs: {sensors} observations have {n} values, got shape {obs.shape}")
