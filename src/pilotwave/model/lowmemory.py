"""The low-memory model of the paper, eqs. (7)-(8), state (x, v)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..numerics.jit import inlined
from ..numerics.sincos import cos, sin, sin_cos
from .base import Model
from .params import InitialCondition, Params

INV_E = math.exp(-1.0)


@inlined
def _field(sigma, r, A, sx, sv, v):
    """Eq. (8)'s right-hand side given sx = sin(B x), sv = sin v: (x', v')."""
    return v, sigma * (r * INV_E * sv + A * sx - v)


@inlined
def _tangent(sigma, r, A, B, cx, cv, w0, w1):
    """The Jacobian of eq. (8) applied to (w0, w1), given cx = cos(B x), cv = cos v."""
    return w1, sigma * (A * B * cx * w0 + (r * INV_E * cv - 1.0) * w1)


@inlined
def rhs_at(Y, i, P, j, D, k, s):
    """Eq. (8) on strided storage (state Y[i + c s], parameters (sigma, r, A, B) P[j + c s],
    derivative D[k + c s]; see ``full.rhs_at``): x' = v, v' = sigma ((r/e) sin v + A sin(B x) - v)."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, v = Y[i], Y[i + s]
    D[k], D[k + s] = _field(sigma, r, A, sin(B * x), sin(v), v)


@inlined
def jvp_at(Y, i, P, j, V, m, D, k, s):
    """The Jacobian of eq. (8) at Y[i + c s] applied to V[m + c s], into D[k + c s]."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, v = Y[i], Y[i + s]
    D[k], D[k + s] = _tangent(sigma, r, A, B, cos(B * x), cos(v), V[m], V[m + s])


@inlined
def rhs_jvp_at(Y, i, P, j, V, m, D, k, E, e, s):
    """``rhs_at`` into D[k + c s] and ``jvp_at`` (tangent V[m + c s]) into E[e + c s], each
    sine with its cosine from one ``sin_cos`` (bitwise the two functions' values)."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, v = Y[i], Y[i + s]
    w0, w1 = V[m], V[m + s]
    sx, cx = sin_cos(B * x)
    sv, cv = sin_cos(v)
    D[k], D[k + s] = _field(sigma, r, A, sx, sv, v)
    E[e], E[e + s] = _tangent(sigma, r, A, B, cx, cv, w0, w1)


@inlined
def rhs(y, p, out):
    """Eq. (8) for a state vector (``rhs_at`` with s = 1)."""
    rhs_at(y, 0, p, 0, out, 0, 1)


@inlined
def jvp(y, p, v, out):
    """The Jacobian of eq. (8) at ``y`` applied to ``v`` (``jvp_at`` with s = 1)."""
    jvp_at(y, 0, p, 0, v, 0, out, 0, 1)


def pack(params: Params) -> np.ndarray:
    return np.array([params.sigma, params.r, params.A, params.B], dtype=np.float64)


def jacobian(params: Params, y: np.ndarray) -> np.ndarray:
    """The 2x2 Jacobian of eq. (8) (the appendix's matrix at y = (k pi/B, 0))."""
    s, r, A, B = params.sigma, params.r, params.A, params.B
    x, v = float(y[0]), float(y[1])
    return np.array([[0.0, 1.0],
                     [s * A * B * math.cos(B * x), s * (r / math.e * math.cos(v) - 1.0)]])


def free_walker_speed(params: Params) -> float:
    """Positive root of v = (r/e) sin v, the low-memory free walking speed; needs r > e."""
    c = params.r / math.e
    if not c > 1.0:
        raise ParameterError("r", params.r, "must be > e for a low-memory free walker")
    # g(v) = c sin v - v is positive just right of 0 and negative at v = pi.
    from scipy.optimize import brentq   # here, not at import: scipy.optimize takes ~0.5 s

    return brentq(lambda v: c * math.sin(v) - v, 1e-12, math.pi, xtol=1e-15, rtol=1e-15)


def initial_state(params: Params, ic: InitialCondition) -> np.ndarray:
    x0 = ic.position(params)
    if ic.kind == "stationary":
        y = np.array([x0, 0.0])
    elif ic.kind == "walker":
        y = np.array([x0, free_walker_speed(params)])
    else:
        y = np.array([x0, float(ic.X0)])
    y[1] += ic.perturbation
    return ic.checked(y)


LOWMEMORY = Model(
    name="lowmemory",
    variables=("x", "v"),
    rhs=rhs,
    jvp=jvp,
    pack=pack,
    initial_state=initial_state,
    jacobian=jacobian,
    description="low-memory model, paper eqs. (7)-(8)",
)
