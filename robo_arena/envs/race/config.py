"""Constructor arguments of race_v0, validated in one place."""

from __future__ import annotations

from dataclasses import dataclass

from robo_arena.envs.race import kinematic
from robo_arena.envs.race.sensors import SENSOR_PRESETS
from robo_arena.envs.race.tracks import TRACK_NAMES, Track
from robo_arena.sim.time_limit import resolve_same_count
from robo_arena.sim.validation import check_choice, check_int, check_number

MAX_CARS = 16
ACTION_TYPES = ("continuous", "discrete", "thresholds")
GEARBOXES = ("automatic", "manual")
CRASH_MODES = ("destroy", "damage")
DAMAGE_MODELS = ("threshold", "impulse", "torcs")  # see robo_arena.envs.race.simulation (DAMAGE_*), .damage
START_MODES = ("grid", "spread")
REWARDS = ("progress", "kth")
RENDER_MODES = (None, "human", "rgb_array")


@dataclass(frozen=True)
class RaceConfig:
    """Every argument of ``race_v0`` (see :class:`robo_arena.envs.race.env.RaceEnv`).

    ``max_cycles`` and its alias ``max_steps`` both hold the time limit once built.
    """

    n_cars: int = 4
    track: str | Track = "circuit"
    action_type: str = "continuous"
    gearbox: str = "automatic"
    sensors: str = "torcs"
    sensor_noise: float = 0.0
    crash: str = "destroy"
    car_collisions: bool = True
    max_damage: float = 10000.0
    damage_model: str = "threshold"
    max_laps: int = 3
    max_cycles: int | None = None  # control steps before truncation; None: max_steps, else 3000
    max_steps: int | None = None  # alias of max_cycles (resolved to the same value)
    start: str = "grid"
    reward: str = "progress"
    control_hz: float = 20.0
    progress_scale: float = 0.1
    crash_penalty: float = 10.0
    kth_ratio: float = 0.1
    kth_safe_distance: float = 2.5
    stall_distance: float | None = None
    stall_seconds: float = 5.0
    render_mode: str | None = None
    dynamics: str = "single_track"
    turn_step_deg: float = kinematic.TURN_STEP_DEG
    speed_step: float = kinematic.SPEED_STEP
    max_speed: float = kinematic.MAX_SPEED
    laser_range: float | None = None

    def __post_init__(self) -> None:
        check_int("n_cars", self.n_cars, 1, MAX_CARS)
        if not isinstance(self.track, Track):
            check_choice("track", self.track, TRACK_NAMES)
        check_choice("action_type", self.action_type, ACTION_TYPES)
        check_choice("gearbox", self.gearbox, GEARBOXES)
        if self.gearbox == "manual" and self.action_type == "discrete":
            raise ValueError(
                "gearbox='manual' needs action_type='continuous' (the discrete actions have no gear); "
                "use gearbox='automatic' with discrete actions"
            )
        check_choice("sensors", self.sensors, SENSOR_PRESETS)
        check_number("sensor_noise", self.sensor_noise, 0.0, 10.0)
        check_choice("crash", self.crash, CRASH_MODES)
        check_choice("damage_model", self.damage_model, DAMAGE_MODELS)
        if not isinstance(self.car_collisions, bool):
            raise TypeError(f"car_collisions must be a bool, got {self.car_collisions!r}")
        check_number("max_damage", self.max_damage, 0.0, low_inclusive=False)
        check_int("max_laps", self.max_laps, 1)
        for name in ("max_cycles", "max_steps"):
            if getattr(self, name) is not None:
                check_int(name, getattr(self, name), 1)
        resolve_same_count(self, "max_steps", 3000)
        check_choice("start", self.start, START_MODES)
        check_choice("reward", self.reward, REWARDS)
        check_number("control_hz", self.control_hz, 1.0, 200.0)
        check_number("progress_scale", self.progress_scale, 0.0)
        check_number("crash_penalty", self.crash_penalty, 0.0)
        check_number("kth_ratio", self.kth_ratio, 0.0)
        check_number("kth_safe_distance", self.kth_safe_distance, 0.0)
        if self.stall_distance is not None:
            check_number("stall_distance", self.stall_distance, 0.0, low_inclusive=False)
        check_number("stall_seconds", self.stall_seconds, 0.0, low_inclusive=False)
        if self.stall_distance is not None and self.stall_seconds * self.control_hz < 1:
            raise ValueError(f"stall_seconds={self.stall_seconds!r} is shorter than one control step "
                             f"(1 / control_hz = {1 / self.control_hz:g} s)")
        if self.render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode={self.render_mode!r} is not allowed; choose one of {RENDER_MODES}"
            )
        kinematic.check_seed003_options(self)
