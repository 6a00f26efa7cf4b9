"""Constructor arguments of phototaxis_v0, validated in one place."""

from __future__ import annotations

import math
from dataclasses import dataclass

from robo_arena.sim.time_limit import resolve_same_count
from robo_arena.sim.validation import check_choice, check_int, check_number

MAX_ROBOTS = 4
ACTION_TYPES = ("angle", "wheels")
REWARDS = ("fitness", "progress")
RENDER_MODES = (None, "human", "rgb_array")


@dataclass(frozen=True)
class PhototaxisConfig:
    """Every argument of ``phototaxis_v0`` (see :class:`~robo_arena.envs.phototaxis.env.PhototaxisEnv`).

    ``max_cycles`` and its alias ``max_steps`` both hold the time limit once built.
    """

    n_robots: int = 1
    action_type: str = "angle"
    n_obstacles: int = 10  # seed 001 2.3: "The number of objects is fixed to 10"
    max_cycles: int | None = None  # steps before truncation; None: max_steps, else 200 (seed 001 3: "one simulation of 200 steps")
    max_steps: int | None = None  # alias of max_cycles (resolved to the same value)
    reward: str = "fitness"
    arena_width: float = 1.0  # m, inside the walls (x)
    arena_height: float = 0.8  # m, inside the walls (y)
    sensor_range: float = 0.15  # m, seed 001 2.1: "within 15 length units" (1 unit read as 1 cm)
    max_deviation_deg: float = 90.0  # degrees, largest turn of one step with action_type="angle"
    light_radius: float = 0.05  # m, a robot whose centre is this close to the light has reached it
    render_mode: str | None = None

    def __post_init__(self) -> None:
        check_int("n_robots", self.n_robots, 1, MAX_ROBOTS)
        check_choice("action_type", self.action_type, ACTION_TYPES)
        check_int("n_obstacles", self.n_obstacles, 0, 20)
        for name in ("max_cycles", "max_steps"):
            if getattr(self, name) is not None:
                check_int(name, getattr(self, name), 1, 100_000)
        resolve_same_count(self, "max_steps", 200)
        check_choice("reward", self.reward, REWARDS)
        check_number("arena_width", self.arena_width, 0.5, 5.0)
        check_number("arena_height", self.arena_height, 0.5, 5.0)
        check_number("sensor_range", self.sensor_range, 0.01, 1.0)
        check_number("max_deviation_deg", self.max_deviation_deg, 1.0, 180.0)
        check_number("light_radius", self.light_radius, 0.01, 0.2)
        if self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode={self.render_mode!r} is not allowed; choose one of {RENDER_MODES}")

    @property
    def max_deviation(self) -> float:
        """radians"""
        return math.radians(self.max_deviation_deg)
