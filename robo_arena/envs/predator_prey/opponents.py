"""The fixed, versioned opponent pools of hunt-v1 and evade-v1, and the frozen networks in them.

A pool is the set of opponents a learner is scored against: the other side's BBR
(:mod:`robo_arena.envs.predator_prey.heuristic`) and a few frozen evolved networks, each a
``.npz`` file in ``opponents/`` beside this module. :data:`POOLS` pins every file of a pool
version by its SHA-256: :func:`load_pool` refuses a file whose bytes differ, so a task that
names pool ``"v1"`` plays the same opponents wherever it runs. Changing an opponent means a new
pool version (and a new task version).

A frozen network is seed 004's simple recurrent network (Eq. 1-3, no decision neuron): one
hidden layer of ``H`` neurons recurrently connected to each other, outputs recurrently
connected to each other, a bias on both layers, activation ``sigmoid(A) - 0.5`` on both::

    h[t] = f(x[t] @ w_in + b_in + h[t-1] @ w_hh)
    y[t] = f(h[t] @ w_out + b_out + y[t-1] @ w_oo)       wheels = clip(2 y[t], -1, 1)

The file stores these six arrays under those names, with ``format`` (:data:`FORMAT`) and
``role`` (``"predator"`` or ``"prey"``) as string arrays; the architecture is read from the
array shapes. Files are read with ``np.load(allow_pickle=False)``: nothing in them is executed.
A network reads the first ``n_in`` observation entries (8 IR + 10 rod pixels for ``n_in=18``),
so it plays the same whether or not the learner chose the light sensors.
"""

from __future__ import annotations

import hashlib
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robo_arena.errors import UserError

FORMAT = "robo_arena.predator_prey.recurrent/1"
ROLES = ("predator", "prey")
ARRAYS = ("w_in", "b_in", "w_hh", "w_out", "b_out", "w_oo")
OPPONENTS_DIR = Path(__file__).with_name("opponents")

# pool version -> the side the opponents play -> (name, sha256 of its .npz, or None for the BBR)
POOLS: dict[str, dict[str, tuple[tuple[str, str | None], ...]]] = {
    "v1": {
        "prey": (
            ("bbr", None),
            ("prey-ga-s0-g03", "029493f77c61f100b3548a049656de9f612702ba0cbaa1d423b9c52ebdd91a2e"),
            ("prey-ga-s0-g12", "974b27a7e1a7663096df75b4ab524345eaae42530001e7d1ea21bb015d29f27f"),
        ),
        "predator": (
            ("bbr", None),
            ("predator-ga-s0-g03", "77797a3f553abbf47aa52047bae3a24ec88416181eb4c86fac6b63ca79fbc291"),
            ("predator-ga-s0-g12", "5cc94dfef865284d05240e4e4d8e1cf9faff68976755457f993e9e699360a0c5"),
        ),
    },
}


def _centred_sigmoid(x: np.ndarray) -> np.ndarray:
    """sigmoid(x) - 0.5 (seed 004 Eq. 1), as 0.5 tanh(x / 2): no overflow."""
    return 0.5 * np.tanh(0.5 * x)


