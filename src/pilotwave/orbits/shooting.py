"""Periodic orbits by (multiple) shooting with Newton (docs/continuation.md, "Shooting").

Unknowns u = (y_0, ..., y_{m-1}, T): m points on the orbit, each mapped by the flow over T/m onto
the next, the last onto y_0 shifted by s = 2 pi n / B in x (n = 0: a back-and-forth orbit, closed;
n != 0: a runaway orbit, periodic modulo the potential's period; eq. 3 and eqs. 7-8 are
invariant under x -> x + 2 pi / B). One phase condition, f(y_ref) . (y_0 - y_ref) = 0, removes
the time-shift freedom. The Jacobian comes from the variational equations (``flow.flow``),
its derivative in a parameter from a central difference of the flow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..model import Model, Params, get_model
from .flow import STATUS_NAMES, flow

PARAMETERS = ("sigma", "r", "A", "B")  # order of Model.pack for the paper's models
FD_STEP = 1e-6                          # relative step of the parameter difference


def reduced(state: np.ndarray, B: float) -> np.ndarray:
    """``state`` with x taken modulo the potential's period 2 pi / B (eqs. 3 and 7-8 are
    invariant under that shift; a runaway walker's x would otherwise grow point by point)."""
    y = np.array(state, dtype=float)
    if B > 0.0:
        wl = 2.0 * math.pi / B
        y[0] -= wl * math.floor(y[0] / wl)
    return y


def param_index(name: str) -> int:
    if name not in PARAMETERS:
        raise ParameterError("vary", name, f"must be one of {', '.join(PARAMETERS)}")
    return PARAMETERS.index(name)


def params_of(p: np.ndarray) -> Params:
    return Params(*(float(v) for v in p[:4]))


@dataclass(frozen=True)
class Evaluation:
    """Residual G(u; p), its Jacobian dG/du (None when not asked) and the segment maps."""

    G: np.ndarray
    DG: np.ndarray | None
    monodromy: np.ndarray | None
    status: int

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.G)) if np.all(np.isfinite(self.G)) else math.inf


@dataclass(frozen=True)
class OrbitProblem:
    """The shooting equations of one model for an orbit with ``n_shift`` wavelengths a period."""

    model: Model
    n_shift: int = 0
    segments: int = 1
    rtol: float = 1e-12
    atol: float = 1e-12
    ref: tuple[np.ndarray, np.ndarray] | None = field(default=None, compare=False)

    @property
    def dim(self) -> int:
        return self.segments * self.model.dim + 1

    def shift(self, p: np.ndarray) -> float:
        """x shift per period, 2 pi n / B."""
        return 2.0 * math.pi * self.n_shift / p[3] if self.n_shift else 0.0

    def split(self, u: np.ndarray) -> tuple[np.ndarray, float]:
        n, m = self.model.dim, self.segments
        return u[: m * n].reshape(m, n), float(u[m * n])

    def pack_u(self, ys: np.ndarray, T: float) -> np.ndarray:
        return np.concatenate([np.asarray(ys, float).ravel(), [T]])

    def with_ref(self, u: np.ndarray, p: np.ndarray) -> "OrbitProblem":
        """The same problem with the phase condition anchored at the start point of ``u``."""
        y0 = self.split(u)[0][0].copy()
        f = np.empty(self.model.dim)
        self.model.rhs(y0, np.ascontiguousarray(p, float), f)
        return OrbitProblem(self.model, self.n_shift, self.segments, self.rtol, self.atol,
                            (y0, f / max(np.linalg.norm(f), 1e-300)))

    def evaluate(self, u: np.ndarray, p: np.ndarray, jacobian: bool = True) -> Evaluation:
        n, m = self.model.dim, self.segments
        ys, T = self.split(u)
        N = self.dim
        G = np.empty(N)
        DG = np.zeros((N, N)) if jacobian else None
        mono = np.eye(n)
        f = np.empty(n)
        status = 0
        for i in range(m):
            res = flow(self.model, p, ys[i], T / m, tangent=jacobian, rtol=self.rtol,
                       atol=self.atol)
            status = max(status, res.status)
            target = ys[(i + 1) % m].copy()
            if i == m - 1:
                target[0] += self.shift(p)
            G[i * n:(i + 1) * n] = res.y - target
            if jacobian:
                Mi = res.jacobian
                mono = Mi @ mono
                self.model.rhs(res.y, p, f)
                rows = slice(i * n, (i + 1) * n)
                DG[rows, i * n:(i + 1) * n] = Mi
                j = (i + 1) % m
                DG[rows, j * n:(j + 1) * n] -= np.eye(n)
                DG[rows, N - 1] = f / m
        y_ref, f_ref = self.ref if self.ref is not None else (ys[0], _unit_field(self, ys[0], p))
        G[N - 1] = float(f_ref @ (ys[0] - y_ref))
        if jacobian:
            DG[N - 1, :n] = f_ref
        return Evaluation(G, DG, mono if jacobian else None, status)

    def dparam(self, u: np.ndarray, p: np.ndarray, k: int) -> np.ndarray:
        """dG/dp_k by a central difference (the shift 2 pi n/B differentiated exactly)."""
        h = FD_STEP * max(1.0, abs(p[k]))
        pp, pm = p.copy(), p.copy()
        pp[k] += h
        pm[k] -= h
        ref = self.ref
        prob = self if ref is not None else self.with_ref(u, p)
        Gp = prob.evaluate(u, pp, jacobian=False).G
        Gm = prob.evaluate(u, pm, jacobian=False).G
        return (Gp - Gm) / (2.0 * h)


