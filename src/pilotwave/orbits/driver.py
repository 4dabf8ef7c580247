"""`continue_branches`: the equilibrium, the Hopf branch, the branch through a simulated orbit
and the period-doubled branches of one transect, written to a branch store as they grow
(docs/continuation.md; the CLI's `pilotwave continue`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import ParameterError
from ..model import Model, Params
from ..stability import eigenvalues
from .continuation import BranchSink, Continuation, ContinuationPoint, Settings, SpecialPoint, \
    period_doubled_branch
from .hopf import hopf_orbit_guess, hopf_point
from .orbit import PeriodicOrbit, find_periodic, seed_from_trajectory
from .shooting import OrbitProblem, param_index, resolve_model
from .store import BranchStore, BranchWriter
from .twoparam import special_curve
from .twoparam import BACK_STEPS

EQUILIBRIUM_POINTS = 201
MAX_SEGMENTS = 8


def parse_vary(text: str) -> tuple[str, float, float]:
    """``r=5:40`` -> ("r", 5.0, 40.0)."""
    try:
        name, rng = text.split("=")
        lo, hi = (float(v) for v in rng.split(":"))
    except ValueError:
        raise ParameterError("vary", text, "must look like NAME=LO:HI, e.g. r=5:40") from None
    param_index(name.strip())
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError("vary", text, "needs finite LO < HI")
    return name.strip(), lo, hi


def auto_segments(T: float) -> int:
    """Shooting segments for period T: about one per 4 time units, 1 to MAX_SEGMENTS."""
    return int(min(MAX_SEGMENTS, max(1, math.ceil(T / 4.0))))


@dataclass
class Report:
    """What `continue_branches` did, branch by branch (also stored in the branch store)."""

    lines: list[str] = field(default_factory=list)
    seed_orbit: PeriodicOrbit | None = None

    def say(self, line: str, echo: Callable[[str], None]) -> None:
        self.lines.append(line)
        echo(line)


def _write_orbit(writer: BranchWriter, vary: str, orbit: PeriodicOrbit, cp: ContinuationPoint,
                 param2: float = math.nan) -> None:
    writer.append(orbit.multipliers, param=getattr(orbit.params, vary), param2=param2,
                  period=orbit.period, max_X=orbit.max_X, min_X=orbit.min_X,
                  mean_velocity=orbit.mean_velocity, residual=cp.residual,
                  iterations=cp.iterations, stable=float(orbit.stable))


def equilibrium_branch(store: BranchStore, params: Params, vary: str, lo: float, hi: float,
                       model: Model) -> None:
    """The trough x = pi/B on a grid of the transect, stability from eq. 4 / eq. A1."""
    w = store.new_branch("equilibrium", "trough x = pi/B (closed-form eigenvalues, eqs. 4, A1)")
    for v in np.linspace(lo, hi, EQUILIBRIUM_POINTS):
        d = params.as_dict()
        d[vary] = float(v)
        ev = eigenvalues(Params(**d), k=1, model=model.name)
        w.append(ev, param=float(v), period=math.nan, max_X=0.0, min_X=0.0, mean_velocity=0.0,
                 residual=0.0, iterations=0.0, stable=float(np.all(ev.real < 0)))
    w.finish("grid complete")


def run_branch(store: BranchStore, cont: Continuation, u0: np.ndarray, vary: str, origin: str,
               direction: float, echo, report: Report, t0: np.ndarray | None = None,
               ) -> tuple[list[ContinuationPoint], list[SpecialPoint], str]:
    writer = store.new_branch("periodic", origin, cont.problem.n_shift,
                              segments=cont.problem.segments, direction=direction)
    count = [0]

    def on_point(orbit: PeriodicOrbit, cp: ContinuationPoint) -> None:
        _write_orbit(writer, vary, orbit, cp)
        count[0] += 1
        if count[0] % 10 == 0:
            echo(f"  branch {writer.index}: {count[0]} points, {vary} = {cp.w[-1]:.6g}, "
                 f"T = {cp.w[-2]:.6g}")

    def on_special(sp: SpecialPoint) -> None:
        store.special(sp.kind, writer.index, sp.value, sp.period, sp.max_X)
        echo(f"  branch {writer.index}: {sp.kind} at {vary} = {sp.value:.8g} (T = {sp.period:.6g})")

    reason = "interrupted"
    points: list[ContinuationPoint] = []
    specials: list[SpecialPoint] = []
    try:
        points, specials, reason = cont.run(u0, direction, BranchSink(on_point, on_special), t0=t0)
    finally:
        writer.finish(reason)
    report.say(f"branch {writer.index} ({origin}): {count[0]} points, stopped: {reason}", echo)
    return points, specials, reason


def trace_curves(store: BranchStore, cont: Continuation, points: list[ContinuationPoint],
                 specials: list[SpecialPoint], vary: str, curve: tuple[str, float, float, int],
                 params: Params, echo, report: Report) -> None:
    """Follow each fold and period doubling of a branch in the second parameter ``curve``
    (name, lo, hi, number of values), both ways from the base value."""
    name2, lo2, hi2, n2 = curve
    base = getattr(params, name2)
    grid = np.linspace(lo2, hi2, n2)
    for sp in specials:
        if sp.kind not in ("fold", "period-doubling") or sp.index + 1 >= len(points):
            continue

        before = points[max(0, sp.index - BACK_STEPS)]
        toward = math.copysign(1.0, sp.value - before.w[-1])
        width = cont.hi - cont.lo
        writer = store.new_branch(f"{'fold' if sp.kind == 'fold' else 'pd'}-curve",
                                  f"{sp.kind} at {vary} = {sp.value:.6g}", cont.problem.n_shift,
                                  vary=vary, vary2=name2)
        writer.append(sp.multipliers, param=sp.value, param2=base, period=sp.period,
                      max_X=sp.max_X, stable=math.nan, residual=0.0, iterations=0.0)
        reasons = []
        for values in (grid[grid > base], grid[grid < base][::-1]):
            if values.size:
                _, why = special_curve(cont.problem.model, params, sp.kind, vary, name2, values,
                                       [(before.w[:-1], float(before.w[-1])),
                                        (points[0].w[:-1], float(points[0].w[-1]))], toward,
                                       cont.problem.n_shift, cont.problem.segments,
                                       (cont.lo - width, cont.hi + width), writer, echo=echo)
                reasons.append(why)
        writer.finish("; ".join(reasons) or "no values")
        report.say(f"branch {writer.index}: {sp.kind} curve in ({vary}, {name2}): "
                   f"{'; '.join(reasons)}", echo)


def continue_branches(params: Params, vary: str, lo: float, hi: float, *, out: str,
                      model: str | Model = "full", ic: str | None = "stationary",
                      settings: Settings = Settings(), segments: int | None = None,
                      hopf: bool = True, switch_pd: bool = True,
                      curve: tuple[str, float, float, int] | None = None,
                      echo: Callable[[str], None] = lambda s: None) -> Report:
    """Compute and store every branch of the transect ``vary`` in [lo, hi] through ``params``."""
    m = resolve_model(model)
    k = param_index(vary)
    store = BranchStore(out, {"model": m.name, **params.as_dict(), "vary": vary,
                              "range": [lo, hi], "initial_condition": ic or "none"}, m.dim)
    report = Report()
    equilibrium_branch(store, params, vary, lo, hi, m)
    report.say("branch 0: trough equilibrium on the transect (closed-form stability)", echo)
    pending: list[tuple[Continuation, np.ndarray, str, float, np.ndarray | None]] = []
    if hopf:
        hp = hopf_point(params, vary, m)
        if hp is not None and lo <= getattr(hp.params, vary) <= hi:
            store.special("hopf", 0, getattr(hp.params, vary), hp.period, 0.0, hp.l1)
            report.say(f"Hopf at {vary} = {getattr(hp.params, vary):.8g}: omega = {hp.omega:.8g}, "
                       f"l1 = {hp.l1:.4g} ({hp.kind})", echo)
            prm, guess, delta = hopf_orbit_guess(hp, m)
            orbit = find_periodic(prm, guess, model=m, segments=segments or 1)
            if orbit.converged:
                prob = OrbitProblem(m, 0, orbit.segments)
                pending.append((Continuation(prob, m.pack(prm), k, (lo, hi), settings), orbit.u,
                                "Hopf point", math.copysign(1.0, delta), None))
            else:
                report.say(f"small orbit near the Hopf point: {orbit.status} "
                           f"(residual {orbit.residual:.2g})", echo)
    if ic:
        try:
            guess = seed_from_trajectory(params, ic, model=m)
        except ParameterError as exc:
            report.say(f"no orbit from the trajectory ({ic}): {exc}", echo)
            guess = None
        if guess is not None:
            orbit = find_periodic(params, guess, model=m,
                                  segments=segments or auto_segments(guess.period))
            report.seed_orbit = orbit
            report.say(f"orbit from the trajectory ({ic}): {orbit.status}, residual "
                       f"{orbit.residual:.2g}, T = {orbit.period:.10g}, n = {orbit.n_shift}, "
                       f"{'stable' if orbit.stable else 'unstable'}", echo)
            if orbit.converged:
                prob = OrbitProblem(m, orbit.n_shift, orbit.segments)
                for d in (1.0, -1.0):
                    pending.append((Continuation(prob, m.pack(params), k, (lo, hi), settings),
                                    orbit.u, f"trajectory from {ic}", d, None))
    while pending:
        cont, u0, origin, direction, t0 = pending.pop(0)
        points, specials, _ = run_branch(store, cont, u0, vary, origin, direction, echo, report,
                                         t0)
        if curve is not None:
            trace_curves(store, cont, points, specials, vary, curve, cont.params_of_base(params),
                         echo, report)
        for sp in specials:
            if sp.kind != "period-doubling" or not switch_pd or "period doubling" in origin:
                continue
            switched = period_doubled_branch(cont, sp)
            if switched is None:
                report.say(f"branch switching at the period doubling {vary} = {sp.value:.6g} "
                           "did not converge", echo)
                continue
            c2, u2, t = switched
            pending.append((c2, u2, f"period doubling at {vary} = {sp.value:.6g}", 1.0, t))
    return report
