"""The Lorenz-like model of the paper, eq. (3), state (x, X, Y, Z)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..numerics.jit import inlined
from ..numerics.sincos import cos, sin, sin_cos
from .base import Model
from .params import InitialCondition, Params


@inlined
def _field(sigma, r, A, sn, X, Yw, Z):
    """Eq. (3)'s right-hand side given sn = sin(B x): (x', X', Y', Z')."""
    return X, sigma * (Yw - X + A * sn), -X * Z + r * X - Yw, X * Yw - Z


@inlined
def _tangent(sigma, r, A, B, cs, X, Yw, Z, v0, v1, v2, v3):
    """The Jacobian of eq. (3) applied to (v0, v1, v2, v3), given cs = cos(B x)."""
    return (v1, sigma * (v2 - v1 + A * B * cs * v0), (r - Z) * v1 - v2 - X * v3,
            Yw * v1 + X * v2 - v3)


@inlined
def rhs_at(Y, i, P, j, D, k, s):
    """Eq. (3) on strided storage: the state is Y[i + c s], the parameters (sigma, r, A, B)
    P[j + c s], the derivative goes to D[k + c s]. s = 1 is a plain vector; s = the lane count
    is one lane of the lane kernel's rows (``solvers.lanes``), so both kernels evaluate the
    same expressions: x' = X, X' = sigma (Y - X + A sin(B x)), Y' = -XZ + rX - Y, Z' = XY - Z.
    The sine is ``numerics.sincos.sin`` (below 1 ulp, vectorisable)."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, X, Yw, Z = Y[i], Y[i + s], Y[i + 2 * s], Y[i + 3 * s]
    D[k], D[k + s], D[k + 2 * s], D[k + 3 * s] = _field(sigma, r, A, sin(B * x), X, Yw, Z)


@inlined
def jvp_at(Y, i, P, j, V, m, D, k, s):
    """The Jacobian of eq. (3) at the state Y[i + c s] applied to the tangent V[m + c s], into
    D[k + c s] (strided as in ``rhs_at``)."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, X, Yw, Z = Y[i], Y[i + s], Y[i + 2 * s], Y[i + 3 * s]
    v0, v1, v2, v3 = V[m], V[m + s], V[m + 2 * s], V[m + 3 * s]
    D[k], D[k + s], D[k + 2 * s], D[k + 3 * s] = _tangent(sigma, r, A, B, cos(B * x), X, Yw, Z,
                                                          v0, v1, v2, v3)


@inlined
def rhs_jvp_at(Y, i, P, j, V, m, D, k, E, e, s):
    """``rhs_at`` into D[k + c s] and ``jvp_at`` (tangent V[m + c s]) into E[e + c s], with
    sin(B x) and cos(B x) from one ``sin_cos``: bitwise the two functions' values, for one
    reduction and one pair of polynomials instead of two (the lane kernel's stages with the
    variational equations)."""
    sigma, r, A, B = P[j], P[j + s], P[j + 2 * s], P[j + 3 * s]
    x, X, Yw, Z = Y[i], Y[i + s], Y[i + 2 * s], Y[i + 3 * s]
    v0, v1, v2, v3 = V[m], V[m + s], V[m + 2 * s], V[m + 3 * s]
    sn, cs = sin_cos(B * x)
    D[k], D[k + s], D[k + 2 * s], D[k + 3 * s] = _field(sigma, r, A, sn, X, Yw, Z)
    E[e], E[e + s], E[e + 2 * s], E[e + 3 * s] = _tangent(sigma, r, A, B, cs, X, Yw, Z,
                                                          v0, v1, v2, v3)


@inlined
def rhs(y, p, out):
    """Eq. (3) for a state vector ``y`` and packed parameters ``p`` (``rhs_at`` with s = 1)."""
    rhs_at(y, 0, p, 0, out, 0, 1)


@inlined
def jvp(y, p, v, out):
    """Jacobian of eq. (3) at ``y`` applied to ``v`` (``jvp_at`` with s = 1)."""
    jvp_at(y, 0, p, 0, v, 0, out, 0, 1)


