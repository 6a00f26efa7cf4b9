"""Every check of user input, with one message style: environment arguments, actions, seeds,
reset options, and the command lines' options and output paths.

A refusal names the argument (or agent, or option), the value given and what is allowed, as
SPEC section 8 asks: ``NAME=VALUE is not allowed; allowed: WHAT``. Errors are real exceptions,
never ``assert``: TypeError for a value of the wrong type, ValueError for a value of the right
type that is not allowed (a command line wraps an environment's ValueError in a
:class:`~robo_arena.errors.UserError` that says which of its options it came from); actions,
seeds and output paths raise UserError directly.

* Values: :func:`check_int`, :func:`check_number`, :func:`check_choice`,
  :func:`config_from_kwargs` (a frozen config dataclass from keyword arguments), :func:`check_seed`.
* Actions and reset options: :func:`check_actions`, :func:`check_action_batch`,
  :func:`check_action_rows`, :func:`check_reset_options`, :func:`parse_start_option`.
* Command lines (``robo-arena``, ``python -m baselines.evaluation.evolve``, ``python -m
  baselines.ppo.train``): the argparse ``type=`` functions :func:`whole_number`, :func:`integer`
  and :func:`number` (argparse turns their :class:`argparse.ArgumentTypeError` into ``PROG: error:
  argument --OPTION: VALUE is not allowed; allowed: WHAT`` and exit 2), with the same wording of
  what is allowed as :func:`check_int` and :func:`check_number`; and the output checks
  :func:`check_output_dir`, :func:`check_output_file` (the path can be written, tested by writing a
  scratch file there: permission bits alone do not say, e.g. for root or on a read-only mount).
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import importlib.util
import math
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from robo_arena.errors import UserError

REAL_KINDS = "iuf"  # numpy dtype kinds an action may have: signed, unsigned integers and floats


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


# ------------------------------------------------------------------------------- values
def whole_numbers(low: int | None = None, high: int | None = None) -> str:
    """What :func:`check_int` and :func:`whole_number` allow, in words: "a whole number >= 1 and <= 16"."""
    bounds = [f">= {low}"] * (low is not None) + [f"<= {high}"] * (high is not None)
    return " ".join(["a whole number", " and ".join(bounds)]).strip()


def finite_numbers(low: float | None = None, high: float | None = None, low_inclusive: bool = True) -> str:
    """What :func:`check_number` and :func:`number` allow, in words: "a finite number > 0 and <= 1"."""
    bounds = [f"{'>=' if low_inclusive else '>'} {low}"] * (low is not None) + [f"<= {high}"] * (high is not None)
    return " ".join(["a finite number", " and ".join(bounds)]).strip()


def _refuse(name: str, value: Any, allowed: str, error: type = ValueError):
    kind = f" ({type(value).__name__})" if error is TypeError else ""
    return error(f"{name}={value!r}{kind} is not allowed; allowed: {allowed}")


def check_choice(name: str, value: Any, allowed: Iterable[Any]) -> None:
    """ValueError unless ``value`` is one of the strings ``allowed``."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise _refuse(name, value, f"one of {', '.join(map(repr, allowed))}")


