"""The low-memory model of the paper, eqs. (8)-(9), state (x, v)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy.optimize import brentq

from ..errors import ParameterError
from .base import Model
from .params import InitialCondition, Params

INV_E = math.exp(-1.0)


@nb.njit(cache=True, inline="always")
def rhs(y, p, out):
    """Eq. (9): x' = v, v' = sigma ((r/e) sin v + A sin(B x) - v)."""
    sigma, r, A, B = p[0], p[1], p[2], p[3]
    out[0] = y[1]
    out[1] = sigma * (r * INV_E * math.sin(y[1]) + A * math.sin(B * y[0]) - y[1])


@nb.njit(cache=True, inline="always")
def jvp(y, p, v, out):
    sigma, r, A, B = p[0], p[1], p[2], p[3]
    out[0] = v[1]
    out[1] = sigma * (A * B * math.cos(B * y[0]) * v[0] + (r * INV_E * math.cos(y[1]) - 1.0) * v[1])


def pack(params: Params) -> np.ndarray:
    return np.array([params.sigma, params.r, params.A, params.B], dtype=np.float64)


def jacobian(params: Params, y: np.ndarray) -> np.ndarray:
    """The 2x2 Jacobian of eq. (9) (the appendix's matrix at y = (k pi/B, 0))."""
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
    description="low-memory model, paper eqs. (8)-(9)",
)
