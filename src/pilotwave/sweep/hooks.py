"""Test-only hooks, switched on by environment variables (unset in normal use: no effect).

``PILOTWAVE_SWEEP_TEST_DELAY=SECONDS``
    the writer sleeps this long after each chunk's done flag is written, so that a test can kill
    a sweep after a chosen number of chunks (tests/test_sweep.py, SIGKILL/SIGINT and resume).
``PILOTWAVE_SWEEP_TEST_DIE=INDEX:MARKER``
    a dask worker that starts chunk INDEX while the file MARKER does not exist creates MARKER,
    waits 0.5 s and exits (``os._exit``), like a node lost mid-chunk; the rescheduled task finds
    MARKER and computes.
``PILOTWAVE_SWEEP_TEST_LOG=FILE``
    every chunk computation appends a line ``INDEX`` to FILE (to count recomputations).
"""

from __future__ import annotations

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
            f.write(f"{index}\n")
    die = os.environ.get(DIE)
    if die and in_worker:
        target, _, marker = die.partition(":")
        if int(target) == index and not os.path.exists(marker):
            with open(marker, "w") as f:
                f.write(f"{os.getpid()}\n")
            time.sleep(0.5)
            os._exit(17)