class FrozenRecurrent:
    """A frozen seed 004 recurrent network: ``reset(n)``, batched ``act(obs (n, >= n_in))`` ->
    ``(n, 2)`` wheel commands, the interface of :class:`~robo_arena.envs.predator_prey.heuristic.PredatorBBR`."""

    def __init__(self, w_in, b_in, w_hh, w_out, b_out, w_oo, role: str, name: str = "network"):
        arrays = [np.asarray(a, dtype=np.float64) for a in (w_in, b_in, w_hh, w_out, b_out, w_oo)]
        self.w_in, self.b_in, self.w_hh, self.w_out, self.b_out, self.w_oo = arrays
        self.role = role
        self.name = name
        n_in, h = self.w_in.shape if self.w_in.ndim == 2 else (0, 0)
        o = self.w_out.shape[1] if self.w_out.ndim == 2 else 0
        expected = {"w_in": (n_in, h), "b_in": (h,), "w_hh": (h, h), "w_out": (h, o), "b_out": (o,), "w_oo": (o, o)}
        for key, array in zip(ARRAYS, arrays):
            if array.shape != expected[key] or h == 0 or o != 2 or not np.isfinite(array).all():
                raise UserError(
                    f"opponent {name!r}: {key} has shape {array.shape}; allowed: finite arrays w_in (n_in, H), "
                    f"b_in (H,), w_hh (H, H), w_out (H, 2), b_out (2,), w_oo (2, 2)"
                )
        if role not in ROLES:
            raise UserError(f"opponent {name!r}: role={role!r}; allowed: {list(ROLES)}")
        self.n_in, self.n_hidden = n_in, h
        self._hidden = np.zeros((0, h))
        self._output = np.zeros((0, 2))

    def reset(self, n: int) -> None:
        self._hidden = np.zeros((n, self.n_hidden))
        self._output = np.zeros((n, 2))

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if x.shape[1] < self.n_in:
            raise ValueError(f"opponent {self.name!r} reads {self.n_in} inputs, got observations of {x.shape[1]}")
        if len(self._hidden) != len(x):
            self.reset(len(x))
        self._hidden = _centred_sigmoid(x[:, : self.n_in] @ self.w_in + self.b_in + self._hidden @ self.w_hh)
        self._output = _centred_sigmoid(self._hidden @ self.w_out + self.b_out + self._output @ self.w_oo)
        return np.clip(2.0 * self._output, -1.0, 1.0)

    def save(self, path: str | Path, **notes: str) -> None:
        """Write the network as a pool file (``notes``: extra string fields, e.g. provenance)."""
        fields = {key: getattr(self, key) for key in ARRAYS}
        np.savez(path, format=np.array(FORMAT), role=np.array(self.role),
                 **{key: np.array(str(value)) for key, value in notes.items()}, **fields)


def load_network(path: str | Path, name: str | None = None) -> FrozenRecurrent:
    """A frozen network from its ``.npz`` file, read without unpickling anything."""
    path = Path(path)
    name = name or path.stem
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise UserError(f"opponent file {str(path)!r} cannot be read as a pool file ({error})") from error
    missing = [key for key in ("format", "role", *ARRAYS) if key not in fields]
    if missing:
        raise UserError(f"opponent file {str(path)!r} lacks {missing}; a pool file holds format, role and {list(ARRAYS)}")
    if str(fields["format"]) != FORMAT:
        raise UserError(f"opponent file {str(path)!r} has format {str(fields['format'])!r}; allowed: {FORMAT!r}")
    return FrozenRecurrent(*(fields[key] for key in ARRAYS), role=str(fields["role"]), name=name)


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class PoolEntry:
    """One opponent of a pool: its ``name``, the ``role`` it plays and its frozen ``network``
    (None for the BBR); :meth:`make` gives a fresh controller."""

    name: str
    role: str
    network: FrozenRecurrent | None

    def make(self, config):
        """A fresh controller for an epoch of ``config`` (the env's config): the BBR plays on
        IR and rod camera only (as the networks do), whatever sensors the learner chose."""
        from robo_arena.envs.predator_prey.heuristic import PredatorBBR, PreyBBR

        if self.network is None:
            return (PredatorBBR if self.role == "predator" else PreyBBR)(config.rod_fov, False)
        n = self.network
        return FrozenRecurrent(n.w_in, n.b_in, n.w_hh, n.w_out, n.b_out, n.w_oo, role=n.role, name=n.name)


def load_pool(version: str, role: str, directory: str | Path | None = None) -> list[PoolEntry]:
    """The opponents of pool ``version`` that play ``role`` (``"predator"`` or ``"prey"``), their
    files checked against the pinned SHA-256 (``directory``: where the files are, default
    ``opponents/`` beside this module)."""
    if version not in POOLS:
        raise UserError(f"unknown opponent pool {version!r}; known: {sorted(POOLS)}")
    if role not in ROLES:
        raise UserError(f"role={role!r} is not allowed for an opponent pool; allowed: {list(ROLES)}")
    directory = OPPONENTS_DIR if directory is None else Path(directory)
    entries = []
    for name, digest in POOLS[version][role]:
        if digest is None:
            entries.append(PoolEntry(name, role, None))
        else:
            path = directory / f"{name}.npz"
            if not path.is_file():
                raise UserError(f"opponent pool {version}: file {str(path)!r} is missing")
            found = file_sha256(path)
            if found != digest:
                raise UserError(
                    f"opponent pool {version}: {str(path)!r} has SHA-256 {found}, but the pool pins {digest}; "
                    f"a changed opponent needs a new pool version"
                )
            network = load_network(path, name)
            if network.role != role:
                raise UserError(f"opponent pool {version}: {name!r} plays {network.role!r}, listed as {role!r}")
            entries.append(PoolEntry(name, role, network))
    return entries
