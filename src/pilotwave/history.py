"""A direct solver of the paper's integro-differential equation (2), for any force profile f.

    (1/sigma) x'' + x' = r int_{-inf}^t f(x(t) - x(s)) e^{-(t-s)} ds + A sin(B x)

This is the independent check of the multi-mode ODEs (``model/multimode.py``): it keeps the
whole path x(s) and evaluates the memory integral by quadrature over it, so it never uses the
cosine structure of the wave form.

Set-up: the particle rests at x0 for all s < 0 (since t = -infinity) and is kicked at t = 0,
X(0) = X0. The rest part of the history is integrated exactly,
int_{-inf}^0 f(x(t) - x0) e^{-(t-s)} ds = e^{-t} f(x(t) - x0); the part over [0, t] is cut at
z = t - s <= z_max (the neglected remainder is below r max|f| e^{-z_max}, 4e-17 r max|f| for
the default 40).

Discretisation, on the uniform grid t_n = n h (the kick at s = 0 is a grid point, so the
integrand is smooth on every quadrature interval); G = X' = sigma (F - X + A sin(B x)):

* memory force: the end-corrected trapezoidal rule (Euler-Maclaurin to h^2),
  F_n = r [ h sum'' g_m - (h^2/12) (dg/ds(t_n) - dg/ds(s_lo)) + e^{-t_n} f(x_n - x0) ],
  g_m = f(x_n - x_m) e^{-(n-m) h}, sum'' halving the end nodes m = lo = max(0, n - z_max/h)
  and m = n; dg/ds = (f(x_n - x(s)) - f'(x_n - x(s)) X(s)) e^{-(t_n - s)} (so the upper end
  f(0) - f'(0) X_n is linear in the unknown X_n);
* time stepping: the two-point Hermite (Obreschkoff) rule, fourth order and symmetric,
  y_{n+1} = y_n + h/2 (y'_n + y'_{n+1}) + h^2/12 (y''_n - y''_{n+1}) for y = x (y'' = G)
  and y = X (y'' = G' = sigma (F' - G + A B cos(B x) X), with the exact identity
  F' = r f(0) + X r int f'(x(t) - x(s)) e^{-(t-s)} ds - F, whose integral is summed in the
  same pass). X_{n+1} enters linearly and is eliminated exactly; x_{n+1} solves a scalar
  equation by Newton's method, started from a degree-7 Hermite extrapolation; each Newton
  pass over the history sums f, f' and f'' at once, and once the correction is below
  1e-8 (1 + |x|) the sums are Taylor-updated to the corrected position (error O(dx^3)), so a
  step normally costs one pass;
* both rules are symmetric with smooth integrands, so the global error expands in even
  powers, h^4, h^6, ...; Richardson extrapolation over ``levels`` halvings of h removes them
  one after the other (order 2 levels + 2). For sigma = r = 10 the base error at h = 0.01 is
  ~2.5e-5 and falls 16-fold per halving; h = 0.02 with three levels gives ~4e-10.

The force is either a numba-jitted ``force(u, q) -> (f, f', f'')`` (``q`` a float64 parameter
vector; the history sums run in compiled code), or any Python callable ``f(u)`` that accepts a
NumPy array (vectorised sums; slower), with optional ``fprime`` and ``fsecond`` (central
differences otherwise: they steer Newton's method and the O(h^4) F' term).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numba as nb
import numpy as np

from .errors import ParameterError, check_range
from .model import Params
from .history_forces import (bessel_force, bessel_gauss_force, force_of,  # noqa: F401
                             modes_force, sin_force)

NEWTON_TOL = 1e-8     # relative Newton correction below which the sums are Taylor-updated
ORDER = 4             # order of the base scheme (error expansion h^4, h^6, ...)
NEWTON_MAX = 12


# ---------------------------------------------------------------------------------- kernels
def _extrapolation_weights() -> np.ndarray:
    """Weights of the degree-7 Hermite extrapolation to tau = 1 from (x, h x', h^2 x'',
    h^3 x^(3)) at tau = 0 and tau = -1 (the Newton predictor; error O(h^8))."""
    V = np.zeros((8, 8))
    rows = [(0.0, d) for d in range(4)] + [(-1.0, d) for d in range(4)]
    for row, (tau, d) in enumerate(rows):
        for k in range(d, 8):
            coef = 1.0
            for i in range(d):
                coef *= (k - i)
            V[row, k] = coef * (tau ** (k - d) if k > d else 1.0)
    # p(1) = sum_k a_k with V a = data, so p(1) = weights @ data, weights = V^-T 1
    return np.linalg.solve(V.T, np.ones(8))


EXTRAP = _extrapolation_weights()


@nb.njit(cache=True)
def _predict(xs, Xs, G, Gd, n, h, wts):
    if n == 0:
        return xs[0] + h * (Xs[0] + h * (0.5 * G[0] + h * Gd[0] / 6.0))
    h2 = h * h
    h3 = h2 * h
    return (wts[0] * xs[n] + wts[1] * h * Xs[n] + wts[2] * h2 * G[n] + wts[3] * h3 * Gd[n]
            + wts[4] * xs[n - 1] + wts[5] * h * Xs[n - 1] + wts[6] * h2 * G[n - 1]
            + wts[7] * h3 * Gd[n - 1])


@nb.njit(cache=True)
def _solve_step(xp, Ft, dFt, D, dD, kappa, f0, xn, Xn, Gn, Gdn, sigma, r, A, B, h):
    """Given the candidate x_{n+1} = xp and the history sums there, eliminate X_{n+1} (it
    enters linearly) and return (Newton correction dx, X_{n+1}, G_{n+1}, G'_{n+1}).

    Ft = F - kappa X_{n+1} (the memory force without its X_{n+1}-dependent end correction),
    D = r int f'(x_{n+1} - x(s)) e^{-(t-s)} ds; dFt, dD their derivatives in x_{n+1}.
    G = X' = g0 + g1 X and G' = X'' = p0 + p1 X (from F' = r f(0) + X D - F)."""
    a = 0.5 * h
    b = h * h / 12.0
    S = A * math.sin(B * xp)
    C = A * B * math.cos(B * xp)
    dC = -A * B * B * math.sin(B * xp)
    g0 = sigma * (Ft + S)
    g1 = sigma * (kappa - 1.0)
    p0 = sigma * (r * f0 - (1.0 + sigma) * Ft - sigma * S)
    p1 = sigma * (D + C - kappa - sigma * (kappa - 1.0))
    den = 1.0 - a * g1 + b * p1
    X = (Xn + a * Gn + a * g0 + b * Gdn - b * p0) / den
    G = g0 + g1 * X
    Gd = p0 + p1 * X
    phi = xp - xn - a * (Xn + X) - b * (Gn - G)
    dg0 = sigma * (dFt + C)
    dp0 = -sigma * ((1.0 + sigma) * dFt + sigma * C)
    dp1 = sigma * (dD + dC)
    dX = (a * dg0 - b * dp0 - b * dp1 * X) / den
    dphi = 1.0 - a * dX + b * (dg0 + g1 * dX)
    return -phi / dphi, X, G, Gd


@nb.njit(cache=True)
def _hermite_kernel(force, q, sigma, r, A, B, h, n_win, xs, Xs, G, Gd, F, wts):
    """Fill xs, Xs, G = X', Gd = X'', F (length N + 1; xs[0], Xs[0] given); see module doc.

    ``force(u, q)`` returns (f(u), f'(u), f''(u))."""
    N = xs.shape[0] - 1
    x0 = xs[0]
    E = np.empty(n_win + 1)
    for i in range(n_win + 1):
        E[i] = math.exp(-h * i)
    f0, fp0, fpp0 = force(0.0, q)
    kappa = r * h * h * fp0 / 12.0
    # t = 0: only the rest history contributes, int_{-inf}^0 g(0) e^{s} ds = g(0)
    F[0] = r * f0
    D = r * fp0
    G[0] = sigma * (F[0] - Xs[0] + A * math.sin(B * x0))
    Gd[0] = sigma * (r * f0 + Xs[0] * D - F[0] - G[0] + A * B * math.cos(B * x0) * Xs[0])
    passes = 0
    for n in range(N):
        t1 = (n + 1) * h
        lo = max(0, n + 1 - n_win)
        tail = math.exp(-t1) if lo == 0 else 0.0
        X_lo = Xs[lo]
        xp = _predict(xs, Xs, G, Gd, n, h, wts)
        for it in range(NEWTON_MAX):
            passes += 1
            Sg = 0.5 * f0
            Sd = 0.0
            Sdd = 0.0
            for m in range(lo, n + 1):
                w = E[n + 1 - m]
                if m == lo:
                    w *= 0.5
                fu, fpu, fppu = force(xp - xs[m], q)
                Sg += w * fu
                Sd += w * fpu
                Sdd += w * fppu
            fu, fpu, fppu = force(xp - xs[lo], q)
            el = E[n + 1 - lo]
            gs_lo = (fu - fpu * X_lo) * el
            dgs_lo = (fpu - fppu * X_lo) * el
            ft, fpt, fppt = force(xp - x0, q)
            Ft = r * (h * Sg + tail * ft - (h * h / 12.0) * (f0 - gs_lo))
            dFt = r * (h * Sd + tail * fpt + (h * h / 12.0) * dgs_lo)
            ddFt = r * (h * Sdd + tail * fppt)
            D = r * (h * (Sd + 0.5 * fp0) + tail * fpt)
            dD = ddFt
            dx, X1, G1, Gd1 = _solve_step(xp, Ft, dFt, D, dD, kappa, f0, xs[n], Xs[n], G[n],
                                          Gd[n], sigma, r, A, B, h)
            if abs(dx) <= NEWTON_TOL * (1.0 + abs(xp)) or it == NEWTON_MAX - 1:
                # second-order update of the sums to the corrected position (error O(dx^3))
                x1 = xp + dx
                Ft1 = Ft + dx * (dFt + 0.5 * dx * ddFt)
                D1 = D + dx * dD
                _, X1, G1, Gd1 = _solve_step(x1, Ft1, dFt, D1, dD, kappa, f0, xs[n], Xs[n],
                                             G[n], Gd[n], sigma, r, A, B, h)
                xs[n + 1] = x1
                Xs[n + 1] = X1
                G[n + 1] = G1
                Gd[n + 1] = Gd1
                F[n + 1] = Ft1 + kappa * X1
                break
            xp = xp + dx
    return passes


def _hermite_python(f, fp, fpp, sigma, r, A, B, h, n_win, xs, Xs, G, Gd, F, wts):
    """The same scheme with NumPy-vectorised Python callables (slower, any force)."""
    N = xs.shape[0] - 1
    x0 = xs[0]
    E = np.exp(-h * np.arange(n_win + 1))

    def ev(u):
        return (np.asarray(f(u), dtype=np.float64), np.asarray(fp(u), dtype=np.float64),
                np.asarray(fpp(u), dtype=np.float64))

    z0 = ev(np.zeros(1))
    f0, fp0 = float(z0[0][0]), float(z0[1][0])
    kappa = r * h * h * fp0 / 12.0
    F[0] = r * f0
    D = r * fp0
    G[0] = sigma * (F[0] - Xs[0] + A * math.sin(B * x0))
    Gd[0] = sigma * (r * f0 + Xs[0] * D - F[0] - G[0] + A * B * math.cos(B * x0) * Xs[0])
    passes = 0
    for n in range(N):
        t1 = (n + 1) * h
        lo = max(0, n + 1 - n_win)
        tail = math.exp(-t1) if lo == 0 else 0.0
        w = E[n + 1 - np.arange(lo, n + 1)].copy()
        w[0] *= 0.5
        el = E[n + 1 - lo]
        xp = float(_predict(xs, Xs, G, Gd, n, h, wts))
        for it in range(NEWTON_MAX):
            passes += 1
            u = np.empty(n + 2 - lo)
            u[:-1] = xp - xs[lo:n + 1]
            u[-1] = xp - x0
            fu, du, ddu = ev(u)
            gs_lo = (fu[0] - du[0] * Xs[lo]) * el
            dgs_lo = (du[0] - ddu[0] * Xs[lo]) * el
            Ft = r * (h * (0.5 * f0 + fu[:-1] @ w) + tail * fu[-1]
                      - (h * h / 12.0) * (f0 - gs_lo))
            dFt = r * (h * (du[:-1] @ w) + tail * du[-1] + (h * h / 12.0) * dgs_lo)
            ddFt = r * (h * (ddu[:-1] @ w) + tail * ddu[-1])
            D = r * (h * (du[:-1] @ w + 0.5 * fp0) + tail * du[-1])
            dx, X1, G1, Gd1 = _solve_step(xp, Ft, dFt, D, ddFt, kappa, f0, xs[n], Xs[n], G[n],
                                          Gd[n], sigma, r, A, B, h)
            if abs(dx) <= NEWTON_TOL * (1.0 + abs(xp)) or it == NEWTON_MAX - 1:
                x1 = xp + dx
                Ft1 = Ft + dx * (dFt + 0.5 * dx * ddFt)
                D1 = D + dx * ddFt
                _, X1, G1, Gd1 = _solve_step(x1, Ft1, dFt, D1, ddFt, kappa, f0, xs[n], Xs[n],
                                             G[n], Gd[n], sigma, r, A, B, h)
                xs[n + 1], Xs[n + 1], G[n + 1], Gd[n + 1] = x1, X1, G1, Gd1
                F[n + 1] = Ft1 + kappa * X1
                break
            xp = xp + dx
    return passes


# ---------------------------------------------------------------------------------- driver
@dataclass(frozen=True)
class HistoryResult:
    """Richardson-extrapolated solution on the coarse grid t = 0, h, 2h, ..., t_end."""

    time: np.ndarray
    x: np.ndarray
    X: np.ndarray
    memory_force: np.ndarray       # r * memory integral (the multi-mode model's sum_j Y_j)
    error_estimate: np.ndarray     # |last - second-to-last Romberg column| of x, per time
    levels_x: np.ndarray           # (levels, n) raw trapezoidal solutions, coarse to fine
    h: float
    levels: int
    z_max: float
    elapsed_s: float
    passes_per_step: float         # history passes per step (Newton iterations), ~1


def _is_numba(fn) -> bool:
    return isinstance(fn, nb.core.registry.CPUDispatcher)


def _checked(params: Params, x0: float, X0: float, t_end: float, h: float, levels: int,
             z_max: float) -> tuple[float, float, float, float, float, int]:
    """The validated (x0, X0, t_end, h, z_max) and the number of coarse steps N0."""
    if not isinstance(params, Params):
        raise ParameterError("params", params, "must be a pilotwave.model.Params")
    t_end = check_range("t_end", t_end, gt=0.0)
    h = check_range("h", h, gt=0.0)
    z_max = check_range("z_max", z_max, gt=0.0)
    x0 = float(x0)
    X0 = float(X0)
    if not (math.isfinite(x0) and math.isfinite(X0)):
        raise ParameterError("x0/X0", (x0, X0), "must be finite")
    if int(levels) != levels or not 1 <= levels <= 6:
        raise ParameterError("levels", levels, "must be an integer in [1, 6]")
    N0 = int(round(t_end / h))
    if N0 < 1 or abs(N0 * h - t_end) > 1e-9 * t_end:
        raise ParameterError("h", h, f"must divide t_end = {t_end:g}")
    return x0, X0, t_end, h, z_max, N0


def _python_derivatives(force, fprime, fsecond):
    """f' and f'' of a Python force profile: the given ones, else central differences."""
    if not callable(force):
        raise ParameterError("force", force, "must be callable")
    eps = 1e-4
    if fprime is None:
        def fprime(u):
            return (np.asarray(force(u + eps)) - np.asarray(force(u - eps))) / (2.0 * eps)
    if fsecond is None:
        fp_ = fprime

        def fsecond(u):
            return (np.asarray(fp_(u + eps)) - np.asarray(fp_(u - eps))) / (2.0 * eps)
    return fprime, fsecond


def _richardson(cols: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Richardson extrapolation of solutions with steps h, h/2, ... (error terms h^4, h^6,
    ...): the best estimate and the size of its last correction (NaN for one level)."""
    levels = len(cols)
    T = [list(cols)]
    for j in range(1, levels):
        prev = T[-1]
        fac = 2.0 ** (ORDER + 2 * (j - 1)) - 1.0     # error terms h^4, h^6, h^8, ...
        T.append([prev[i] + (prev[i] - prev[i - 1]) / fac for i in range(1, len(prev))])
    best = T[-1][-1]
    est = np.abs(T[-1][-1] - T[-2][-1]) if levels > 1 else np.full_like(best, np.nan)
    return best, est


def solve_history(force, params: Params, x0: float, X0: float, t_end: float, *,
                  h: float = 0.02, levels: int = 3, q: np.ndarray | None = None,
                  fprime=None, fsecond=None, z_max: float = 40.0) -> HistoryResult:
    """Integrate eq. (2) for the force profile f from rest at ``x0`` kicked to ``X0`` at t = 0.

    ``force``: a numba function ``force(u, q) -> (f, f', f'')`` (fast path), or a Python
    callable ``f(u)`` accepting a NumPy array, with optional ``fprime``/``fsecond`` (central
    differences otherwise). ``h`` is the coarsest step (it must divide t_end); ``levels``
    solutions with h, h/2, ..., h/2^(levels-1) are combined by Richardson extrapolation
    (error terms h^4, h^6, ...: order 2 levels + 2). Returns values on the grid of step h.
    """
    x0, X0, t_end, h, z_max, N0 = _checked(params, x0, X0, t_end, h, levels, z_max)
    W0 = max(1, int(round(z_max / h)))
    numba_f = _is_numba(force)
    if not numba_f:
        fprime, fsecond = _python_derivatives(force, fprime, fsecond)
    qv = np.zeros(1) if q is None else np.ascontiguousarray(q, dtype=np.float64)

    s, r, A, B = params.sigma, params.r, params.A, params.B
    t0 = time.perf_counter()
    sols_x, sols_X, sols_F = [], [], []
    passes = steps = 0
    for lev in range(levels):
        m = 2 ** lev
        hl = h / m
        N = N0 * m
        xs = np.zeros(N + 1)
        Xs = np.zeros(N + 1)
        G = np.zeros(N + 1)
        Gd = np.zeros(N + 1)
        F = np.zeros(N + 1)
        xs[0], Xs[0] = x0, X0
        if numba_f:
            with warnings.catch_warnings():
                # forces calling scipy's cephes through ctypes cannot be cached: harmless
                warnings.simplefilter("ignore", nb.NumbaWarning)
                passes += _hermite_kernel(force, qv, s, r, A, B, hl, W0 * m, xs, Xs, G, Gd,
                                          F, EXTRAP)
        else:
            passes += _hermite_python(force, fprime, fsecond, s, r, A, B, hl, W0 * m, xs, Xs,
                                      G, Gd, F, EXTRAP)
        steps += N
        sols_x.append(xs[::m].copy())
        sols_X.append(Xs[::m].copy())
        sols_F.append(F[::m].copy())
    elapsed = time.perf_counter() - t0
    x, err = _richardson(sols_x)
    X, _ = _richardson(sols_X)
    Fm, _ = _richardson(sols_F)
    return HistoryResult(time=np.arange(N0 + 1) * h, x=x, X=X, memory_force=Fm,
                         error_estimate=err, levels_x=np.array(sols_x), h=h, levels=levels,
                         z_max=z_max, elapsed_s=elapsed, passes_per_step=passes / steps)


def solve_wave(wave: str, params: Params, x0: float, X0: float, t_end: float, *,
               modes: int | None = None, decay: float | None = None, exact: bool = False,
               **kw) -> HistoryResult:
    """``solve_history`` for a named wave form (see ``force_of``)."""
    force, q = force_of(wave, modes, decay, exact)
    return solve_history(force, params, x0, X0, t_end, q=q, **kw)
