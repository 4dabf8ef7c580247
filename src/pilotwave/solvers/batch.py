"""Many trajectories at once: the same kernel in a numba ``prange`` loop, features only."""

from __future__ import annotations

import numba as nb
import numpy as np

from .dopri5 import dim_token, integrate_kernel, stabilise_cache_identity


@nb.njit(cache=True, parallel=True, error_model="numpy")
def integrate_batch_kernel(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out,
                           max_steps, with_lyapunov, FEATS, RINGS, dim):
    """``integrate_batch`` with the compile-time dimension token ``dim`` (see dopri5)."""
    n = Y.shape[1]
    for j in nb.prange(Y.shape[0]):
        samples = np.empty((0, n))
        integrate_kernel(rhs, jvp, Y[j], P[j], t_end, t_window, rtol, atol, H_MAX[j], dt_out,
                         max_steps, with_lyapunov, samples, FEATS[j], RINGS[j], dim)


def integrate_batch(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out, max_steps,
                    with_lyapunov, FEATS, RINGS):
    """Integrate every row of ``Y`` (in place: final states) with parameters ``P[j]``.

    One trajectory per iteration, each with its own adaptive step; the result of a trajectory
    depends only on its own row, never on thread count, chunking or order. A failing row
    (non-finite state, step underflow, step budget) only sets its own STATUS feature.
    """
    if Y.ndim != 2 or Y.shape[1] < 2:
        raise ValueError("Y must be (N, n) initial states with n >= 2 (x, velocity, ...)")
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    integrate_batch_kernel(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out,
                           max_steps, with_lyapunov, FEATS, RINGS, dim_token(Y.shape[1]))
