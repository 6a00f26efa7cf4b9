"""Argument and action validation shared by every environment.

Errors are real exceptions (never ``assert``) whose message names the argument or agent,
the value that was given and what is allowed, as SPEC section 8 asks.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from gymnasium import spaces


def config_from_kwargs(config_class: type, kwargs: Mapping[str, Any], owner: str):
    """Build the dataclass ``config_class`` from keyword arguments, rejecting unknown names.

    Raises TypeError naming the unknown argument(s) and listing the allowed ones.
    """
    allowed = [field.name for field in dataclasses.fields(config_class) if field.init]
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise TypeError(
            f"{owner} got unexpected keyword argument(s) {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(allowed)}"
        )
    return config_class(**kwargs)


def check_choice(name: str, value: Any, allowed: Iterable[Any]) -> None:
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {', '.join(map(repr, allowed))}")


def check_int(name: str, value: Any, low: int | None = None, high: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {value!r} ({type(value).__name__})")
    _check_bounds(name, value, low, high)


def check_number(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    if not math.isfinite(value):
        raise ValueError(f"{name}={value!r} must be finite")
    if low is not None and not low_inclusive and value <= low:
        raise ValueError(f"{name}={value!r} must be > {low}")
    _check_bounds(name, value, low if low_inclusive else None, high)


def _check_bounds(name: str, value: Any, low: float | None, high: float | None) -> None:
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else low
        hi = "inf" if high is None else high
        raise ValueError(f"{name}={value!r} is out of range; allowed: {lo} to {hi}")


def check_reset_options(options: Any, allowed: tuple[str, ...], owner: str, cutoff: float) -> None:
    """Check that reset ``options`` is a dict and that none of its keys is a near-miss of one of ``allowed``.

    Other keys are ignored (wrappers and PettingZoo's own tests pass their own), but a key that
    ``difflib`` finds within ``cutoff`` of one of ours is surely a typo: ValueError names it,
    the option meant and the allowed ones. ``owner`` (the environment's name) starts the messages.
    """
    if not isinstance(options, Mapping):
        raise TypeError(f"{owner}: options must be a dict, got {type(options).__name__}")
    for key in options:
        close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=cutoff)
        if key not in allowed and close:
            raise ValueError(f"{owner}: unknown reset option {key!r}; did you mean {close[0]!r}? "
                             f"allowed: {list(allowed)}")


def parse_start_option(start: Any, agents: list[str]) -> np.ndarray:
    """``options["start"]``, a dict ``{agent: (x, y, heading)}`` for every one of ``agents``, as an
    (n, 3) float64 array in ``agents`` order.

    TypeError if it is not a dict; ValueError for a missing or unknown agent, or a pose that is
    not three finite numbers. Whether the poses are free (walls, boxes, other robots) is the
    simulation's check.
    """
    if not isinstance(start, Mapping):
        raise TypeError("options['start'] must be a dict {agent: (x, y, heading)}")
    missing = [a for a in agents if a not in start]
    extra = sorted(set(start) - set(agents))
    if missing or extra:
        raise ValueError(
            f"options['start'] needs (x, y, heading) for every agent: missing {missing}, unknown {extra}"
        )
    rows = []
    for agent in agents:
        try:
            row = np.asarray(start[agent], dtype=np.float64)
        except (TypeError, ValueError):
            row = np.zeros(0)
        if row.shape != (3,) or not np.isfinite(row).all():
            raise ValueError(f"options['start'][{agent!r}] must be finite (x, y, heading), got {start[agent]!r}")
        rows.append(row)
    return np.stack(rows)


def check_actions(
    actions: Mapping[str, Any],
    live_agents: Iterable[str],
    all_agents: Iterable[str],
    action_spaces: Mapping[str, spaces.Space],
) -> dict[str, np.ndarray]:
    """Validate one step's action dict and return float64 arrays clipped to each space.

    * an agent that is not one of ``all_agents`` raises KeyError;
    * an agent that is no longer alive raises ValueError;
    * every live agent needs an action (ValueError lists the missing ones);
    * a wrong shape, NaN or infinity raises ValueError naming the agent;
    * finite values outside a Box are clipped to it; MultiDiscrete / Discrete values are
      rounded to the nearest integer and clipped to the valid range.
    """
    live = list(live_agents)
    known = set(all_agents)
    live_set = set(live)
    for agent in actions:
        if agent not in known:
            raise KeyError(f"action given for unknown agent {agent!r}; agents are {sorted(known)}")
        if agent not in live_set:
            raise ValueError(
                f"action given for agent {agent!r}, which is no longer alive (terminated or "
                f"truncated); live agents: {live}"
            )
    missing = [agent for agent in live if agent not in actions]
    if missing:
        raise ValueError(f"no action given for live agent(s) {missing}")
    return {agent: _clip_action(agent, actions[agent], action_spaces[agent]) for agent in live}


def check_action_batch(
    actions: Mapping[str, Any],
    live_agents: list[str],
    all_agents: Iterable[str],
    space: spaces.Space,
) -> np.ndarray:
    """Like :func:`check_actions` for agents that share one space; returns a
    (len(live_agents), *space.shape) float64 array in ``live_agents`` order.

    The common case (every action well-formed) costs a few numpy calls in all; any problem
    falls back to the per-agent checks so the error names the agent.
    """
    if len(actions) != len(live_agents) or any(agent not in actions for agent in live_agents):
        check_actions(actions, live_agents, all_agents, {agent: space for agent in all_agents})
    try:
        batch = np.array([actions[agent] for agent in live_agents], dtype=np.float64)
    except (TypeError, ValueError):
        batch = None
    expected = (len(live_agents), *space.shape)
    if batch is None or batch.shape != expected or not np.isfinite(batch).all():
        clipped = check_actions(actions, live_agents, all_agents, {agent: space for agent in all_agents})
        return np.array([clipped[agent] for agent in live_agents], dtype=np.float64).reshape(expected)
    if isinstance(space, spaces.Box):
        return np.minimum(np.maximum(batch, space.low), space.high)
    if isinstance(space, spaces.MultiDiscrete):
        return np.minimum(np.maximum(np.rint(batch), 0), space.nvec - 1)
    if isinstance(space, spaces.Discrete):
        return np.minimum(np.maximum(np.rint(batch), space.start), space.start + space.n - 1)
    raise TypeError(f"unsupported action space {space!r}")


def _clip_action(agent: str, action: Any, space: spaces.Space) -> np.ndarray:
    try:
        array = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"action for agent {agent!r} is not numeric: {action!r}") from error
    expected_shape = space.shape if space.shape else ()
    if array.shape != expected_shape:
        if array.size == int(np.prod(expected_shape)) and array.ndim <= 1 and len(expected_shape) <= 1:
            array = array.reshape(expected_shape)
        else:
            raise ValueError(
                f"action for agent {agent!r} has shape {array.shape}; expected {expected_shape}"
            )
    if not np.isfinite(array).all():
        raise ValueError(f"action for agent {agent!r} contains NaN or infinity: {array.tolist()}")
    if isinstance(space, spaces.Box):
        return np.minimum(np.maximum(array, space.low), space.high)
    if isinstance(space, spaces.MultiDiscrete):
        return np.minimum(np.maximum(np.rint(array), 0), space.nvec - 1)
    if isinstance(space, spaces.Discrete):
        return np.clip(np.rint(array), space.start, space.start + space.n - 1)
    raise TypeError(f"unsupported action space {space!r} for agent {agent!r}")
