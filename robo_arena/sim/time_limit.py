"""The time-limit argument every environment shares: ``max_cycles``, with each env's older name.

``max_cycles`` (PettingZoo's name, which ``pettingzoo.test.max_cycles_test`` passes) is the number
of control steps after which the agents still running are truncated. Each environment keeps the
name it had first as an alias: race_v0 and phototaxis_v0 ``max_steps`` (the same count),
rover_v0 ``max_seconds`` (simulated seconds, converted to control steps). An env's config holds
both names, resolved to one limit; passing both to an environment is an error naming both.
"""

from __future__ import annotations

from typing import Any, Mapping

from robo_arena.errors import UserError


def check_not_both(kwargs: Mapping[str, Any], alias: str, owner: str) -> None:
    """Refuse ``max_cycles`` and its ``alias`` given together (neither being None) to ``owner``."""
    if kwargs.get("max_cycles") is not None and kwargs.get(alias) is not None:
        raise UserError(
            f"{owner}: pass max_cycles or its alias {alias}, not both "
            f"(got max_cycles={kwargs['max_cycles']!r} and {alias}={kwargs[alias]!r})"
        )


def resolve_same_count(config: Any, alias: str, default: int) -> None:
    """Set a frozen config's ``max_cycles`` and ``alias`` (a count of control steps too) to one value:
    whichever was given, else ``default``. Both given must agree (``dataclasses.replace`` passes both)."""
    cycles, other = config.max_cycles, getattr(config, alias)
    if cycles is not None and other is not None and cycles != other:
        raise UserError(f"max_cycles={cycles!r} and its alias {alias}={other!r} disagree; pass one of them")
    value = default if cycles is None and other is None else (cycles if cycles is not None else other)
    object.__setattr__(config, "max_cycles", value)
    object.__setattr__(config, alias, value)
