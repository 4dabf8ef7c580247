"""Compiling the kernels a command will use before it uses them, two at a time.

numba compiles one kernel at a time, on one core, the first time a process calls it with new
argument types, and writes it to the disk cache (``solvers.cache``). A kernel compiled in
another process is loaded from that cache. So on a cold cache (a fresh install) ``reproduce``
has the kernels its figures use compiled by worker processes, one per core, in the order the
figures need them, and waits before each figure only for that figure's kernels: the lane
kernels of the full and the low-memory model (~30 s each), the one-trajectory kernel (~16 s)
and the period tests, ~80 s one after another (benchmarks/RESULTS.md, "Compiling ahead").
Results do not depend on it: the workers run tiny problems through the same code paths, and
the main process loads what they compiled (or, if a worker failed, compiles it itself).

A warm-up is named "<path>-<model>": "lanes" (a map's batch: the lane kernel and
``period_test_batch``) or "rows" (one trajectory: ``integrate_kernel`` with and without
samples, and the scalar ``period_test``), for the model "full" or "lowmemory".
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterable

import numpy as np

# seconds each warm-up took to compile on the 2-core reference machine: the order of the work
COST = {"lanes-full": 35.0, "lanes-lowmemory": 28.0, "rows-full": 18.0, "rows-lowmemory": 16.0}
PATHS = ("lanes", "rows")
MODELS = ("full", "lowmemory")


def warm(name: str) -> None:
    """Run warm-up ``name`` in this process (compiling, or loading from the cache, what the
    real runs of that path call)."""
    from .analysis import evaluate_points
    from .config import RunConfig
    from .model import Params
    from .simulation import trajectory

    path, _, model = name.partition("-")
    if path not in PATHS or model not in MODELS:
        raise ValueError(f"unknown warm-up {name!r}: <{'|'.join(PATHS)}>-<{'|'.join(MODELS)}>")
    n = 32 if path == "lanes" else 1      # a batch of >= SMALL_BATCH rows runs the lanes
    pts = {"A": np.full(n, 1.0), "B": np.linspace(4.0, 6.0, n), "sigma": np.full(n, 8.0),
           "r": np.full(n, 15.0)}
    cfg = RunConfig(model=model, t_end=1.0, dt_out=0.01)
    evaluate_points(pts, cfg, kernel=path if path == "lanes" else "auto")
    if path == "rows":
        trajectory(Params(8.0, 15.0, 1.0, 5.0), model=model, t_end=1.0, dt_out=0.01)


def kernels_are_cached() -> bool:
    """True when numba's cache already holds an index of both the lane kernel and the
    one-trajectory kernel (a warm cache; a cold one, e.g. a fresh install, has neither). Only
    a hint for whether to compile ahead: a stale or partial cache is compiled lazily, as
    always."""
    from .solvers.cache import cache_dir_of
    from .solvers.dopri5 import integrate_kernel
    from .solvers.lanes import integrate_lanes_kernel

    for kernel in (integrate_lanes_kernel, integrate_kernel):
        where = cache_dir_of(kernel)
        stem = f"*.{kernel.py_func.__name__}-*.nbi"
        if where is None or not any(Path(where).glob(stem)):
            return False
    return True


def plan(needs: list[str], workers: int) -> list[list[str]]:
    """The warm-ups ``needs`` (in the order they are first needed) split into at most
    ``workers`` lists: each in turn onto the least loaded list (by ``COST``), so that what is
    needed first is compiled first."""
    needs = list(dict.fromkeys(needs))
    lists: list[list[str]] = [[] for _ in range(max(1, min(workers, len(needs))))]
    load = [0.0] * len(lists)
    for n in needs:
        k = load.index(min(load))
        lists[k].append(n)
        load[k] += COST.get(n, 10.0)
    return lists


class CompileAhead:
    """Worker processes running warm-ups (``plan``); ``wait(names)`` blocks until those are
    done (each worker prints a warm-up's name when it has finished it). With ``needs`` empty or
    a warm cache (``kernels_are_cached``) it runs nothing and never waits."""

    CODE = ("import sys\nfrom pilotwave.warmup import warm\nfor n in sys.argv[1:]:\n"
            "    warm(n)\n    print(n, flush=True)\n")

    def __init__(self, needs: list[str], workers: int | None = None) -> None:
        self.pending: dict[str, subprocess.Popen] = {}
        self.procs: list[subprocess.Popen] = []
        if not needs or kernels_are_cached():
            return
        for names in plan(needs, workers or os.cpu_count() or 1):
            p = subprocess.Popen([sys.executable, "-c", self.CODE, *names], text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
            self.procs.append(p)
            self.pending.update({n: p for n in names})

    @property
    def running(self) -> list[str]:
        return list(self.pending)

    def wait(self, names: Iterable[str]) -> float:
        """Block until the warm-ups ``names`` have finished (or their worker has ended: the
        caller then compiles what is missing itself); returns the seconds waited."""
        t0 = time.perf_counter()
        for name in names:
            p = self.pending.get(name)
            while p is not None and name in self.pending:
                line = p.stdout.readline() if p.stdout is not None else ""
                if not line:                      # the worker ended (done, failed or killed)
                    p.wait()
                    self.pending = {n: q for n, q in self.pending.items() if q is not p}
                    break
                self.pending.pop(line.strip(), None)
        return time.perf_counter() - t0

    def close(self) -> None:
        """Stop the workers still running (a run that ended early needs nothing more)."""
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            p.wait()
            if p.stdout is not None:
                p.stdout.close()
        self.pending = {}

    def __enter__(self) -> "CompileAhead":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
