"""Settings rules: which of a task's environment settings a method can drive.

A method fits a task by its environment (``envs``) and, where it can drive only some of an
environment's settings (the BBR needs a speed entry among the race car's sensors; RankGA's
network reads the 60 torcs sensors), by a :class:`DrivesRule`: for each named setting, the values
the method can drive. The task offers a setting as one value where it fixes it
(``Task.env_kwargs``) or as its choices where it is tunable (``Task.tunable``); the rule fits
when every named setting offers at least one drivable value. A setting the task leaves at the
environment's default is not checked (the rules name values the defaults belong to).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robo_arena.bench.tasks import Task


def offered(task: Task, setting: str) -> tuple | None:
    """The values ``task`` offers for environment argument ``setting``: its tunable choices, the
    value it fixes, or None where it leaves the environment's default."""
    if setting in task.tunable:
        return tuple(task.tunable[setting])
    if setting in task.env_kwargs:
        return (task.env_kwargs[setting],)
    return None


@dataclass(frozen=True)
class DrivesRule:
    """The values of environment ``env_module``'s settings a method can drive (``allowed``:
    setting -> values); tasks of other environments are not constrained by it."""

    env_module: str
    allowed: Mapping[str, tuple]

    def misfit(self, task: Task) -> str | None:
        """Why the method cannot drive ``task`` (the settings it offers and those the method
        drives), or None where it can."""
        if task.env_module != self.env_module:
            return None
        problems = []
        for setting, values in self.allowed.items():
            choices = offered(task, setting)
            if choices is not None and not set(choices) & set(values):
                how = "tunable: " if setting in task.tunable else "fixed: "
                problems.append(f"{setting} {how}{', '.join(map(repr, choices))} (it drives "
                                f"{', '.join(map(repr, values))})")
        return "; ".join(problems) or None

    def __call__(self, task: Task) -> bool:
        return self.misfit(task) is None


def drives(env_module: str, **allowed) -> DrivesRule:
    """The rule of a method that drives, on ``env_module``, only the values ``allowed`` names
    (``sensors=("torcs",)``: a tuple of values per setting)."""
    return DrivesRule(env_module, {setting: tuple(values) for setting, values in allowed.items()})
