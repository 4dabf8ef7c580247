"""Shared test configuration.

* Hypothesis: no per-example deadline (the first example of a run may include loading or
  compiling a numba kernel), and a derandomised search, so that every run (CI's above all)
  tries the same examples: a suite that passed once passes again. ``HYPOTHESIS_PROFILE=explore``
  searches new examples every run (do that when changing validation code).
* ``numba_threads``: run a block with a given number of numba threads and restore the old
  value afterwards, whatever happens.
"""

from __future__ import annotations

import contextlib
import os

import numba
import pytest
from hypothesis import settings

settings.register_profile("explore", deadline=None, print_blob=True)
settings.register_profile("repeatable", deadline=None, derandomize=True, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


@pytest.fixture
def numba_threads():
    """``with numba_threads(k): ...`` runs the block on k numba threads (k capped at the
    number the process started with)."""
    @contextlib.contextmanager
    def use(k: int):
        old = numba.get_num_threads()
        numba.set_num_threads(max(1, min(k, numba.config.NUMBA_NUM_THREADS)))
        try:
            yield numba.get_num_threads()
        finally:
            numba.set_num_threads(old)
    return use
