"""Compiling ahead (pilotwave/warmup.py, issue 17 item 2): which kernels a figure needs, the
order the workers compile them in, and the hand-over protocol (a worker names each warm-up it
has finished; one that ends early never leaves the caller waiting)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pilotwave import warmup
from pilotwave.paper.reproduce import warmups_of


def test_figures_name_the_kernels_they_run():
    assert warmups_of("fig1") == ["rows-full"]                     # trajectories only
    assert warmups_of("fig5") == ["rows-full", "lanes-full"]
    assert warmups_of("fig8") == ["rows-full", "lanes-lowmemory"]  # the low-memory model's map


def test_plan_compiles_what_is_needed_first_first_and_balances_the_workers():
    needs = ["rows-full", "rows-full", "lanes-full", "lanes-lowmemory"]
    assert warmup.plan(needs, 2) == [["rows-full", "lanes-lowmemory"], ["lanes-full"]]
    assert warmup.plan(needs, 1) == [["rows-full", "lanes-full", "lanes-lowmemory"]]
    assert warmup.plan(["lanes-full"], 8) == [["lanes-full"]]      # no idle workers


def test_an_unknown_warm_up_is_refused():
    with pytest.raises(ValueError, match="unknown warm-up"):
        warmup.warm("lanes-multimode")


@pytest.fixture
def fake_workers(monkeypatch):
    """Workers that only report names (no compiling): each finishes its first warm-up and
    then ends without doing the others (a failing worker)."""
    monkeypatch.setattr(warmup, "kernels_are_cached", lambda: False)
    monkeypatch.setattr(warmup.CompileAhead, "CODE",
                        "import sys, time\ntime.sleep(0.2)\nprint(sys.argv[1], flush=True)\n")


def test_wait_returns_when_done_or_when_the_worker_ended(fake_workers):
    with warmup.CompileAhead(["rows-full", "lanes-full", "lanes-lowmemory"], workers=2) as ahead:
        assert sorted(ahead.running) == ["lanes-full", "lanes-lowmemory", "rows-full"]
        assert ahead.wait(["rows-full"]) > 0.1           # blocked until the worker said so
        assert "rows-full" not in ahead.running
        ahead.wait(["lanes-lowmemory"])     # its worker ended after rows-full: no hang
        ahead.wait(["lanes-full"])
        assert ahead.running == []
        assert ahead.wait(["rows-full", "lanes-full"]) < 0.05     # nothing left to wait for


def test_a_warm_cache_or_nothing_needed_runs_no_worker(monkeypatch):
    monkeypatch.setattr(warmup, "kernels_are_cached", lambda: True)
    assert warmup.CompileAhead(["lanes-full"]).running == []
    monkeypatch.setattr(warmup, "kernels_are_cached", lambda: False)
    assert warmup.CompileAhead([]).running == []


def test_the_worker_script_runs_a_warm_up_and_names_it():
    """The real worker code on the cheapest warm-up: it prints the name once the run is done
    (here from the test session's warm cache, or compiling it)."""
    r = subprocess.run([sys.executable, "-c", warmup.CompileAhead.CODE, "rows-full"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["rows-full"]


def test_an_empty_cache_is_cold(tmp_path):
    code = "from pilotwave.warmup import kernels_are_cached; print(kernels_are_cached())"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.stdout.strip() == "False", r.stderr
