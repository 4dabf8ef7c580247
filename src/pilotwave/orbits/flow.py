"""The flow map and its derivative: a self-contained Dormand-Prince 5(4) integrator of the
state together with the variational equations (docs/continuation.md, "Monodromy").

The augmented system is y' = f(y; p), Phi' = J(y; p) Phi with Phi(0) = I, using the model's
own right-hand side and Jacobian-vector product (``Model.rhs``/``Model.jvp``: eq. 3 or eqs. 7-8).
The error is controlled on the state *and* the tangent columns, so the monodromy matrix is as
accurate as the orbit. It is deliberately separate from the sweep kernels (solvers/): it stops
exactly at t = T, keeps the full n x n tangent and samples the orbit on a uniform grid.
tests/test_orbits.py checks it against scipy's DOP853 at rtol 1e-12.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..model import Model
from ..solvers.cache import stabilise_cache_identity

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_UNDERFLOW = 2
STATUS_MAX_STEPS = 3
STATUS_NAMES = ("ok", "non-finite", "step underflow", "step budget exhausted")

# Dormand & Prince (1980) RK5(4)7M: stage weights, 5th-order weights, error weights (the flow
# is autonomous, so the nodes c_i are not needed)
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
])
_E = np.array([71 / 57600, 0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])


@nb.njit(cache=True, error_model="numpy")
def _augmented(rhs, jvp, z, p, n, ncol, out):
    """d/dt of z = (y, Phi[:, 0], ..., Phi[:, ncol-1]) into ``out``."""
    y = z[:n]
    rhs(y, p, out[:n])
    for j in range(ncol):
        jvp(y, p, z[n + j * n:n + (j + 1) * n], out[n + j * n:n + (j + 1) * n])


@nb.njit(cache=True, error_model="numpy")
def _integrate(rhs, jvp, z, p, n, ncol, T, rtol, atol, max_steps, t_out, samples):
    """Advance z from t = 0 to exactly t = T in place; sample y at the times t_out (sorted,
    within [0, T]) by cubic Hermite interpolation of the step ends. Returns (status, steps)."""
    m = z.shape[0]
    k = np.zeros((7, m))
    ynew = np.empty(m)
    stage = np.empty(m)
    err = np.empty(m)
    _augmented(rhs, jvp, z, p, n, ncol, k[0])
    # initial step from the size of the derivative (Hairer's simple rule)
    d0 = 0.0
    d1 = 0.0
    for i in range(m):
        sc = atol + rtol * abs(z[i])
        d0 += (z[i] / sc) ** 2
        d1 += (k[0, i] / sc) ** 2
    d0 = np.sqrt(d0 / m)
    d1 = np.sqrt(d1 / m)
    h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h = min(h, T)
    t = 0.0
    steps = 0
    nxt = 0
    nout = t_out.shape[0]
    while nxt < nout and t_out[nxt] <= 0.0:
        samples[nxt] = z[:n]
        nxt += 1
    if T <= 0.0:
        return STATUS_OK, 0
    while t < T:
        if steps >= max_steps:
            return STATUS_MAX_STEPS, steps
        last = t + h >= T
        if last:
            h = T - t
        if h <= 16.0 * 2.2e-16 * max(abs(t), 1.0):
            return STATUS_UNDERFLOW, steps
        for s in range(1, 7):
            for i in range(m):
                acc = z[i]
                for q in range(s):
                    acc += h * _A[s, q] * k[q, i]
                stage[i] = acc
            _augmented(rhs, jvp, stage, p, n, ncol, k[s])
        for i in range(m):
            ynew[i] = stage[i]  # stage 7 is evaluated at the 5th-order solution (FSAL)
            e = 0.0
            for q in range(7):
                e += _E[q] * k[q, i]
            err[i] = h * e
        en = 0.0
        for i in range(m):
            sc = atol + rtol * max(abs(z[i]), abs(ynew[i]))
            en += (err[i] / sc) ** 2
        en = np.sqrt(en / m)
        if not np.isfinite(en):
            h *= 0.2
            if h < 1e-300:
                return STATUS_NONFINITE, steps
            continue
        if en <= 1.0:
            steps += 1
            t_new = T if last else t + h
            # uniform samples by cubic Hermite interpolation on [t, t_new]
            while nxt < nout and t_out[nxt] <= t_new:
                th = (t_out[nxt] - t) / h
                h00 = (1 + 2 * th) * (1 - th) ** 2
                h10 = th * (1 - th) ** 2
                h01 = th * th * (3 - 2 * th)
                h11 = th * th * (th - 1)
                for i in range(n):
                    samples[nxt, i] = (h00 * z[i] + h10 * h * k[0, i] + h01 * ynew[i]
                                       + h11 * h * k[6, i])
                nxt += 1
            for i in range(m):
                z[i] = ynew[i]
                k[0, i] = k[6, i]
            t = t_new
            fac = 0.9 * en ** -0.2 if en > 0 else 10.0
            h *= min(10.0, max(0.2, fac))
        else:
            h *= max(0.2, 0.9 * en ** -0.2)
    return STATUS_OK, steps


@dataclass(frozen=True)
class FlowResult:
    """phi(y0, T), its derivative d phi / d y0 (None without tangent), optional samples."""

    y: np.ndarray
    jacobian: np.ndarray | None
    samples: np.ndarray | None
    status: int
    steps: int

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK


DEFAULT_RTOL = 1e-12
DEFAULT_ATOL = 1e-12
MAX_STEPS = 5_000_000


def flow(model: Model, p: np.ndarray, y0: np.ndarray, T: float, *, tangent: bool = True,
         n_samples: int = 0, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL) -> FlowResult:
    """Integrate ``model`` from ``y0`` over time ``T`` (packed parameters ``p``); with ``tangent``
    also the variational equations, giving d phi_T / d y0; ``n_samples`` uniform samples of the
    state on [0, T] (both ends included)."""
    n = model.dim
    ncol = n if tangent else 0
    z = np.zeros(n + n * ncol)
    z[:n] = y0
    for j in range(ncol):
        z[n + j * n + j] = 1.0
    t_out = np.linspace(0.0, T, n_samples) if n_samples else np.zeros(0)
    samples = np.full((n_samples, n), np.nan)
    stabilise_cache_identity(model.rhs)   # so that _integrate is found in numba's disk cache
    stabilise_cache_identity(model.jvp)   # by later processes, as the sweep kernels are
    status, steps = _integrate(model.rhs, model.jvp, z, np.ascontiguousarray(p, dtype=float), n,
                               ncol, float(T), rtol, atol, MAX_STEPS, t_out, samples)
    J = z[n:].reshape(ncol, n).T.copy() if tangent else None
    if status == STATUS_OK and not np.all(np.isfinite(z)):
        status = STATUS_NONFINITE
    return FlowResult(y=z[:n].copy(), jacobian=J, samples=samples if n_samples else None,
                      status=int(status), steps=int(steps))
