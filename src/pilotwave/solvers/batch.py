"""Many trajectories at once: the same kernel in a numba ``prange`` loop, features only.

The parallel loop itself, ``dopri5.integrate_batch_kernel``, is compiled in dopri5.py so that
numba's cache is invalidated together with the integration code it inlines.
"""

from __future__ import annotations

import numpy as np

from .dopri5 import dim_token, integrate_batch_kernel, stabilise_cache_identity


def integrate_batch(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out, max_steps,
                    with_lyapunov, FEATS, RINGS, exit_tol=0.0, WL=None):
    """Integrate every row of ``Y`` (in place: final states) with parameters ``P[j]``.

    One trajectory per iteration, each with its own adaptive step; the result of a trajectory
    depends only on its own row, never on thread count, chunking or order. A failing row
    (non-finite state, step underflow, step budget) only sets its own STATUS feature.
    ``exit_tol`` > 0: stop settled periodic orbits early (``dopri5.integrate_kernel``), with
    ``WL`` (N,) the potential wavelengths 2 pi/B (inf: none; default: all inf).
    """
    if Y.ndim != 2 or Y.shape[1] < 2:
        raise ValueError("Y must be (N, n) initial states with n >= 2 (x, velocity, ...)")
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    WL = np.full(Y.shape[0], np.inf) if WL is None else np.ascontiguousarray(WL, dtype=np.float64)
    integrate_batch_kernel(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out,
                           max_steps, with_lyapunov, FEATS, RINGS, float(exit_tol), WL,
                           dim_token(Y.shape[1]))


__all__ = ["integrate_batch", "integrate_batch_kernel"]
