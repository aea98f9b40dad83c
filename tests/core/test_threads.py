"""Threads on a busy machine (issue 13): the governor gives numba's parallel kernels the cores
other processes leave free, and results never depend on the thread count."""

import numba
import numpy as np
import pytest

import buoyland.core.threads as threads
from buoyland.core.threads import ThreadGovernor, other_cpu_load

MANY = numba.config.NUMBA_NUM_THREADS >= 2


def test_the_others_load_is_measured_in_cores():
    """Nothing else runs in the test process's window but itself: the others' share is a
    number of cores between 0 and the machine's (None without /proc/stat)."""
    load = other_cpu_load(0.2)
    import os

    assert load is None or 0.0 <= load <= (os.cpu_count() or 1) + 0.5


@pytest.mark.skipif(not MANY, reason="needs 2 numba threads")
def test_a_busy_core_takes_a_thread_and_a_free_one_gives_it_back(monkeypatch):
    outer = numba.get_num_threads()
    numba.set_num_threads(2)
    start = 2
    monkeypatch.setattr(threads, "_LAST", {"threads": 0.0, "at": -1e9})
    monkeypatch.setattr(threads.os, "cpu_count", lambda: 2)
    gov = ThreadGovernor(period_s=0.0)
    gov.next_check = 0.0
    monkeypatch.setattr(gov.sampler, "others", lambda: 1.0)  # another process on one core
    gov.check()
    assert numba.get_num_threads() == 1 and gov.changes == 1
    monkeypatch.setattr(gov.sampler, "others", lambda: 0.1)
    gov.check()
    assert numba.get_num_threads() == 2
    gov.close()
    assert numba.get_num_threads() == start
    numba.set_num_threads(outer)


def test_run_chunk_gives_the_callers_thread_count_back():
    """A chunk run in this process with threads=1 (as the workers do) leaves the caller's
    count as it was (it left every later run of a test session on one thread)."""
    from buoyland.campaign import CampaignSpec
    from buoyland.campaign.core import run_chunk
    from buoyland.config import Config, to_dict

    before = numba.get_num_threads()
    spec = CampaignSpec(samples=1, controllers=("lin",), chunk_size=1, seed=1)
    cfg = to_dict(Config())
    cfg["simulation"]["max_time"] = 0.5  # the count is what is tested, not the flight
    run_chunk(spec.as_dict(), cfg, "lin", [0], 1)
    assert numba.get_num_threads() == before


def test_buoyland_threads_fixes_the_count_or_is_refused(monkeypatch):
    start = numba.get_num_threads()
    monkeypatch.setenv("BUOYLAND_THREADS", "1")
    gov = ThreadGovernor()
    assert numba.get_num_threads() == 1 and gov.fixed == 1
    gov.close()
    assert numba.get_num_threads() == start
    for bad in ("many", "0", "-3", "1e9"):
        monkeypatch.setenv("BUOYLAND_THREADS", bad)
        with pytest.raises(ValueError, match=f"BUOYLAND_THREADS='{bad}': must be 'auto' or a"):
            ThreadGovernor()


@pytest.mark.parametrize("bad", ["abc", "1e9", "0"])
def test_a_bad_buoyland_threads_is_exit_2_not_a_traceback(monkeypatch, bad, tmp_path):
    """Issue 39: `BUOYLAND_THREADS=abc` (or 1e9) ended in a traceback, exit 1, and 0 was
    taken as 1 in silence. The command line stops first, exit 2, the variable and the rule
    named, nothing written."""
    from click.testing import CliRunner

    from buoyland.cli import main

    monkeypatch.setenv("BUOYLAND_THREADS", bad)
    r = CliRunner().invoke(main, ["simulate", "--scenario", "preliminary",
                                  "--out", str(tmp_path / "o")])  # fmt: skip
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert f"BUOYLAND_THREADS='{bad}'" in r.output and "whole number of threads" in r.output
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.skipif(not MANY, reason="needs 2 numba threads")
def test_results_do_not_depend_on_the_thread_count(monkeypatch):
    """Ten vehicles of the preliminary scenario with IBKS and the estimators, on one thread
    and on two: every logged state bit for bit the same (each vehicle's arithmetic is its
    own; no kernel sums across vehicles)."""
    import buoyland

    runs = {}
    for n in ("1", "2"):
        monkeypatch.setenv("BUOYLAND_THREADS", n)
        runs[n] = buoyland.simulate_batch("preliminary", "ibks", seeds=range(10), estimator="ekf")
    for a, b in zip(runs["1"], runs["2"], strict=True):
        for name, col in a.timeseries.items():
            np.testing.assert_array_equal(col, b.timeseries[name], err_msg=name)
