"""Two-parameter curves: a fold (or period doubling) of cycles followed in a second parameter
(docs/continuation.md, "Two-parameter curves").

The curve is traced point by point: at each value of the second parameter, an orbit of the
previous value's branch a few steps before its special point is corrected by Newton and continued
in the first parameter until the special point is detected and located again (``Continuation.run(stop_on=...)``). Each
located point is an exact fold (PD) point of the one-parameter problem; the curve is as fine as
the list of second-parameter values.
"""

from __future__ import annotations

import math
from typing import Callable, Iterable

import numpy as np

from ..model import Model, Params
from .continuation import Continuation, Settings
from .shooting import OrbitProblem, newton, param_index
from .store import BranchWriter

BACK_STEPS = 4   # the next value starts this many branch points before the special point


def special_curve(model: Model, params: Params, kind: str, vary: str, vary2: str,
                  values2: Iterable[float], starts: list[tuple[np.ndarray, float]], toward: float,
                  n_shift: int, segments: int, bounds: tuple[float, float],
                  writer: BranchWriter | None = None, settings: Settings | None = None,
                  echo: Callable[[str], None] = lambda s: None) -> tuple[list[tuple[float, float]], str]:
    """Follow the ``kind`` point in (vary, vary2). ``starts`` are orbits (u, vary) on the branch
    before the point, nearest first, and ``toward`` (+-1) the direction of vary that leads to it;
    they stay as fall-backs when the point moves past the newer starts.
    Returns the (vary, vary2) points and the reason the curve stopped."""
    k, k2 = param_index(vary), param_index(vary2)
    problem = OrbitProblem(model, n_shift, segments)
    settings = settings or Settings(ds=0.02, ds_max=0.3, max_points=120)
    curve: list[tuple[float, float]] = []
    p = model.pack(params)
    fallback = list(starts)
    prev_value = starts[0][1] + toward * 1e-3
    for v2 in values2:
        res = None
        for u_try, lam_try in starts:          # nearest the point first, then further back
            q = p.copy()
            q[k] = lam_try
            q[k2] = v2
            res = newton(problem.with_ref(u_try, q), u_try, q)
            if res.converged:
                break
        if res is None or not res.converged:
            return curve, f"orbit before the {kind} lost at {vary2} = {v2:.6g} ({res.status})"
        toward = math.copysign(1.0, prev_value - q[k]) if prev_value != q[k] else toward
        cont = Continuation(problem, q, k, bounds, settings)
        points, specials, reason = cont.run(res.u, toward, stop_on=(kind,))
        hits = [sp for sp in specials if sp.kind == kind]
        if not hits:
            return curve, f"no {kind} found at {vary2} = {v2:.6g} ({reason})"
        sp = hits[0]
        curve.append((sp.value, float(v2)))
        if writer is not None:
            writer.append(sp.multipliers, param=sp.value, param2=float(v2), period=sp.period,
                          max_X=sp.max_X, stable=math.nan, residual=0.0, iterations=0.0)
        echo(f"  {kind} curve: {vary} = {sp.value:.8g} at {vary2} = {v2:.6g}")
        starts = [(points[i].w[:-1], float(points[i].w[-1]))
                  for i in sorted({max(0, sp.index - BACK_STEPS), max(0, sp.index - 3 * BACK_STEPS), 0},
                                  reverse=True)] + fallback
        prev_value = sp.value
        p = q
    return curve, "all values done"