def pack(params: Params) -> np.ndarray:
    return np.array([params.sigma, params.r, params.A, params.B], dtype=np.float64)


def jacobian(params: Params, y: np.ndarray) -> np.ndarray:
    """The 4x4 Jacobian of eq. (3) at state ``y`` (the paper's matrix at y = (k pi/B, 0, 0, 0))."""
    s, r, A, B = params.sigma, params.r, params.A, params.B
    x, X, Y, Z = (float(v) for v in y)
    return np.array([
        [0.0, 1.0, 0.0, 0.0],
        [s * A * B * math.cos(B * x), -s, s, 0.0],
        [0.0, r - Z, -1.0, -X],
        [0.0, Y, X, -1.0],
    ])


def free_walker_speed(params: Params) -> float:
    """Speed of the free steady walker, sqrt(r - 1) (Sec. III, A = 0); needs r > 1."""
    if not params.r > 1.0:
        raise ParameterError("r", params.r, "must be > 1 for a free steady walker (sqrt(r-1))")
    return math.sqrt(params.r - 1.0)


def initial_state(params: Params, ic: InitialCondition) -> np.ndarray:
    """The paper's initial conditions (docs/models.md, "Initial conditions")."""
    x0 = ic.position(params)
    if ic.kind == "stationary":
        y = np.array([x0, 0.0, 0.0, 0.0])
    elif ic.kind == "walker":
        u = free_walker_speed(params)
        y = np.array([x0, u, u, params.r - 1.0])
    else:  # custom: (x0, X0, X0, X0**2)
        V = float(ic.X0)
        y = np.array([x0, V, V, V * V])
    y[1] += ic.perturbation
    return ic.checked(y)


def equilibrium(params: Params, k: int) -> np.ndarray:
    """Stationary state x = k pi / B, X = Y = Z = 0 (Sec. III); odd k troughs, even k peaks."""
    if params.A == 0.0:
        raise ParameterError("A", 0.0, "must be > 0 for isolated equilibria k*pi/B "
                             "(with A = 0 every position is an equilibrium)")
    B = params.B
    if not B > 0.0:
        raise ParameterError("B", B, "must be > 0 for the equilibria k*pi/B")
    return np.array([k * math.pi / B, 0.0, 0.0, 0.0])


def free_walker(params: Params, x0: float = 0.0, t: float = 0.0, sign: int = 1) -> np.ndarray:
    """The steadily moving free walker for A = 0: x = x0 + X t, X = Y = +-sqrt(r-1), Z = r - 1."""
    u = sign * free_walker_speed(params)
    return np.array([x0 + u * t, u, u, params.r - 1.0])


def wave_field(x: np.ndarray, state: np.ndarray, r: float) -> np.ndarray:
    """The wave field h(x, t) of the wave form W = cos, recovered from the state (x_d, X, Y, Z).

    h(x, t) = int_{-inf}^t cos(x - x_d(s)) e^{-(t-s)} ds. Writing x - x_d(s) = (x - x_d(t)) +
    (x_d(t) - x_d(s)) and using the paper's definitions Y = r int sin(x_d(t) - x_d(s)) e^{-(t-s)} ds
    and Z = r - r int cos(x_d(t) - x_d(s)) e^{-(t-s)} ds (below eq. 3):

        h(x, t) = [(r - Z) cos(x - x_d) - Y sin(x - x_d)] / r,

    so that the propulsion force -r dh/dx at x = x_d is Y. Zero for r = 0 (no waves).
    """
    x = np.asarray(x, dtype=float)
    x_d, Y, Z = float(state[0]), float(state[2]), float(state[3])
    if r == 0:
        return np.zeros_like(x)
    return ((r - Z) * np.cos(x - x_d) - Y * np.sin(x - x_d)) / r


FULL = Model(
    name="full",
    variables=("x", "X", "Y", "Z"),
    rhs=rhs,
    jvp=jvp,
    pack=pack,
    initial_state=initial_state,
    jacobian=jacobian,
    description="Lorenz-like model, paper eq. (3)",
)
