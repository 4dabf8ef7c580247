"""Many trajectories at once, features only: the lane kernel for models with strided equations
(``solvers.lanes``), else the scalar kernel in a numba ``prange`` loop; a batch of fewer than
``SMALL_BATCH`` rows runs row by row through the one-trajectory kernel (``dopri5.integrate_kernel``,
the kernel of ``simulate`` too), so that classifying one point compiles neither parallel kernel.
All three give bitwise the same results (tests/test_lanes.py).

The parallel loops are compiled beside the code they inline (``dopri5.integrate_batch_kernel``,
``lanes.integrate_lanes_kernel``), and ``solvers.cache`` stamps the compiled kernels with the
sources they inline.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .cache import stabilise_cache_identity
from .dopri5 import dim_token, integrate_batch_kernel, integrate_kernel
from .lanes import BLOCK_PER_LANE, LANES, integrate_lanes_kernel, lane_kind, lane_token, model_token
from .options import KernelOptions

KERNELS = ("auto", "lanes", "scalar", "rows")
SMALL_BATCH = 16
"""``kernel="auto"`` runs batches of fewer rows than this row by row ("rows"): no parallel
kernel to compile (a lane kernel takes about 70 s), and at this size the lanes would be mostly
empty anyway."""


def kernel_for(kernel: str, rhs, n_rows: int, n: int) -> str:
    """The kernel ("lanes", "scalar" or "rows") that ``integrate_batch`` runs for ``n_rows``
    trajectories of state length ``n`` with equations ``rhs`` when asked for ``kernel``
    (callers that integrate a batch in parts resolve it once, so that every part runs, and
    compiles, the same kernel)."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
    can_lanes = lane_kind(rhs) > 0 and len(dim_token(n)) > 0
    if kernel == "lanes" and not can_lanes:
        raise ValueError("the lane kernel runs only the models of lanes.LANE_MODELS")
    if kernel != "auto":
        return kernel
    if n_rows < SMALL_BATCH:
        return "rows"
    return "lanes" if can_lanes else "scalar"


def block_size(n_rows: int, lanes: int, threads: int) -> int:
    """Rows per block of the lane kernel: at most BLOCK_PER_LANE per lane, and at least one
    block per thread (a batch of 200 on 2 threads is two blocks of 100, not 128 + 72)."""
    n_blocks = max(threads, math.ceil(n_rows / (BLOCK_PER_LANE * lanes)))
    n_blocks = threads * math.ceil(n_blocks / threads)
    return max(1, math.ceil(n_rows / n_blocks))


def integrate_batch(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL=None, *, kernel="auto",
                    lanes=LANES, block=None):
    """Integrate every row of ``Y`` (in place: final states) with parameters ``P[j]`` and step
    cap ``H_MAX[j]``, settings ``opts`` (``options.KernelOptions``, built by
    ``options.options``), features into ``FEATS[j]`` and maxima into ``RINGS[j]``.

    Each trajectory has its own adaptive step; its result depends only on its own row, never
    on the kernel's lanes, block size, thread count or order. A failing row (non-finite state,
    step underflow, step budget) only sets its own STATUS feature. ``opts.exit_tol`` > 0: stop
    settled periodic orbits early (``dopri5.integrate_kernel``), with ``WL`` (N,) the potential
    wavelengths 2 pi/B (inf: none; default: all inf).

    ``kernel``: "lanes" needs a model with strided equations (``lanes.LANE_MODELS``: the
    paper's two models); "scalar" is one trajectory per iteration of a parallel loop; "rows"
    the one-trajectory kernel row by row in this thread; "auto" (``kernel_for``) takes "rows"
    for fewer than SMALL_BATCH rows, else the lanes when it can, else "scalar". ``lanes``
    trajectories share a core's vector registers; a thread takes ``block`` rows at a time
    (default: ``block_size``). Every kernel gives bitwise the same results.
    """
    if Y.ndim != 2 or Y.shape[1] < 2:
        raise ValueError("Y must be (N, n) initial states with n >= 2 (x, velocity, ...)")
    kernel = kernel_for(kernel, rhs, Y.shape[0], Y.shape[1])
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    if not isinstance(opts, KernelOptions):
        raise TypeError("opts must be a solvers.options.KernelOptions (options.options(...))")
    WL = np.full(Y.shape[0], np.inf) if WL is None else np.ascontiguousarray(WL, dtype=np.float64)
    if kernel == "rows":
        samples = np.empty((0, Y.shape[1]))
        for j in range(Y.shape[0]):
            integrate_kernel(rhs, jvp, Y[j], P[j], H_MAX[j], opts, samples, FEATS, RINGS, j,
                             WL[j], dim_token(Y.shape[1]))
    elif kernel == "lanes":
        token = lane_token(lanes)
        block = block_size(Y.shape[0], len(token), numba.get_num_threads()) if block is None \
            else int(block)
        if block < 1:
            raise ValueError(f"block must be >= 1, got {block}")
        integrate_lanes_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, block,
                               dim_token(Y.shape[1]), token, model_token(lane_kind(rhs)))
    else:
        integrate_batch_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL,
                               dim_token(Y.shape[1]))


__all__ = ["KERNELS", "SMALL_BATCH", "block_size", "integrate_batch", "integrate_batch_kernel",
           "integrate_lanes_kernel", "kernel_for"]