def _unit_field(problem: OrbitProblem, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    f = np.empty(problem.model.dim)
    problem.model.rhs(np.ascontiguousarray(y, float), np.ascontiguousarray(p, float), f)
    return f / max(np.linalg.norm(f), 1e-300)


@dataclass(frozen=True)
class NewtonResult:
    u: np.ndarray
    status: str          # "converged", "max-iterations", "diverged", "integration failed"
    residual: float
    iterations: int
    evaluation: Evaluation | None

    @property
    def converged(self) -> bool:
        return self.status == "converged"


NEWTON_TOL = 1e-10
NEWTON_MAX_ITER = 25


def newton(problem: OrbitProblem, u0: np.ndarray, p: np.ndarray, *, tol: float = NEWTON_TOL,
           max_iter: int = NEWTON_MAX_ITER) -> NewtonResult:
    """Damped Newton on G(u; p) = 0 with fixed parameters; never raises on non-convergence."""
    if problem.ref is None:
        problem = problem.with_ref(u0, p)
    u = np.array(u0, dtype=float)
    ev = problem.evaluate(u, p)
    for it in range(1, max_iter + 1):
        if ev.status or not np.isfinite(ev.norm):
            return NewtonResult(u, _failure(ev), ev.norm, it - 1, ev)
        try:
            du = np.linalg.solve(ev.DG, -ev.G)
        except np.linalg.LinAlgError:
            du = np.linalg.lstsq(ev.DG, -ev.G, rcond=None)[0]
        lam = 1.0
        while True:  # backtracking: accept the first step that lowers the residual
            trial = u + lam * du
            if trial[-1] > 0:
                ev_t = problem.evaluate(trial, p)
                if ev_t.status == 0 and ev_t.norm < max(ev.norm, 1e-300) * (1 - 1e-4 * lam) \
                        or (ev_t.status == 0 and ev.norm < 10 * tol):
                    break
            lam *= 0.5
            if lam < 1e-3:
                return NewtonResult(u, "diverged", ev.norm, it, ev)
        u, ev = trial, ev_t
        scale = max(1.0, float(np.max(np.abs(u))))
        if ev.norm < tol * scale and np.linalg.norm(lam * du) < 1e3 * tol * scale:
            return NewtonResult(u, "converged", ev.norm, it, ev)
    return NewtonResult(u, "max-iterations", ev.norm, max_iter, ev)


def _failure(ev: Evaluation) -> str:
    if ev.status:
        return f"integration failed ({STATUS_NAMES[ev.status]})"
    return "diverged"


def resolve_model(model: str | Model) -> Model:
    m = get_model(model)
    if m.name not in ("full", "lowmemory"):
        raise ParameterError("model", m.name, "periodic orbits are implemented for the paper's "
                             "models: full, lowmemory")
    return m
