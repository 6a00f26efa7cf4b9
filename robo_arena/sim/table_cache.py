"""A per-machine file cache of sensor culling tables, so that a table is built once, not per process.

:func:`segment_culler` takes the arguments of :class:`~robo_arena.sim.raycast.SegmentCuller`
and returns the culler, from the cache when a valid file is there, else built and then
written to the cache. Every process of a pool or a Dask cluster on the machine (and every
later run) then reads the file instead of building the table again.

* Where: the directory named by the environment variable ``ROBO_ARENA_CACHE``; unset, the
  user's cache directory (``$XDG_CACHE_HOME/robo_arena``, else ``~/.cache/robo_arena``; on
  macOS ``~/Library/Caches/robo_arena``, on Windows ``%LOCALAPPDATA%\\robo_arena\\Cache``).
  ``ROBO_ARENA_CACHE=off`` turns the cache off (every process builds its tables).
* Key: a SHA-256 over everything that decides the table: every constructor argument (the
  defaults included, arrays by dtype, shape and bytes), the file format version, the source
  of :mod:`robo_arena.sim.raycast` (which holds the build) and numpy's version. A change to
  any of them gives another file name, so a stale table is never read.
* Writing: to a temporary file in the cache directory, then ``os.replace`` onto the final
  name, so two processes building at once each replace the file with a complete one and a
  reader never sees half a file. A directory that cannot be written costs the caching only
  (a warning, once), never the table.
* Size: at most :data:`MAX_FILES` tables; after a write the least recently used ones beyond
  that are deleted (a read touches its file), and so are temporary files that a killed writer
  left more than an hour ago. Random tracks (a new geometry every episode) therefore cycle
  through the cache instead of filling the disk; a file deleted while another process wants it
  is simply built again.
* Reading: ``np.load(allow_pickle=False)`` (nothing is unpickled), the members' CRC-32
  checked, the array shapes and index ranges checked, and the file's key and segments must be
  the ones asked for. Anything else (damaged, truncated, another version, a file of other
  walls) is rebuilt and replaced, never trusted.

The tables are small (a few MB a track), so each process reads its copy into memory; the
cost a cache saves is the build (seconds and a peak of hundreds of MB a process).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import logging
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from robo_arena.sim import raycast
from robo_arena.sim.raycast import SegmentCuller

ENV_VAR = "ROBO_ARENA_CACHE"
MAX_FILES = 64  # tables kept (a few MB each)
STALE_TEMPORARY_S = 3600.0  # a temporary file this old belongs to a writer that died
OFF = "off"
APP = "robo_arena"

log = logging.getLogger(__name__)
_SIGNATURE = inspect.signature(SegmentCuller.__init__)  # the arguments a key covers
_warned_dirs: set[str] = set()


def cache_dir() -> Path | None:
    """The cache directory (see the module docstring), or None when ``ROBO_ARENA_CACHE=off``."""
    chosen = os.environ.get(ENV_VAR, "").strip()
    if chosen.lower() == OFF:
        return None
    if chosen:
        return Path(chosen).expanduser()
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / APP / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / APP
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / APP


@functools.lru_cache(maxsize=1)
def _source_digest() -> bytes:
    try:
        text = inspect.getsource(raycast)
    except (OSError, TypeError):  # no source shipped: key on the package's version instead
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = "robo-arena " + version("robo-arena")
        except PackageNotFoundError:
            text = "robo-arena unknown"
    return hashlib.sha256(text.encode()).digest()


def culler_key(*args, **kwargs) -> str:
    """The cache key (hex SHA-256) of ``SegmentCuller(*args, **kwargs)``."""
    bound = _SIGNATURE.bind(None, *args, **kwargs)
    bound.apply_defaults()
    digest = hashlib.sha256()
    digest.update(f"SegmentCuller format {SegmentCuller.FILE_FORMAT} numpy {np.__version__}\n".encode())
    digest.update(_source_digest())
    for name, value in list(bound.arguments.items())[1:]:
        digest.update(f"\n{name}=".encode())
        if value is None or isinstance(value, (bool, int, float, str)):
            digest.update(repr(value).encode())
        else:
            array = np.ascontiguousarray(value)
            digest.update(f"{array.dtype.str}{array.shape}".encode())
            digest.update(array.tobytes())
    return digest.hexdigest()


def _path(directory: Path, key: str) -> Path:
    return directory / f"segment-culler-{key[:40]}.npz"


def _read(path: Path, key: str, seg_a, seg_b) -> SegmentCuller | None:
    """The culler in ``path`` if it is a valid table for ``key``, else None (why: logged)."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            stored = str(data["key"]) if "key" in data.files else ""
        if stored != key:
            raise ValueError("the file's key is not the one asked for")
        culler = SegmentCuller.load(path)
        a, b = np.asarray(seg_a, dtype=np.float64), np.asarray(seg_b, dtype=np.float64)
        if not (np.array_equal(culler.seg_a, a) and np.array_equal(culler.seg_b, b)):
            raise ValueError("the file's wall segments are not the ones asked for")
    except (OSError, EOFError, ValueError, TypeError, IndexError, zipfile.BadZipFile) as error:
        log.warning("culling table cache: %s is not a valid table (%s); building it again", path, error)
        return None
    try:
        os.utime(path)  # recently used: kept by _prune
    except OSError:
        pass
    return culler


def _prune(directory: Path) -> None:
    """Delete the least recently used tables beyond MAX_FILES and stale temporary files."""
    now = time.time()
    tables, stale = [], []
    try:
        for entry in os.scandir(directory):
            if entry.name.startswith("segment-culler-"):
                mtime = entry.stat().st_mtime
                if entry.name.endswith(".npz"):
                    tables.append((mtime, entry.path))
                elif entry.name.endswith(".tmp") and now - mtime > STALE_TEMPORARY_S:
                    stale.append(entry.path)
    except OSError:  # the directory went away: nothing to keep
        return
    tables.sort(reverse=True)
    stale += [name for _, name in tables[MAX_FILES:]]
    for name in stale:
        try:
            os.unlink(name)
        except OSError:  # another process pruned it first
            pass


def _write(directory: Path, path: Path, key: str, culler: SegmentCuller) -> None:
    """Write ``culler`` to ``path`` atomically (temporary file, then ``os.replace``)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=directory)
    except OSError as error:
        _warn_unwritable(directory, error)
        return
    try:
        with os.fdopen(handle, "wb") as file:
            culler.save(file, key=np.array(key))
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
        _prune(directory)
    except OSError as error:
        _warn_unwritable(directory, error)
        try:
            os.unlink(temporary)
        except OSError:
            pass


def _warn_unwritable(directory: Path, error: OSError) -> None:
    if str(directory) not in _warned_dirs:
        _warned_dirs.add(str(directory))
        log.warning("culling table cache: cannot write to %s (%s); tables are built in every process "
                    "(set %s to a writable directory, or to 'off')", directory, error, ENV_VAR)


def segment_culler(*args, **kwargs) -> SegmentCuller:
    """``SegmentCuller(*args, **kwargs)``, read from the machine's cache when it holds a valid
    copy, else built and written there (see the module docstring)."""
    directory = cache_dir()
    if directory is None:
        return SegmentCuller(*args, **kwargs)
    key = culler_key(*args, **kwargs)
    path = _path(directory, key)
    bound = _SIGNATURE.bind(None, *args, **kwargs)
    culler = _read(path, key, bound.arguments["seg_a"], bound.arguments["seg_b"])
    if culler is None:
        culler = SegmentCuller(*args, **kwargs)
        _write(directory, path, key, culler)
    return culler
