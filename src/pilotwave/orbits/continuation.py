"""Pseudo-arclength continuation of periodic orbits in one parameter, with step control and
the location of folds, period doublings and Neimark-Sacker points (docs/continuation.md).

The unknowns are w = (u, lambda): the shooting unknowns of ``shooting.OrbitProblem`` and the
varied parameter. A step predicts w + ds t along the unit tangent t (the null vector of
[dG/du, dG/dlambda]) and corrects with Newton on (G = 0, t . (w - w_pred) = 0); the phase
condition is re-anchored at every accepted point. A special point is detected by a sign change
of its test function between two points (``Floquet.test_functions``; for a fold the tangent's
lambda component) and located by the secant method on the arclength from the earlier point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from .floquet import Floquet, floquet
from .orbit import PeriodicOrbit, orbit_from
from .shooting import NewtonResult, OrbitProblem, params_of
from .flow import flow

CORRECTOR_TOL = 1e-9
CORRECTOR_MAX_ITER = 10
RESIDUAL_FLOOR = 1e-10   # |G| below this (relative) is converged: ~100 x the flow's rtol
LOCATE_ITER = 8
MAX_PERIOD = 500.0   # a branch whose period grows past this is approaching a homoclinic orbit
MAX_MULTIPLIER = 1e8  # beyond, single-segment shooting loses accuracy (use more segments)


@dataclass
class Settings:
    ds: float = 0.02
    ds_min: float = 1e-6
    ds_max: float = 0.5
    max_points: int = 400
    detect: bool = True
    # no special points are detected over this many first steps: a branch switched at a
    # bifurcation point starts beside it, where the test functions are ambiguous (the doubled
    # orbit at a period doubling has a second multiplier at +1, a pitchfork in the doubled problem)
    detect_after: int = 0


@dataclass
class ContinuationPoint:
    w: np.ndarray
    tangent: np.ndarray
    floquet: Floquet
    iterations: int
    residual: float
    evaluation: object = field(default=None, repr=False)


@dataclass
class SpecialPoint:
    kind: str            # "fold", "period-doubling", "neimark-sacker", "hopf"
    value: float         # the parameter
    period: float
    max_X: float
    index: int           # position on the branch (the point after which it lies)
    multipliers: np.ndarray
    u: np.ndarray = field(repr=False)
    tangent: np.ndarray | None = field(default=None, repr=False)


@dataclass
class BranchSink:
    """Callbacks that receive each point and special point as it is found (the store)."""

    point: Callable[[PeriodicOrbit, ContinuationPoint], None] = lambda orbit, cp: None
    special: Callable[[SpecialPoint], None] = lambda sp: None


class Continuation:
    """One branch of ``problem`` in parameter ``k`` (index into the packed parameters)."""

    def __init__(self, problem: OrbitProblem, p: np.ndarray, k: int, bounds: tuple[float, float],
                 settings: Settings = Settings()):
        self.problem = problem
        self.p = np.array(p, dtype=float)
        self.k = k
        self.lo, self.hi = min(bounds), max(bounds)
        self.settings = settings

    # -- the extended system ---------------------------------------------------------------

    def weights(self, size: int) -> np.ndarray:
        """Arclength weights: the shooting unknowns count as their mean square, the parameter
        in full, so that a step moves the parameter whatever the number of segments."""
        W = np.full(size, 1.0 / (size - 1))
        W[-1] = 1.0
        return W

    def unit(self, t: np.ndarray) -> np.ndarray:
        return t / math.sqrt(float(t @ (self.weights(t.size) * t)))

    def params_of_base(self, params):
        """``params`` with the values this continuation holds fixed (its packed vector)."""
        return params_of(self.p)

    def params(self, lam: float) -> np.ndarray:
        q = self.p.copy()
        q[self.k] = lam
        return q

    def system(self, prob: OrbitProblem, w: np.ndarray):
        """G(u, lambda), [dG/du, dG/dlambda] and the evaluation."""
        u, lam = w[:-1], float(w[-1])
        q = self.params(lam)
        ev = prob.evaluate(u, q)
        if ev.status or not np.isfinite(ev.norm):
            return ev.G, None, ev
        Gl = prob.dparam(u, q, self.k)
        return ev.G, np.column_stack([ev.DG, Gl]), ev

    @staticmethod
    def tangent(J: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
        """Unit null vector of the N x (N+1) matrix J, oriented along ``previous``."""
        N = J.shape[0]
        c = previous if previous is not None else np.eye(N + 1)[-1]
        A = np.vstack([J, c])
        rhs = np.zeros(N + 1)
        rhs[-1] = 1.0
        t = np.linalg.lstsq(A, rhs, rcond=None)[0]
        t /= np.linalg.norm(t)
        return t if previous is None or t @ previous >= 0 else -t

    def unit_tangent(self, J: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
        return self.unit(self.tangent(J, previous))

    def correct(self, prob: OrbitProblem, w_pred: np.ndarray, t: np.ndarray):
        """Newton on (G = 0, t . (w - w_pred) = 0); returns (w, J, ev, iterations) or None."""
        w = w_pred.copy()
        tw = self.weights(t.size) * t
        for it in range(1, CORRECTOR_MAX_ITER + 1):
            G, J, ev = self.system(prob, w)
            if J is None:
                return None
            F = np.concatenate([G, [tw @ (w - w_pred)]])
            scale = max(1.0, float(np.max(np.abs(w))))
            if it > 1 and np.linalg.norm(F) < RESIDUAL_FLOOR * scale:
                # at the integrator's noise level: the update would only be noise amplified
                # by the conditioning (leading multipliers of 1e3 and more)
                return w, J, ev, it - 1
            dw = np.linalg.solve(np.vstack([J, tw]), -F)
            w = w + dw
            if not np.all(np.isfinite(w)) or w[-2] <= 0:
                return None
            scale = max(1.0, float(np.max(np.abs(w))))
            if np.linalg.norm(dw) < CORRECTOR_TOL * scale:
                G, J, ev = self.system(prob, w)
                if J is None or ev.norm > 1e2 * CORRECTOR_TOL * scale:
                    return None
                return w, J, ev, it
        return None

    def point(self, prob: OrbitProblem, w: np.ndarray, J: np.ndarray, ev, t_prev, iterations):
        y0 = prob.split(w[:-1])[0][0]
        f = np.empty(prob.model.dim)
        prob.model.rhs(y0, self.params(w[-1]), f)
        return ContinuationPoint(w, self.unit_tangent(J, t_prev), floquet(ev.monodromy, f),
                                 iterations, ev.norm, ev)

    def orbit(self, cp: ContinuationPoint, prob: OrbitProblem) -> PeriodicOrbit:
        u = cp.w[:-1]
        q = self.params(cp.w[-1])
        ev = cp.evaluation if cp.evaluation is not None else prob.evaluate(u, q)
        res = NewtonResult(u, "converged", cp.residual, cp.iterations, ev)
        return orbit_from(prob, q, res)

    # -- the run ----------------------------------------------------------------------------

    def run(self, u0: np.ndarray, direction: float = 1.0, sink: BranchSink = BranchSink(),
            t0: np.ndarray | None = None, stop_on: tuple[str, ...] = ()
            ) -> tuple[list[ContinuationPoint], list[SpecialPoint], str]:
        """Continue from the converged unknowns ``u0`` at the base parameter. ``direction``
        +1/-1 chooses increasing/decreasing parameter at the start (or ``t0`` a start tangent).
        Returns the points, the special points and the reason the branch stopped."""
        s = self.settings
        w = np.concatenate([u0, [self.p[self.k]]])
        prob = self.problem.with_ref(u0, self.params(w[-1]))
        G, J, ev = self.system(prob, w)
        if J is None or ev.norm > 1e-6 * max(1.0, float(np.max(np.abs(w)))):
            return [], [], f"start point is not an orbit (residual {ev.norm:.2g})"
        if t0 is None:
            t0 = self.unit_tangent(J, None) * direction
            if t0[-1] * direction < 0:
                t0 = -t0
        cp = self.point(prob, w, J, ev, t0, 0)
        points = [cp]
        specials: list[SpecialPoint] = []
        sink.point(self.orbit(cp, prob), cp)
        ds = s.ds
        reason = "maximum number of points"
        try:
            while len(points) < s.max_points:
                prev = points[-1]
                prob = self.problem.with_ref(prev.w[:-1], self.params(prev.w[-1]))
                got = self.correct(prob, prev.w + ds * prev.tangent, prev.tangent)
                if got is None:
                    ds *= 0.5
                    if ds < s.ds_min:
                        reason = f"lost convergence (step below {s.ds_min:g})"
                        break
                    continue
                w, J, ev, its = got
                cp = self.point(prob, w, J, ev, prev.tangent, its)
                if s.detect and len(points) > s.detect_after:
                    for sp in self.detect(prev, cp, prob, len(points) - 1):
                        specials.append(sp)
                        sink.special(sp)
                points.append(cp)
                if any(sp.kind in stop_on for sp in specials):
                    reason = f"stopped at the {specials[-1].kind}"
                    sink.point(self.orbit(cp, prob), cp)
                    break
                orbit = self.orbit(cp, prob)
                sink.point(orbit, cp)
                lam, T = float(w[-1]), float(w[-2])
                if not self.lo <= lam <= self.hi:
                    reason = f"left the range [{self.lo:g}, {self.hi:g}] at {lam:.6g}"
                    break
                if T > MAX_PERIOD:
                    reason = f"period {T:.4g} above {MAX_PERIOD:g} (towards a homoclinic orbit)"
                    break
                if orbit.status != "converged":
                    reason = f"orbit {orbit.status}"
                    break
                if not orbit.floquet or not orbit.floquet.trivial_ok:
                    reason = "trivial multiplier departs from 1 (inaccurate monodromy)"
                    break
                if abs(orbit.floquet.leading) > MAX_MULTIPLIER:
                    reason = (f"leading multiplier {abs(orbit.floquet.leading):.3g} above "
                              f"{MAX_MULTIPLIER:g} (use more shooting segments)")
                    break
                ds = min(s.ds_max, ds * 1.5) if its <= 4 else (ds * 0.5 if its >= 8 else ds)
        except KeyboardInterrupt:
            reason = "interrupted"
        return points, specials, reason

    # -- special points ---------------------------------------------------------------------

    def detect(self, a: ContinuationPoint, b: ContinuationPoint, prob: OrbitProblem,
               index: int) -> list[SpecialPoint]:
        found = []
        ta, tb = a.floquet.test_functions(), b.floquet.test_functions()
        tests = {"fold": (a.tangent[-1], b.tangent[-1])}
        for kind in ("period-doubling", "neimark-sacker"):
            tests[kind] = (ta[kind], tb[kind])
        for kind, (fa, fb) in tests.items():
            if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb >= 0:
                continue
            sp = self.locate(kind, a, b, prob, index)
            if sp is not None:
                found.append(sp)
        return found

    def test_value(self, kind: str, cp: ContinuationPoint) -> float:
        return cp.tangent[-1] if kind == "fold" else cp.floquet.test_functions()[kind]

    def locate(self, kind: str, a: ContinuationPoint, b: ContinuationPoint, prob: OrbitProblem,
               index: int) -> SpecialPoint | None:
        """Secant on the arclength s from ``a`` (with the tangent of ``a``) to a zero of the
        test function; a Neimark-Sacker candidate whose critical multipliers are real is a
        neutral saddle, not a torus bifurcation, and is dropped."""
        s_b = float((self.weights(a.w.size) * a.tangent) @ (b.w - a.w))
        s0, f0, s1, f1 = 0.0, self.test_value(kind, a), s_b, self.test_value(kind, b)
        best = b
        for _ in range(LOCATE_ITER):
            if f1 == f0:
                break
            s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
            if not 0.0 < s2 < s_b:
                s2 = 0.5 * s_b
            got = self.correct(prob, a.w + s2 * a.tangent, a.tangent)
            if got is None:
                break
            w, J, ev, its = got
            best = self.point(prob, w, J, ev, a.tangent, its)
            f2 = self.test_value(kind, best)
            s0, f0, s1, f1 = s1, f1, s2, f2
            if abs(s1 - s0) < 1e-10 * max(1.0, abs(s_b)):
                break
        mu = best.floquet.nontrivial
        if kind == "neimark-sacker":
            crit = mu[np.argsort(np.abs(np.abs(mu) - 1.0))[:2]]
            if np.max(np.abs(crit.imag)) < 1e-6:
                return None
        orbit = self.orbit(best, prob)
        return SpecialPoint(kind, float(best.w[-1]), float(best.w[-2]), orbit.max_X, index,
                            best.floquet.multipliers, best.w[:-1].copy(), best.tangent.copy())


def period_doubled_start(problem: OrbitProblem, p: np.ndarray, sp: SpecialPoint,
                         amplitude: float = 1e-3) -> tuple[OrbitProblem, np.ndarray, np.ndarray]:
    """Branch switching at a period doubling: the doubled problem (2 m segments, shift 2 n),
    its unknowns on the old orbit traversed twice, and the start tangent along the eigenvector
    of the multiplier -1 (the direction of the new branch)."""
    ys, T = problem.split(sp.u)
    mono = flow(problem.model, p, ys[0], T, tangent=True).jacobian
    # the old orbit's segment maps: the monodromy of the first traversal
    mu, V = np.linalg.eig(mono)
    v = np.real(V[:, int(np.argmin(np.abs(mu + 1.0)))])
    v /= np.linalg.norm(v)
    doubled = OrbitProblem(problem.model, 2 * problem.n_shift, 2 * problem.segments,
                           problem.rtol, problem.atol)
    m = problem.segments
    starts = [ys[i] for i in range(m)]
    second = [flow(problem.model, p, y, T, tangent=False).y for y in starts]
    # perturb along the flow of v: segment i of the second lap carries -(M_i v) ~ the sign flip
    pert = []
    vi = v.copy()
    for i in range(m):
        pert.append(vi.copy())
        vi = flow(problem.model, p, starts[i], T / m, tangent=True).jacobian @ vi
    t_u = np.concatenate([np.concatenate(pert), -np.concatenate(pert), [0.0]])
    u2 = doubled.pack_u(np.array(starts + second), 2 * T)
    t = np.concatenate([t_u, [0.0]])
    t /= np.linalg.norm(t)
    return doubled, u2 + amplitude * t[:-1], t


def period_doubled_branch(cont: Continuation, sp: SpecialPoint, settings: Settings | None = None
                          ) -> tuple[Continuation, np.ndarray, np.ndarray] | None:
    """The doubled branch at the period doubling ``sp`` of ``cont``'s branch, ready to run:
    (its continuation, at the corrected start's parameter, the start's unknowns, the start
    tangent), or None when the start does not converge. It detects no special point over its
    first step (``Settings.detect_after``: the branch point is a pitchfork of the doubled
    problem)."""
    p = cont.params(sp.value)
    doubled, u2, t = period_doubled_start(cont.problem, p, sp)
    bounds = (cont.lo, cont.hi)
    got = Continuation(doubled, p, cont.k, bounds, cont.settings).correct(
        doubled.with_ref(u2, p), np.concatenate([u2, [sp.value]]), t)
    if got is None:
        return None
    w = got[0]
    s = replace(settings or cont.settings, detect_after=1)
    return Continuation(doubled, cont.params(w[-1]), cont.k, bounds, s), w[:-1], t
