"""The documentation site (mkdocs.yml + docs/) builds in strict mode, and the API page is current.

`mkdocs build --strict` turns every warning into a failure: a broken link or anchor, a page of
docs/ missing from `nav`, a `nav` entry without its page (mkdocs.yml sets every validation to
"warn"). The `dev` extra installs mkdocs; without it the build test is skipped.
"""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MKDOCS_YML = ROOT / "mkdocs.yml"
API_PAGE = ROOT / "docs" / "api.md"


def test_site_builds_strict_without_warnings(tmp_path):
    pytest.importorskip("mkdocs", reason="mkdocs is not installed: pip install -e '.[dev]' to build the docs site")
    pytest.importorskip("mkdocstrings_handlers.python",
                        reason="mkdocstrings[python] is not installed: pip install -e '.[dev]' to build the docs site")
    site = tmp_path / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(MKDOCS_YML),
         "--site-dir", str(site)],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    log = proc.stdout + proc.stderr
    warnings = [line for line in log.splitlines() if line.startswith(("WARNING", "ERROR"))]
    assert proc.returncode == 0 and not warnings, f"mkdocs build --strict failed (rc {proc.returncode}):\n{log}"
    for page in ("index.html", "api/index.html", "reference/index.html", "changelog/index.html", "envs/race/index.html",
                 "tasks/hunt-v0/index.html", "baselines/ppo/index.html"):
        assert (site / page).is_file(), f"{page} missing from the built site"
    assert (site / "envs" / "race_circuit.png").is_file(), "the environment pictures are not copied"
    # the API reference is rendered from the docstrings themselves
    reference = (site / "reference" / "index.html").read_text(encoding="utf-8")
    for docstring_text in ("Counts the learning cost of one training run on one task",  # LearningCostMonitor
                           "after each evaluation and once when training stops",  # LearningCostMonitor.watch
                           "A tqdm bar of one run"):  # robo_arena.bench.watchers.ProgressBar
        assert docstring_text in reference, f"{docstring_text!r} (a docstring) is not on the reference page"
    assert "robo_arena.bench.grid.run_grid" in reference


class _Unavailable(Exception):
    """The name's module needs an optional dependency that is not installed."""


def _resolve(dotted: str):
    """Import the longest importable module prefix of ``dotted`` and get the rest as attributes."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError as error:
            if error.name is not None and not error.name.startswith(("robo_arena", "baselines")):
                raise _Unavailable(error.name) from error
            continue
        for attribute in parts[cut:]:
            obj = getattr(obj, attribute)  # AttributeError: the page names something that is gone
        return obj
    raise ModuleNotFoundError(dotted)


def _api_names() -> list[str]:
    spans = re.findall(r"`([^`\s(]+)", API_PAGE.read_text(encoding="utf-8"))
    names = {s for s in spans if re.fullmatch(r"(robo_arena|baselines)(\.[A-Za-z_][A-Za-z0-9_]*)+", s)}
    return sorted(names)


def test_api_page_names_exist():
    names = _api_names()
    assert len(names) > 50, "the API page lists fewer entry points than expected"
    missing, unavailable = [], []
    for name in names:
        try:
            _resolve(name)
        except _Unavailable as error:
            unavailable.append(f"{name} (needs {error})")
        except (ImportError, AttributeError) as error:
            missing.append(f"{name}: {error}")
    assert not missing, "docs/api.md names entry points that do not exist:\n" + "\n".join(missing)
    if unavailable:
        pytest.skip("optional dependencies missing, not checked: " + ", ".join(unavailable))
