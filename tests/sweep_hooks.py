"""The sweep tests' hooks: switched on by environment variables, wrapped around the package's
functions by ``install`` (nothing of this ships in the package).

``PILOTWAVE_SWEEP_TEST_DELAY=SECONDS``
    the writer sleeps this long after each chunk's done flag is written, so that a test can kill
    a sweep after a chosen number of chunks (tests/test_sweep.py, SIGKILL/SIGINT and resume).
``PILOTWAVE_SWEEP_TEST_DIE=INDEX:MARKER``
    a dask worker that starts chunk INDEX while the file MARKER does not exist creates MARKER,
    waits 0.5 s and exits (``os._exit``), like a node lost mid-chunk; the rescheduled task finds
    MARKER and computes.
``PILOTWAVE_SWEEP_TEST_LOG=FILE``
    every chunk computation appends a line ``INDEX PID`` to FILE (to count recomputations, and
    to tell which process computed what).

Where they act: in the test's process, ``install(monkeypatch.setattr)`` (undone after the
test; tests/storecheck.py); in a CLI subprocess, ``python -c cli_code(args)``; in dask workers,
dask's preload (``distributed.worker.preload: ["sweep_hooks"]``, which calls ``dask_setup``).
"""

from __future__ import annotations

import functools
import os
import time

DELAY = "PILOTWAVE_SWEEP_TEST_DELAY"
DIE = "PILOTWAVE_SWEEP_TEST_DIE"
LOG = "PILOTWAVE_SWEEP_TEST_LOG"


def after_chunk_written() -> None:
    delay = os.environ.get(DELAY)
    if delay:
        time.sleep(float(delay))


def before_chunk(index: int, in_worker: bool) -> None:
    log = os.environ.get(LOG)
    if log:
        with open(log, "a") as f:
            f.write(f"{index} {os.getpid()}\n")
    die = os.environ.get(DIE)
    if die and in_worker:
        target, _, marker = die.partition(":")
        if int(target) == index and not os.path.exists(marker):
            with open(marker, "w") as f:
                f.write(f"{os.getpid()}\n")
            time.sleep(0.5)
            os._exit(17)


def _after_write(write):
    @functools.wraps(write)
    def wrapped(self, chunk, arrays):
        write(self, chunk, arrays)
        after_chunk_written()
    wrapped.__wrapped_by_sweep_hooks__ = True
    return wrapped


def _local_run(run):
    @functools.wraps(run)
    def wrapped(self, batch, spec):
        for c in batch:
            before_chunk(c.index, in_worker=False)
        yield from run(self, batch, spec)
    wrapped.__wrapped_by_sweep_hooks__ = True
    return wrapped


def _worker_task(task):
    @functools.wraps(task)
    def wrapped(points, config, index):
        before_chunk(index, in_worker=True)
        return task(points, config, index)
    wrapped.__wrapped_by_sweep_hooks__ = True
    return wrapped


def patches():
    """(owner, attribute, wrapper factory) of every function the hooks wrap."""
    from pilotwave.sweep import executors, store

    return [(store.ZarrStore, "write", _after_write), (store.MemoryStore, "write", _after_write),
            (executors.LocalExecutor, "_run", _local_run),
            (executors, "_worker_task", _worker_task)]


def install(setattr_=setattr) -> None:
    """Wrap the package's functions (once); ``setattr_`` is pytest's ``monkeypatch.setattr``
    in-process, so that the test undoes it."""
    for owner, name, wrap in patches():
        current = getattr(owner, name)
        if not getattr(current, "__wrapped_by_sweep_hooks__", False):
            setattr_(owner, name, wrap(current))


def cli_code(args) -> str:
    """``python -c`` code that runs ``pilotwave ARGS`` with the hooks installed (tests/ on the
    path, wherever the subprocess starts)."""
    here = os.path.dirname(os.path.abspath(__file__))
    return (f"import sys; sys.path.insert(0, {here!r}); import sweep_hooks; "
            f"sweep_hooks.install(); from pilotwave.cli import main; "
            f"main({[str(a) for a in args]!r})")


def dask_setup(worker=None) -> None:
    """dask's preload entry point: the hooks in every worker process."""
    install()

