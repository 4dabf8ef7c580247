"""Many trajectories at once, features only: the lane kernel for models with strided equations
(``solvers.lanes``), else the scalar kernel in a numba ``prange`` loop.

The parallel loops are compiled beside the code they inline (``dopri5.integrate_batch_kernel``,
``lanes.integrate_lanes_kernel``), and ``solvers.cache`` clears stale compiled kernels.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .dopri5 import dim_token, integrate_batch_kernel, stabilise_cache_identity
from .lanes import BLOCK_PER_LANE, LANES, integrate_lanes_kernel, lane_kind, lane_token, model_token
from .options import KernelOptions

KERNELS = ("auto", "lanes", "scalar")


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
    paper's two models); "auto" takes the lanes when it can, else "scalar" (one trajectory per iteration).
    ``lanes`` trajectories share a core's vector registers; a thread takes ``block`` rows at a
    time (default: ``block_size``). Both kernels give bitwise the same results.
    """
    if Y.ndim != 2 or Y.shape[1] < 2:
        raise ValueError("Y must be (N, n) initial states with n >= 2 (x, velocity, ...)")
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
    kind = lane_kind(rhs)
    can_lanes = kind > 0 and len(dim_token(Y.shape[1])) > 0
    if kernel == "lanes" and not can_lanes:
        raise ValueError("the lane kernel runs only the models of lanes.LANE_MODELS")
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    if not isinstance(opts, KernelOptions):
        raise TypeError("opts must be a solvers.options.KernelOptions (options.options(...))")
    WL = np.full(Y.shape[0], np.inf) if WL is None else np.ascontiguousarray(WL, dtype=np.float64)
    if can_lanes and kernel != "scalar":
        token = lane_token(lanes)
        block = block_size(Y.shape[0], len(token), numba.get_num_threads()) if block is None \
            else int(block)
        if block < 1:
            raise ValueError(f"block must be >= 1, got {block}")
        integrate_lanes_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, block,
                               dim_token(Y.shape[1]), token, model_token(kind))
    else:
        integrate_batch_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL,
                               dim_token(Y.shape[1]))


__all__ = ["KERNELS", "block_size", "integrate_batch", "integrate_batch_kernel", "integrate_lanes_kernel"]
