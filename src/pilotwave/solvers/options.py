"""``KernelOptions``: the scalar settings of an integration, one record for every kernel.

The kernels (``dopri5.integrate_kernel``, ``dopri5.integrate_batch_kernel``,
``lanes.integrate_block``, ``lanes.integrate_lanes_kernel``) and ``features.record_step`` take
this one record instead of a dozen positional scalars; the arrays (states, parameters, step
caps, features, rings, samples) stay arguments of their own, because the kernels borrow views of
them (``borrow``). numba types a named tuple field by field, so a record built by ``options``
(every field coerced to its declared type) always has the same numba type: one compiled kernel
for all values.
"""

from __future__ import annotations

from typing import NamedTuple


class KernelOptions(NamedTuple):
    """The settings of one integration (every trajectory of a batch shares them)."""

    t_end: float          # integrate from t = 0 to t_end
    t_window: float       # the analysis window is [t_window, t_end]
    rtol: float           # relative and absolute tolerances of the error norm
    atol: float
    dt_out: float         # spacing of the uniform samples (0: none)
    max_steps: float      # step budget (accepted + rejected attempts), an integer
    exit_tol: float       # > 0: the early exit's return tolerance (0: integrate to t_end)
    with_lyapunov: bool   # integrate the variational equations (Lyapunov exponent)


def options(t_end: float, t_window: float, rtol: float, atol: float, dt_out: float,
            max_steps: int | float, exit_tol: float = 0.0,
            with_lyapunov: bool = False) -> KernelOptions:
    """A ``KernelOptions`` with every field of its declared type (so the kernels' numba
    signature never depends on whether a caller passed 1000 or 1000.0)."""
    return KernelOptions(float(t_end), float(t_window), float(rtol), float(atol), float(dt_out),
                         float(max_steps), float(exit_tol), bool(with_lyapunov))
