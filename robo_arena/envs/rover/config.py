"""Constructor arguments of rover_v0, validated in one place."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robo_arena.errors import UserError
from robo_arena.sim.validation import check_choice, check_int, check_number

MAX_ROVERS = 4  # the start segment holds four rovers in a queue
SENSOR_LAYOUTS = ("all8", "front6")
REWARDS = ("fitness", "progress")
BOX_PRESETS = ("default", "none")
RENDER_MODES = (None, "human", "rgb_array")
MAX_BOXES = 8
DEFAULT_MAX_SECONDS = 60.0  # s, simulated time limit of an episode (3 x the BBR's time to the zone)


@dataclass(frozen=True)
class RoverConfig:
    """Every argument of ``rover_v0`` (see :class:`~robo_arena.envs.rover.env.RoverEnv`).

    The time limit is ``max_cycles`` control steps or, its alias, ``max_seconds`` of simulated
    time (``ceil(max_seconds / control_step)`` steps); once built both hold it, ``max_seconds``
    as ``max_cycles * control_step`` when ``max_cycles`` was given.
    """

    n_rovers: int = 1
    sensors: str = "all8"
    reward: str = "fitness"
    max_cycles: int | None = None  # control steps before truncation; None: from max_seconds
    max_seconds: float | None = None  # alias of max_cycles in simulated seconds (None: 60 s, or max_cycles steps)
    boxes: str | tuple = "default"  # "default", "none" or ((x, y), ...) box centres in metres
    box_size: float = 0.08  # m, side of the square boxes
    control_step: float = 0.064  # s between two actions
    start_jitter: float = 0.003  # m, uniform +- lateral jitter of the start positions
    heading_jitter_deg: float = 5.0  # degrees, uniform +- jitter of the start headings
    beacon_probability: float = 0.5  # chance that a reset without options["beacon"] lights the beacon
    collision_penalty: float = 0.05  # reward="progress": subtracted per collision event
    render_mode: str | None = None

    def __post_init__(self) -> None:
        check_int("n_rovers", self.n_rovers, 1, MAX_ROVERS)
        check_choice("sensors", self.sensors, SENSOR_LAYOUTS)
        check_choice("reward", self.reward, REWARDS)
        object.__setattr__(self, "boxes", _check_boxes(self.boxes))
        check_number("box_size", self.box_size, 0.02, 0.2)
        check_number("control_step", self.control_step, 0.008, 0.5)
        self._resolve_time_limit()
        check_number("start_jitter", self.start_jitter, 0.0, 0.01)
        check_number("heading_jitter_deg", self.heading_jitter_deg, 0.0, 45.0)
        check_number("beacon_probability", self.beacon_probability, 0.0, 1.0)
        check_number("collision_penalty", self.collision_penalty, 0.0, 100.0)
        if self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode={self.render_mode!r} is not allowed; choose one of {RENDER_MODES}")

    def _resolve_time_limit(self) -> None:
        cycles, seconds = self.max_cycles, self.max_seconds
        if cycles is not None:
            check_int("max_cycles", cycles, 1, 1_000_000)
            if seconds is not None and max(1, math.ceil(seconds / self.control_step - 1e-9)) != cycles:
                raise UserError(f"max_cycles={cycles!r} and its alias max_seconds={seconds!r} (steps of "
                                f"{self.control_step} s) disagree; pass one of them")
            seconds = cycles * self.control_step if seconds is None else seconds
        else:
            seconds = DEFAULT_MAX_SECONDS if seconds is None else seconds
            check_number("max_seconds", seconds, 1.0, 3600.0)
            cycles = max(1, math.ceil(seconds / self.control_step - 1e-9))
        object.__setattr__(self, "max_cycles", int(cycles))
        object.__setattr__(self, "max_seconds", float(seconds))

    @property
    def heading_jitter(self) -> float:
        """radians"""
        return math.radians(self.heading_jitter_deg)


def _check_boxes(boxes):
    """``"default"``, ``"none"`` or a tuple of finite (x, y) pairs (returned as a tuple of float pairs)."""
    if isinstance(boxes, str):
        check_choice("boxes", boxes, BOX_PRESETS)
        return boxes
    allowed = f"'default', 'none' or a sequence of at most {MAX_BOXES} (x, y) box centres in metres"
    try:
        centres = np.asarray(boxes, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"boxes={boxes!r} is not allowed; use {allowed}") from None
    if centres.size == 0:
        return ()
    if centres.ndim != 2 or centres.shape[1] != 2 or len(centres) > MAX_BOXES or not np.isfinite(centres).all():
        raise ValueError(f"boxes={boxes!r} is not allowed; use {allowed}")
    return tuple((float(x), float(y)) for x, y in centres)
