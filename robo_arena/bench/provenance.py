"""What a run record says about where it came from, and the settings that decide its result.

* :func:`run_settings`: everything that decides a run's result (task id and the task's
  configuration, the budget in agent-steps, the method's name and all its settings, the seed,
  the robo-arena version); the run store's key is a hash of it.
* :func:`provenance`: package versions, the git revision of the checkout, the platform.

A method's settings are ``method.settings()`` where it has one; otherwise :func:`describe`
of the method object: its attributes, recursively, with dataclasses as their fields, functions
and classes by ``module:qualname`` (and a closure by the values it captured).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import math
import os
import platform
import subprocess
import sys
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any

PACKAGES = ("robo-arena", "numpy", "pymunk", "pettingzoo", "gymnasium", "scipy")
IF_IMPORTED = {"torch": "torch", "stable_baselines3": "stable-baselines3", "distributed": "distributed", "cma": "cma"}
TASK_FIELDS = ("env_module", "env_kwargs", "tunable", "cost", "success", "target", "budget", "extra", "evaluation")
MAX_DEPTH = 8


def _name(obj) -> str:
    return f"{getattr(obj, '__module__', '?')}:{getattr(obj, '__qualname__', type(obj).__qualname__)}"


def describe(obj: Any, _depth: int = 0) -> Any:
    """``obj`` as plain JSON data that is the same in every process (no ids, no addresses)."""
    if _depth > MAX_DEPTH:
        return f"<{_name(type(obj))}>"
    deeper = functools.partial(describe, _depth=_depth + 1)
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):  # numpy arrays and scalars
        return deeper(obj.tolist())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = {f.name: deeper(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
        return {"type": _name(type(obj)), **fields}
    if isinstance(obj, Mapping):
        return {str(key): deeper(value) for key, value in sorted(obj.items(), key=lambda item: str(item[0]))}
    if isinstance(obj, (list, tuple)):
        return [deeper(item) for item in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted((deeper(item) for item in obj), key=repr)
    if isinstance(obj, functools.partial):
        return {"function": deeper(obj.func), "args": deeper(obj.args), "keywords": deeper(obj.keywords)}
    if isinstance(obj, (type, types.FunctionType, types.BuiltinFunctionType, types.MethodType)):
        closure = getattr(obj, "__closure__", None)
        if not closure:
            return _name(obj)
        captured = {}
        for name, cell in zip(obj.__code__.co_freevars, closure):
            try:
                captured[name] = deeper(cell.cell_contents)
            except ValueError:  # a cell not filled yet
                captured[name] = None
        return {"function": _name(obj), "closure": captured}
    attributes = getattr(obj, "__dict__", None)
    if attributes is not None:
        return {"type": _name(type(obj)), **{key: deeper(value) for key, value in sorted(attributes.items())}}
    return repr(obj)


def method_settings(method) -> Any:
    """All the settings of a method object (``method.settings()`` if it has one)."""
    settings = getattr(method, "settings", None)
    if callable(settings):
        return {"type": _name(type(method)), "settings": describe(settings())}
    return describe(method)


def task_settings(task) -> dict:
    """The fields of a task that decide a run's result (not its description or documentation)."""
    return {"id": task.id, **{name: describe(getattr(task, name)) for name in TASK_FIELDS}}


def package_version(name: str = "robo-arena") -> str | None:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


def run_settings(task, budget: int, method_name: str, method, seed: int, cost_budget: int | None = None) -> dict:
    """Everything that decides a run's result (the run store's key is a hash of it); a cost
    budget only where one is set, so a run without one keeps the key it always had."""
    settings = {
        "task": task.id,
        "task_config": task_settings(task),
        "budget": int(budget),
        "method": method_name,
        "method_config": method_settings(method),
        "seed": int(seed),
        "version": package_version(),
    }
    if cost_budget is not None:
        settings["cost_budget"] = int(cost_budget)
    return settings


@functools.lru_cache(maxsize=1)
def git_revision() -> str | None:
    """``git rev-parse HEAD`` of the checkout robo_arena is imported from (None outside one),
    with ``+dirty`` when tracked files differ from it."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "diff", "--quiet", "HEAD", "--"], cwd=here, capture_output=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.returncode == 1 else "")


def provenance() -> dict:
    """Package versions (torch, SB3, distributed only where imported), git revision, platform."""
    packages = {name: package_version(name) for name in PACKAGES}
    packages.update({dist: package_version(dist) for module, dist in IF_IMPORTED.items() if module in sys.modules})
    return {
        "packages": packages,
        "git_revision": git_revision(),
        "platform": {
            "system": platform.system(),
            "release": platform.release(),
            "machine": platform.machine(),
            "python": platform.python_version(),
            "implementation": platform.python_implementation(),
            "cpus": os.cpu_count(),
        },
    }
