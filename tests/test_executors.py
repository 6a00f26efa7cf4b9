"""The process pool and the local Dask cluster: one numeric thread a worker, worker memory told."""

import os

import pytest

from robo_arena.bench.executors import THREAD_LIMITS, make_executor, peak_rss_mb, worker_peak_rss


def _thread_settings(_=None):
    import sys

    torch = sys.modules.get("torch")
    return {name: os.environ.get(name) for name in THREAD_LIMITS}, None if torch is None else torch.get_num_threads()


def test_pool_workers_run_one_numeric_thread():
    before = {name: os.environ.get(name) for name in THREAD_LIMITS}
    with make_executor("process", n_workers=2) as pool:
        settings = list(pool.map(_thread_settings, range(4)))
        peaks = worker_peak_rss(pool)
    for environ, torch_threads in settings:
        assert environ == THREAD_LIMITS
        assert torch_threads in (None, 1)
    assert {name: os.environ.get(name) for name in THREAD_LIMITS} == before  # this process is left alone
    assert len(peaks) == 2 and all(peak > 10 for peak in peaks)  # MB: a Python process with numpy


def test_dask_workers_run_one_numeric_thread():
    pytest.importorskip("distributed")
    with make_executor("dask", n_workers=2) as dask:
        settings = dask.client.run(_thread_settings)
        peaks = worker_peak_rss(dask)
    assert len(settings) == 2
    for environ, torch_threads in settings.values():
        assert environ == THREAD_LIMITS
        assert torch_threads in (None, 1)
    assert len(peaks) == 2 and all(peak > 10 for peak in peaks)


def test_serial_peak_is_this_process():
    [peak] = worker_peak_rss(make_executor("serial"))
    assert peak == pytest.approx(peak_rss_mb(), rel=0.5) and peak > 10
