"""The Hopf point where the trough state x = pi/B loses stability and its first Lyapunov
coefficient (docs/continuation.md, "Hopf").

The full model's trough is a Hopf point at r_c = 1 + AB sigma/(sigma+1) (eq. 5) with frequency
omega = sqrt(AB sigma/(sigma+1)) (eq. 6); the low-memory model's at r = e with
omega = sqrt(AB sigma) (App. A, eq. A1). The first Lyapunov coefficient l1 (Kuznetsov,
Elements of Applied Bifurcation Theory, eq. 3.20) decides the side: l1 < 0 supercritical (a
stable small orbit for r > r_c), l1 > 0 subcritical (an unstable one for r < r_c). The second and
third derivatives of eqs. 3 and 7-8 are written out below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import Model, Params
from ..stability import eigenvalues
from .orbit import OrbitGuess
from .shooting import PARAMETERS


def _forms(model: Model, p: Params, y: np.ndarray):
    """Bilinear B(u, v) and trilinear C(u, v, w) forms of the model's right-hand side at y."""
    s, r, A, Bw = p.sigma, p.r, p.A, p.B
    x = y[0]
    if model.name == "full":
        def Bf(u, v):
            return np.array([0, -s * A * Bw**2 * math.sin(Bw * x) * u[0] * v[0],
                             -(u[1] * v[3] + u[3] * v[1]), u[1] * v[2] + u[2] * v[1]])

        def Cf(u, v, w):
            return np.array([0, -s * A * Bw**3 * math.cos(Bw * x) * u[0] * v[0] * w[0], 0, 0])
    else:
        c = r / math.e
        vel = y[1]

        def Bf(u, v):
            return np.array([0, s * (-c * math.sin(vel) * u[1] * v[1]
                                     - A * Bw**2 * math.sin(Bw * x) * u[0] * v[0])])

        def Cf(u, v, w):
            return np.array([0, s * (-c * math.cos(vel) * u[1] * v[1] * w[1]
                                     - A * Bw**3 * math.cos(Bw * x) * u[0] * v[0] * w[0])])
    return Bf, Cf


@dataclass(frozen=True)
class HopfPoint:
    params: Params            # at the Hopf point
    vary: str
    omega: float              # imaginary part of the critical eigenvalue pair
    q: np.ndarray             # critical eigenvector, <q, q> = 1
    l1: float                 # first Lyapunov coefficient
    dmu: float                # d Re(lambda) / d(parameter) at the point

    @property
    def kind(self) -> str:
        return "supercritical" if self.l1 < 0 else "subcritical"

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega


def first_lyapunov(model: Model, params: Params, y0: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(l1, omega, q) at the equilibrium y0 whose Jacobian has eigenvalues +- i omega."""
    J = model.jacobian(params, y0)
    mu, V = np.linalg.eig(J)
    i = int(np.argmax(np.where(np.abs(mu.real) < 1e-6 * max(1, np.abs(mu).max()), mu.imag, -np.inf)))
    omega = float(mu[i].imag)
    q = V[:, i] / np.linalg.norm(V[:, i])
    muT, W = np.linalg.eig(J.T)
    pa = W[:, int(np.argmin(np.abs(muT - (-1j * omega))))]
    pa = pa / np.conj(np.vdot(pa, q))     # <p, q> = conj(p) . q = 1
    Bf, Cf = _forms(model, params, y0)
    n = len(y0)
    a = np.linalg.solve(J, Bf(q, np.conj(q)))
    b = np.linalg.solve(2j * omega * np.eye(n) - J, Bf(q, q))
    val = (np.vdot(pa, Cf(q, q, np.conj(q))) - 2 * np.vdot(pa, Bf(q, a))
           + np.vdot(pa, Bf(np.conj(q), b)))
    return float(val.real / (2.0 * omega)), omega, q


def hopf_value(params: Params, vary: str, model: Model) -> float | None:
    """The value of ``vary`` where the trough loses stability through the Hopf pair (eqs. 5,
    A1), the others fixed; None where there is none."""
    s, r, A, B = params.sigma, params.r, params.A, params.B
    if model.name == "lowmemory":
        return math.e if vary == "r" else None
    AB = A * B
    if vary == "r":
        return 1.0 + AB * s / (s + 1.0)
    if vary in ("A", "B"):
        other = B if vary == "A" else A
        return (r - 1.0) * (s + 1.0) / (other * s) if other > 0 and r > 1 else None
    q = (r - 1.0) / AB if AB > 0 else math.inf       # sigma/(sigma+1) = q
    return q / (1.0 - q) if 0 < q < 1 else None


def _with(params: Params, vary: str, value: float) -> Params:
    d = params.as_dict()
    d[vary] = value
    return Params(**d)


def _mu(params: Params, model: Model) -> float:
    ev = eigenvalues(params, k=1, model=model.name)
    pair = ev[np.abs(ev.imag) > 0]
    return float(pair.real.max()) if pair.size else float(ev.real.max())


def hopf_point(params: Params, vary: str, model: Model) -> HopfPoint | None:
    lam = hopf_value(params, vary, model)
    if lam is None or not lam > 0:
        return None
    hp = _with(params, vary, lam)
    y0 = np.zeros(model.dim)
    y0[0] = math.pi / hp.B
    l1, omega, q = first_lyapunov(model, hp, y0)
    h = 1e-6 * max(1.0, lam)
    dmu = (_mu(_with(params, vary, lam + h), model) - _mu(_with(params, vary, lam - h), model)) / (2 * h)
    return HopfPoint(hp, vary, omega, q, l1, dmu)


def hopf_orbit_guess(hp: HopfPoint, model: Model, amplitude: float = 0.05
                     ) -> tuple[Params, OrbitGuess, float]:
    """A small orbit near the Hopf point from the normal form: at parameter offset delta with
    |z|^2 = -mu / (omega l1) = amplitude^2, the orbit is y* + 2 Re(z q e^{i omega t}).
    Returns (parameters, guess, delta)."""
    delta = -amplitude**2 * hp.omega * hp.l1 / hp.dmu
    lam = getattr(hp.params, hp.vary) + delta
    params = _with(hp.params, hp.vary, lam)
    y = np.zeros(model.dim)
    y[0] = math.pi / params.B
    y = y + 2 * amplitude * np.real(hp.q * np.exp(-1j * np.angle(hp.q[1])))  # X maximal at t=0
    return params, OrbitGuess(y, 2 * math.pi / hp.omega, 0, "Hopf normal form"), delta


def predicted_amplitude_X(hp: HopfPoint, value: float) -> float:
    """max X - X* of the small orbit at parameter ``value`` predicted by the normal form."""
    mu = hp.dmu * (value - getattr(hp.params, hp.vary))
    z2 = -mu / (hp.omega * hp.l1)
    return 2.0 * math.sqrt(z2) * abs(hp.q[1]) if z2 > 0 else math.nan


__all__ = ["HopfPoint", "PARAMETERS", "first_lyapunov", "hopf_orbit_guess", "hopf_point",
           "hopf_value", "predicted_amplitude_X"]
