"""The switch between the compiled kernels and numpy: the environment variable, and a missing
numba (the numpy path runs and a warning says so once)."""

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.sim import compiled

ROOT = Path(__file__).resolve().parent.parent


def _enabled_in_a_process(value: str | None) -> str:
    env = None
    if value is not None:
        import os

        env = dict(os.environ, ROBO_ARENA_NUMBA=value)
    code = "from robo_arena.sim import compiled; print(compiled.enabled())"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT, env=env)
    return result.stdout.strip()


def test_environment_variable_forces_numpy():
    assert _enabled_in_a_process("0") == "False"
    assert _enabled_in_a_process("off") == "False"
    if compiled.AVAILABLE:
        assert _enabled_in_a_process("1") == "True"


def test_without_numba_the_numpy_path_runs_and_warns_once(monkeypatch):
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    monkeypatch.setattr(compiled, "_IMPORT_ERROR", ImportError("No module named 'numba'"))
    monkeypatch.setitem(compiled._state, "enabled", None)
    monkeypatch.setitem(compiled._state, "warned", False)
    monkeypatch.delenv(compiled.ENV_VAR, raising=False)
    with pytest.warns(RuntimeWarning, match="numba could not be imported.*numpy kernels run instead"):
        assert compiled.enabled() is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a second warning would raise
        monkeypatch.setitem(compiled._state, "enabled", None)
        assert compiled.enabled() is False
        env = race_v0.parallel_env(n_cars=2)
        observations, _ = env.reset(seed=0)
        observations, *_ = env.step({agent: np.array([0.0, 1.0, 0.0]) for agent in env.agents})
        assert all(np.isfinite(obs).all() for obs in observations.values())
    with compiled.use_compiled(True):  # cannot switch on what is not there
        assert compiled.enabled() is False
