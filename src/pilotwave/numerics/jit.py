"""How pilotwave's numba helpers are compiled: ``inlined``, the one decorator of every small
function that the kernels call in their inner loops (numba adapter).

A kernel's inner loops (the SIMD lanes of ``lanes``, the stages of ``dopri5``) call small
helpers: the Dormand-Prince stages and controller, ``sincos``/``explog``, the models' equations,
the feature bookkeeping. They must be inlined: a call that stays a call keeps its loop from
vectorising and costs reference-count updates (measured: the lane kernel 3-8x slower). numba
offers two ways:

* ``inline="always"`` inlines numba's IR before type inference: every call site gets a deep
  copy of the callee's IR, which is then typed and lowered again, recursively (a stage inlines
  the model, which inlines ``sincos``). The lane kernel took about 290 s of CPU to compile so.
* ``forceinline=True`` compiles the helper once per signature and marks the LLVM function
  ``alwaysinline``; LLVM inlines it into every caller. The machine code is the same
  arithmetic (no fastmath either way; the kernels' results are bitwise those of the IR
  inlining, benchmarks/RESULTS.md, "Compile time"), and the lane kernel compiles in about 50 s.

One difference: LLVM's function passes run before it inlines, and they fully unroll a short
loop of bare calls with a constant trip count, which then has no loop left to vectorise (a
16-iteration loop whose body is one ``sincos`` call, tests/test_sincos.py). The kernels' lane
loops carry more work per iteration and vectorise (tests/test_lanes.py counts their packed FMAs).

``forceinline`` is an option of numba's CPU target (``numba.core.cpu.CPUTargetOptions``) that
the documentation of ``njit`` does not list; this module is the one place that relies on it
(checked on numba 0.68.1). A numba without it gets ``inline="always"``: slower to compile, the
same results.
"""

from __future__ import annotations

from typing import Callable, TypeVar

import numba as nb
from numba.core import cpu as _cpu

F = TypeVar("F", bound=Callable)

LLVM_INLINE = hasattr(_cpu.CPUTargetOptions, "forceinline")
"""True when this numba has the ``forceinline`` flag (LLVM ``alwaysinline``)."""

_INLINE = {"forceinline": True} if LLVM_INLINE else {"inline": "always"}


def inlined(fn: F) -> F:
    """``fn`` compiled by numba (cached on disk, numpy's error model: a division by zero gives
    inf/nan, never an exception) and inlined into every kernel that calls it."""
    return nb.njit(cache=True, error_model="numpy", **_INLINE)(fn)
