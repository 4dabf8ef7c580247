"""Many trajectories at once: the same kernel in a numba ``prange`` loop, features only."""

from __future__ import annotations

import numba as nb
import numpy as np

from .dopri5 import integrate


@nb.njit(cache=True, parallel=True)
def integrate_batch(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out, max_steps,
                    with_lyapunov, FEATS, RINGS):
    """Integrate every row of ``Y`` (in place: final states) with parameters ``P[j]``.

    One trajectory per iteration, each with its own adaptive step; the result of a trajectory
    depends only on its own row, never on thread count, chunking or order.
    """
    n = Y.shape[1]
    for j in nb.prange(Y.shape[0]):
        samples = np.empty((0, n))
        integrate(rhs, jvp, Y[j], P[j], t_end, t_window, rtol, atol, H_MAX[j], dt_out,
                  max_steps, with_lyapunov, samples, FEATS[j], RINGS[j])
