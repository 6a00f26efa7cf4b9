"""The opponent pool of hunt-v1 / evade-v1 (robo_arena.envs.predator_prey.opponents): its files
load without unpickling, are pinned by their SHA-256 (a changed or missing file is refused), and
a frozen network plays as the evolved genome it came from; bad input names the argument."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from robo_arena.envs.predator_prey import opponents
from robo_arena.envs.predator_prey.opponents import POOLS, FrozenRecurrent, load_network, load_pool
from robo_arena.errors import UserError


def test_every_pool_loads_without_pickle_and_matches_its_pinned_hashes(monkeypatch):
    calls = []
    real_load = np.load

    def load(*args, **kwargs):
        calls.append(kwargs.get("allow_pickle"))
        return real_load(*args, **kwargs)

    monkeypatch.setattr(opponents.np, "load", load)
    for version, sides in POOLS.items():
        for role, listed in sides.items():
            pool = load_pool(version, role)
            assert [entry.name for entry in pool] == [name for name, _ in listed]
            assert pool[0].network is None  # the BBR comes first
            for entry in pool[1:]:
                assert entry.network.role == role and entry.network.n_in == 18
    evolved = sum(digest is not None for sides in POOLS.values() for listed in sides.values() for _, digest in listed)
    assert evolved >= 2 and calls == [False] * evolved


def _copy_pool(tmp_path):
    for path in opponents.OPPONENTS_DIR.glob("*.npz"):
        shutil.copy(path, tmp_path / path.name)
    name = next(name for name, digest in POOLS["v1"]["prey"] if digest)
    return tmp_path / f"{name}.npz"


def test_a_changed_pool_file_is_refused(tmp_path):
    path = _copy_pool(tmp_path)
    assert len(load_pool("v1", "prey", tmp_path)) == len(POOLS["v1"]["prey"])  # the copies are accepted
    network = load_network(path)
    network.w_out[0, 0] += 1e-3  # a changed weight: same format, other bytes
    network.save(path)
    with pytest.raises(UserError, match="SHA-256 .* but the pool pins .*new pool version"):
        load_pool("v1", "prey", tmp_path)
    path.unlink()
    with pytest.raises(UserError, match="is missing"):
        load_pool("v1", "prey", tmp_path)


def test_a_pool_file_with_a_pickled_object_is_refused(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, format=np.array(opponents.FORMAT), role=np.array("prey"), w_in=np.array([object()], dtype=object))
    with pytest.raises(UserError, match="cannot be read as a pool file"):
        load_network(path)


def test_a_damaged_or_incomplete_pool_file_is_refused(tmp_path):
    source = next(opponents.OPPONENTS_DIR.glob("*.npz"))
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(source.read_bytes()[:1000])
    with pytest.raises(UserError, match="truncated.npz' cannot be read as a pool file"):
        load_network(truncated)
    partial = tmp_path / "partial.npz"
    np.savez(partial, format=np.array(opponents.FORMAT), role=np.array("prey"), w_in=np.zeros((18, 4)))
    with pytest.raises(UserError, match="lacks \\['b_in', 'w_hh', 'w_out', 'b_out', 'w_oo'\\]"):
        load_network(partial)
    other = tmp_path / "other.npz"
    np.savez(other, **{**dict(np.load(source, allow_pickle=False)), "format": np.array("something/9")})
    with pytest.raises(UserError, match="has format 'something/9'"):
        load_network(other)


def test_bad_pool_input_names_the_argument():
    with pytest.raises(UserError, match="unknown opponent pool 'v9'; known: \\['v1'\\]"):
        load_pool("v9", "prey")
    with pytest.raises(UserError, match="role='fox' is not allowed"):
        load_pool("v1", "fox")
    good = dict(w_in=np.zeros((18, 4)), b_in=np.zeros(4), w_hh=np.zeros((4, 4)), w_out=np.zeros((4, 2)),
                b_out=np.zeros(2), w_oo=np.zeros((2, 2)))
    with pytest.raises(UserError, match="w_hh has shape \\(3, 4\\)"):
        FrozenRecurrent(**{**good, "w_hh": np.zeros((3, 4))}, role="prey")
    with pytest.raises(UserError, match="b_in has shape"):
        FrozenRecurrent(**{**good, "b_in": np.full(4, np.nan)}, role="prey")
    with pytest.raises(UserError, match="role='fox'"):
        FrozenRecurrent(**good, role="fox")


def test_a_frozen_network_plays_as_the_genome_it_came_from():
    from baselines.controllers import Recurrent
    from baselines.harness_methods import GenomeRobot
    from baselines.studies.hunt_pool import genome_to_network

    network = Recurrent.seed004(n_in=18)
    genome = np.random.default_rng(0).normal(0.0, 2.0, network.n_params)
    frozen, robot = genome_to_network(network, genome, "prey", "test"), GenomeRobot(network, genome)
    frozen.reset(2)
    robot.reset(2)
    rng = np.random.default_rng(1)
    for _ in range(20):  # the recurrent state carries over: the whole sequence must agree
        obs = rng.uniform(0.0, 1.0, (2, 26))  # light inputs beyond the first 18 are not read
        np.testing.assert_allclose(frozen.act(obs), robot.act(obs[:, :18]), atol=1e-12)
