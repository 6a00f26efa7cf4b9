"""Seed 003's GA action set for race_v0: two outputs in [0, 1] read through thresholds.

Seed 003 (section 3.5) reads each of the network's two sigmoid outputs (rotation, then
acceleration) by range: "0 and 0.2" do nothing, "0.21 and 0.6" turn right / accelerate,
"0.61 and 1" turn left / decelerate. The paper leaves the gaps (0.2, 0.21) and (0.6, 0.61)
open; here an output up to :data:`NOTHING_UP_TO` does nothing, one up to :data:`FIRST_UP_TO`
is the first command, and anything above is the second. The result is the index of the
``action_type="discrete"`` heads (seed 003's RL set: 0 nothing, 1 right / accelerate,
2 left / decelerate), which the environment then maps as it maps discrete actions.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

NOTHING_UP_TO = 0.2  # an output <= this does nothing
FIRST_UP_TO = 0.6  # an output in (0.2, 0.6] turns right / accelerates; above: left / decelerates


def threshold_space() -> spaces.Box:
    """``Box(0, 1, (2,), float32)``: rotation output, acceleration output."""
    return spaces.Box(np.zeros(2, np.float32), np.ones(2, np.float32), dtype=np.float32)


def threshold_indices(batch: np.ndarray) -> np.ndarray:
    """(k, 2) outputs in [0, 1] -> (k, 2) discrete head indices 0, 1 or 2 (as floats).

    Compared in float32, the action space's type, so that an output of ``np.float32(0.2)``
    does nothing as 0.2 does."""
    outputs = np.asarray(batch, dtype=np.float32)
    return (outputs > np.float32(NOTHING_UP_TO)).astype(np.float64) + (outputs > np.float32(FIRST_UP_TO))
