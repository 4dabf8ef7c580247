"""`find_periodic`: a periodic orbit of the full (eq. 3) or low-memory (eqs. 7-8) model from a
guess, with its period, shift, mean velocity and Floquet multipliers (docs/continuation.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.periodicity import period_test, wavelength_of
from ..config import T_END, return_tolerance
from ..errors import ParameterError
from ..model import InitialCondition, Model, Params
from ..simulation import trajectory
from .floquet import Floquet, floquet
from .flow import flow
from .shooting import NewtonResult, OrbitProblem, newton, params_of, reduced, resolve_model

N_SAMPLES = 2001
COLLAPSE_AMPLITUDE = 1e-7   # an 'orbit' whose velocity varies less than this is a rest point


@dataclass(frozen=True)
class OrbitGuess:
    """A start point near the orbit, a period and the x shift per period in wavelengths."""

    y0: np.ndarray
    period: float
    n_shift: int = 0
    source: str = "given"


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit (or the last Newton iterate when ``status`` is not "converged")."""

    model: str
    params: Params
    status: str
    residual: float
    iterations: int
    period: float
    n_shift: int
    y0: np.ndarray
    u: np.ndarray                 # shooting unknowns (segment start points, T)
    segments: int
    time: np.ndarray              # dense samples on [0, T]
    samples: np.ndarray
    floquet: Floquet | None

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def shift(self) -> float:
        return 2.0 * math.pi * self.n_shift / self.params.B if self.n_shift else 0.0

    @property
    def mean_velocity(self) -> float:
        """2 pi n / (B T): the drift of a runaway orbit (0 for a back-and-forth orbit)."""
        return self.shift / self.period

    @property
    def multipliers(self) -> np.ndarray:
        return self.floquet.multipliers if self.floquet else np.full(len(self.y0), np.nan)

    @property
    def stable(self) -> bool:
        return bool(self.converged and self.floquet is not None and self.floquet.stable)

    @property
    def max_X(self) -> float:
        return float(np.max(self.samples[:, 1]))

    @property
    def min_X(self) -> float:
        return float(np.min(self.samples[:, 1]))

    def summary(self) -> dict[str, object]:
        fl = self.floquet
        return {"model": self.model, **self.params.as_dict(), "status": self.status,
                "residual": self.residual, "iterations": self.iterations,
                "period": self.period, "n_shift": self.n_shift,
                "mean_velocity": self.mean_velocity, "max_X": self.max_X,
                "y0": [float(v) for v in self.y0],
                "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
                "trivial_multiplier_error": fl.trivial_error if fl else math.nan,
                "trivial_multiplier_ok": bool(fl and fl.trivial_ok), "stable": self.stable}


def seed_from_trajectory(params: Params, ic: str | InitialCondition = "stationary", *,
                         model: str | Model = "full", t_end: float = T_END) -> OrbitGuess:
    """A guess from a simulated trajectory: its last local maximum of X (a point on the
    section X' = 0), the period and the shift in wavelengths from the period test of the
    classification features (analysis.periodicity)."""
    model = resolve_model(model)
    tr = trajectory(params, ic, model=model, t_end=t_end, dt_out=None, preset="default")
    n_max = int(tr.feature("n_maxima"))
    wl = float(wavelength_of(params.B))
    p, T, shift, dist = period_test(tr.maxima, n_max, wl, return_tolerance(tr.settings.rtol))
    if p == 0:
        raise ParameterError("guess", f"trajectory from {as_name(ic)}", "is not periodic by "
                             f"t = {t_end:g} (period test distance {dist:.2g}): give an "
                             "OrbitGuess or another initial condition")
    K = tr.maxima.shape[0]
    last = tr.maxima[(n_max - 1) % K]
    n = int(round(shift / wl)) if math.isfinite(wl) else 0
    y0 = reduced(last[1:], params.B)   # invariant under x -> x + 2 pi/B: keep x small
    return OrbitGuess(y0=y0, period=float(T), n_shift=n,
                      source=f"trajectory from {as_name(ic)}, t_end {t_end:g}")


def as_name(ic: str | InitialCondition) -> str:
    return ic if isinstance(ic, str) else ic.describe()


def initial_unknowns(problem: OrbitProblem, p: np.ndarray, y0: np.ndarray, T: float) -> np.ndarray:
    """Segment start points by integrating the guess (multiple shooting's starting values)."""
    m = problem.segments
    ys = [np.asarray(y0, float)]
    for _ in range(m - 1):
        ys.append(flow(problem.model, p, ys[-1], T / m, tangent=False).y)
    return problem.pack_u(np.array(ys), T)


def find_periodic(params: Params, guess: OrbitGuess | str | InitialCondition = "stationary", *,
                  model: str | Model = "full", segments: int = 1,
                  t_end: float = T_END) -> PeriodicOrbit:
    """Solve for a periodic orbit near ``guess`` by (multiple) shooting with Newton.

    ``guess`` is an ``OrbitGuess`` or an initial condition (``"stationary"``, ``"walker"`` or an
    ``InitialCondition``) whose simulated trajectory is the seed. The result carries ``status``
    and ``residual``: a guess that does not converge is reported, not raised."""
    m = resolve_model(model)
    if not isinstance(params, Params):
        raise ParameterError("params", params, "must be a pilotwave.model.Params")
    if isinstance(segments, bool) or not isinstance(segments, int) or segments < 1:
        raise ParameterError("segments", segments, "must be an integer >= 1")
    if not isinstance(guess, OrbitGuess):
        guess = seed_from_trajectory(params, guess, model=m, t_end=t_end)
    if not (guess.period > 0 and math.isfinite(guess.period)):
        raise ParameterError("period", guess.period, "must be a finite number > 0")
    p = m.pack(params)
    problem = OrbitProblem(m, guess.n_shift, segments)
    u0 = initial_unknowns(problem, p, guess.y0, guess.period)
    return orbit_from(problem, p, newton(problem.with_ref(u0, p), u0, p))


def orbit_from(problem: OrbitProblem, p: np.ndarray, res: NewtonResult) -> PeriodicOrbit:
    """The ``PeriodicOrbit`` of a Newton result: dense samples and multipliers."""
    m = problem.model
    ys, T = problem.split(res.u)
    y0 = ys[0].copy()
    T_s = T if T > 0 and math.isfinite(T) else 0.0
    fl_ = flow(m, p, y0, T_s, tangent=False, n_samples=N_SAMPLES)
    fl = None
    if res.evaluation is not None and res.evaluation.monodromy is not None \
            and np.all(np.isfinite(res.evaluation.monodromy)):
        f = np.empty(m.dim)
        m.rhs(y0, p, f)
        fl = floquet(res.evaluation.monodromy, f)

    status = res.status
    if status == "converged" and np.ptp(fl_.samples[:, 1]) < COLLAPSE_AMPLITUDE:
        status = "collapsed onto an equilibrium"   # a rest point solves G = 0 for any T
    return PeriodicOrbit(model=m.name, params=params_of(p), status=status,
                         residual=res.residual, iterations=res.iterations, period=T,
                         n_shift=problem.n_shift, y0=y0, u=res.u.copy(),
                         segments=problem.segments, time=np.linspace(0.0, T_s, N_SAMPLES),
                         samples=fl_.samples, floquet=fl)