def check_int(name: str, value: Any, low: int | None = None, high: int | None = None) -> None:
    """TypeError unless ``value`` is an int (Python or numpy, not a bool); ValueError unless it
    lies in [low, high] (None: unbounded)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise _refuse(name, value, whole_numbers(low, high), TypeError)
    if (low is not None and value < low) or (high is not None and value > high):
        raise _refuse(name, value, whole_numbers(low, high))


def check_number(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
) -> None:
    """TypeError unless ``value`` is a real number (not a bool); ValueError unless it is finite,
    >= ``low`` (> with ``low_inclusive=False``) and <= ``high`` (None: unbounded)."""
    allowed = finite_numbers(low, high, low_inclusive)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _refuse(name, value, allowed, TypeError)
    below = low is not None and (value < low if low_inclusive else value <= low)
    if not math.isfinite(value) or below or (high is not None and value > high):
        raise _refuse(name, value, allowed)


def check_seed(seed: Any, owner: str) -> int | None:
    """``reset(seed=...)``: None, or a whole number >= 0 (a Python or numpy integer), as an int.

    UserError naming ``seed``, the value and what is allowed for a bool, a negative number, a
    float, a string or anything else (gymnasium's own check refuses numpy integers and takes
    ``True`` as 1).
    """
    if seed is None:
        return None
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)) and seed >= 0:
        return int(seed)
    raise UserError(f"{owner}: seed={seed!r} ({type(seed).__name__}) is not allowed; allowed: None or a "
                    "whole number >= 0 (int or numpy integer)")


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float64 array; UserError naming ``what`` unless it holds real numbers (ints
    or floats: no bools, complex numbers, strings or objects)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise UserError(f"{what} is not numeric: {value!r}") from error
    if array.dtype == np.float64:
        return array
    if array.dtype.kind not in REAL_KINDS:
        shown = repr(value) if array.size <= 8 else f"an array of shape {array.shape}"
        raise UserError(f"{what} must be real numbers (int or float), got {array.dtype} values: {shown}")
    return array.astype(np.float64, copy=False)


_BOX_BOUNDS: dict[int, tuple[spaces.Box, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}


def _box_bounds(space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """A Box's ``low`` and ``high`` as float64 arrays (the same values: a float32 bound widens
    exactly), so that a clip of float64 actions needs no cast; kept per space and bound arrays
    (a Box's bounds are fixed when it is built: gymnasium derives its other fields from them)."""
    entry = _BOX_BOUNDS.get(id(space))
    if entry is None or entry[0] is not space or entry[1] is not space.low or entry[2] is not space.high:
        if len(_BOX_BOUNDS) >= 256:
            _BOX_BOUNDS.clear()
        entry = _BOX_BOUNDS[id(space)] = (space, space.low, space.high, space.low.astype(np.float64),
                                          space.high.astype(np.float64))
    return entry[3], entry[4]


def clip_to_space(batch: np.ndarray, space: spaces.Space) -> np.ndarray:
    """Finite float64 actions (any leading shape) into ``space``: clipped to a Box; rounded to the
    nearest integer (``np.rint``, halves to even) and clipped for MultiDiscrete and Discrete."""
    if isinstance(space, spaces.Box):
        low, high = _box_bounds(space)
        return np.minimum(np.maximum(batch, low), high)
    if isinstance(space, spaces.MultiDiscrete):
        return np.minimum(np.maximum(np.rint(batch), 0), space.nvec - 1)
    if isinstance(space, spaces.Discrete):
        return np.minimum(np.maximum(np.rint(batch), space.start), space.start + space.n - 1)
    raise TypeError(f"unsupported action space {space!r}")


def check_action_rows(actions: Any, space: spaces.Space, row_name) -> np.ndarray:
    """(k, *space.shape) actions, one row per agent, as float64 clipped to ``space`` (see
    :func:`clip_to_space`); ``row_name(i)`` names row i in errors ("agent 'car_0'", "slot 3").

    UserError for actions that are not real numbers, a wrong shape, or a row with NaN or
    infinity. The one path of race_v0 (through :func:`check_action_batch`) and of the batched
    race (:class:`~baselines.ppo.race_vec_env.RaceVecEnv`).
    """
    batch = real_array(actions, "actions")
    if batch.ndim != 1 + len(space.shape) or batch.shape[1:] != space.shape:
        raise UserError(f"actions have shape {batch.shape}; expected (rows, *{space.shape})")
    if not np.isfinite(batch).all():
        i = int(np.flatnonzero(~np.isfinite(batch.reshape(len(batch), -1)).all(axis=1))[0])
        raise UserError(f"action of {row_name(i)} contains NaN or infinity: {batch[i].tolist()}")
    return clip_to_space(batch, space)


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
    * an action that is not real numbers (bool, complex, string or object values), a wrong
      shape, NaN or infinity raises UserError (a ValueError) naming the agent;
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

    The common case (every action a well-formed numpy array) costs a few numpy calls in all;
    any problem falls back to the per-agent checks so the error names the agent (an array of
    bools, complex numbers or strings among real ones included).
    """
    try:  # as many actions as live agents, and one for each: the same keys
        values = [actions[agent] for agent in live_agents] if len(actions) == len(live_agents) else None
    except KeyError:
        values = None
    if values is None:
        check_actions(actions, live_agents, all_agents, {agent: space for agent in all_agents})
        values = [actions[agent] for agent in live_agents]
    if _real_rows(values, space.shape):  # the common case: one concatenation
        batch = np.concatenate(values).reshape(len(values), space.shape[0]).astype(np.float64, copy=False)
        if np.logical_and.reduce(np.isfinite(batch), axis=None):  # ndarray.all, without its Python wrapper
            return clip_to_space(batch, space)
    elif any(isinstance(value, np.ndarray) and value.dtype.kind not in REAL_KINDS for value in values):
        # refused by name (stacked with real rows, numpy would turn it into numbers)
        check_actions(actions, live_agents, all_agents, {agent: space for agent in all_agents})
    try:
        return check_action_rows(values, space, str)
    except UserError:  # the per-agent checks name the agent
        clipped = check_actions(actions, live_agents, all_agents, {agent: space for agent in all_agents})
        expected = (len(live_agents), *space.shape)
        return np.array([clipped[agent] for agent in live_agents], dtype=np.float64).reshape(expected)


def _real_rows(values: list, shape: tuple) -> bool:
    """Whether ``values`` are numpy arrays of real numbers (ints or floats), each of the 1-D
    space shape ``shape``: then their concatenation is ``np.asarray(values)``, row after row."""
    if len(shape) != 1 or not values:
        return False
    for value in values:
        if type(value) is not np.ndarray or value.shape != shape or value.dtype.kind not in REAL_KINDS:
            return False
    return True


def _clip_action(agent: str, action: Any, space: spaces.Space) -> np.ndarray:
    array = real_array(action, f"action for agent {agent!r}")
    expected_shape = space.shape if space.shape else ()
    if array.shape != expected_shape:
        if array.size == int(np.prod(expected_shape)) and array.ndim <= 1 and len(expected_shape) <= 1:
            array = array.reshape(expected_shape)
        else:
            raise UserError(
                f"action for agent {agent!r} has shape {array.shape}; expected {expected_shape}"
            )
    if not np.isfinite(array).all():
        raise UserError(f"action for agent {agent!r} contains NaN or infinity: {array.tolist()}")
    return clip_to_space(array, space)


# ------------------------------------------------------------------------ command lines
def whole_number(low: int, high: int | None = None):
    """argparse ``type=``: an int in [low, high]."""
    allowed = whole_numbers(low, high)

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: {allowed}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{value} is not allowed; allowed: {allowed}")
        return value

    parse.__name__ = "whole number"
    return parse


def integer(text: str) -> int:
    """argparse ``type=``: any whole number (the option's own check gives its range)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: {whole_numbers()}") from None


def number(low: float | None = None, low_inclusive: bool = True, high: float | None = None):
    """argparse ``type=``: a finite float, > or >= ``low``, <= ``high``."""
    allowed = finite_numbers(low, high, low_inclusive)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: {allowed}") from None
        below = low is not None and (value < low if low_inclusive else value <= low)
        if not math.isfinite(value) or below or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text} is not allowed; allowed: {allowed}")
        return value

    parse.__name__ = "number"
    return parse


def _writable_folder(folder: Path, option: str, what: str) -> None:
    """UserError unless a file can be created in ``folder`` or, when it does not exist yet, in
    its nearest existing parent (which must be a directory)."""
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise UserError(f"{option} {what}: {probe} is a file, not a directory")
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as error:
        raise UserError(f"{option} {what}: cannot write in {probe} ({error.strerror or error})") from None


def check_output_dir(path, option: str = "--out") -> Path:
    """``path`` as a Path, if it is (or can be made) a directory that can be written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"{option} {path}: is a file; allowed: a directory (existing or new) that can be written")
    _writable_folder(path, option, str(path))
    return path


def check_output_file(path, option: str, suffixes: tuple[str, ...]) -> Path:
    """``path`` as a Path, if its extension is one of ``suffixes`` (lower case, with the dot) and
    its folder can be written; an ``.mp4`` also needs imageio's ffmpeg plugin (imageio-ffmpeg)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise UserError(f"{option} {path}: the extension {path.suffix or '(none)'!r} is not supported; "
                        f"allowed: {', '.join(suffixes)}")
    if path.is_dir():
        raise UserError(f"{option} {path}: is a directory; allowed: a file ending in {', '.join(suffixes)}")
    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise UserError(f"{option} {path}: writing .mp4 needs imageio's ffmpeg plugin, imageio-ffmpeg "
                        "(the video extra: pip install 'robo-arena[video]', or pip install -e '.[video]' "
                        "in a clone); or write a .gif")
    _writable_folder(path.parent if str(path.parent) else Path(os.curdir), option, str(path))
    return path
