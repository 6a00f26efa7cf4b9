"""Argument checks shared by every command line of the project (``robo-arena``,
``python -m baselines.evaluation.evolve``, ``python -m baselines.ppo.train``), so that they
refuse bad input with the same messages and before any compute starts.

* ``type=`` functions for argparse (:func:`whole_number`, :func:`number`): argparse turns their
  :class:`argparse.ArgumentTypeError` into ``PROG: error: argument --OPTION: ...`` and exit 2.
* Output checks (:func:`check_output_dir`, :func:`check_output_file`): the path is one that can be
  written, tested by writing a scratch file there (permission bits alone do not say, e.g. for
  root or on a read-only mount). They raise :class:`~robo_arena.errors.UserError`.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import tempfile
from pathlib import Path

from robo_arena.errors import UserError


def whole_number(low: int, high: int | None = None):
    """argparse ``type=``: an int in [low, high]."""
    allowed = f"a whole number >= {low}" + ("" if high is None else f" and <= {high}")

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
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: a whole number") from None


def number(low: float | None = None, low_inclusive: bool = True, high: float | None = None):
    """argparse ``type=``: a finite float, > or >= ``low``, <= ``high``."""
    parts = ["a finite number"]
    if low is not None:
        parts.append(f"{'>=' if low_inclusive else '>'} {low}")
    if high is not None:
        parts.append(f"<= {high}")
    allowed = " ".join(parts[:2]) + (f" and {parts[2]}" if len(parts) > 2 else "")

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
