"""A batch of parameter points, validated: packed parameters, initial states and step caps.

The one place where a point (A, B, sigma, r, x0, X0 and, for a disordered model, seed and
strength) is checked against the model and the run's configuration, before any integration:
the evaluator (``analysis.evaluate``) runs what ``prepare`` returns, and the sweep
specification (``sweep.spec``) validates its grid's corners through it. Layer
(docs/architecture.md): above ``config``, ``model`` and ``solvers.presets``, below ``analysis``
and ``sweep``.
"""

from __future__ import annotations

import numpy as np

from .config import RunConfig, point_ic
from .errors import ParameterError, as_float_array, check_finite
from .model import Model, Params, get_model
from .model.disorder import DisorderedModel, check_seed, check_strength, disordered
from .solvers.presets import max_step_for

SWEEPABLE = ("A", "B", "sigma", "r", "x0", "X0", "seed", "strength")
# quantities of a disordered model's realisation, swept only with a ``+disorder[...]`` model:
# they override the strength p[offset] and the seed p[offset + 1] of the packed vector (one
# compiled rhs serves every realisation), so the model's own strength/seed are defaults.
DISORDER_SWEEPABLE = ("seed", "strength")


def prepare(points: dict[str, np.ndarray], config: RunConfig, states: np.ndarray | None = None):
    """Validated packed parameters, initial states and step caps of N points. ``states``
    (N, dim), when given, are the initial states instead of the config's rule (a transect
    that follows an attractor starts each point where the previous one ended)."""
    model = get_model(config.model)
    unknown = set(points) - set(SWEEPABLE)
    if unknown:
        raise ParameterError("point", sorted(unknown)[0], f"must be one of {', '.join(SWEEPABLE)}")
    for name in ("sigma", "r", "A", "B"):
        if name not in points:
            raise ParameterError(name, None, "is required")
    arrays = {k: numeric_1d(k, v) for k, v in points.items()}
    try:
        N = int(np.broadcast_shapes(*(a.shape for a in arrays.values()))[0])
    except (TypeError, ValueError):
        raise ParameterError("points", {k: np.shape(v) for k, v in points.items()},
                             "must be numbers or 1-D arrays of one common length") from None
    cols = {k: np.broadcast_to(a, (N,)) for k, a in arrays.items()}
    swept_disorder = [k for k in DISORDER_SWEEPABLE if k in cols]
    if swept_disorder:
        if not isinstance(model, DisorderedModel):
            k = swept_disorder[0]
            raise ParameterError(k, float(cols[k][0]) if N else None,
                                 "needs a disordered model (--disorder phase:S)")
    if states is not None:
        states = as_float_array("states", states)
        if states.shape != (N, model.dim) or not np.all(np.isfinite(states)):
            raise ParameterError("states", f"array of shape {states.shape}",
                                 f"must be {N} x {model.dim} finite numbers")
    realisations: dict[tuple[float, int], Model] = {}
    P, Y0, H = [], [], []
    for j in range(N):
        params = Params(cols["sigma"][j], cols["r"][j], cols["A"][j], cols["B"][j])
        ic = point_ic(config, cols["x0"][j] if "x0" in cols else None,
                      cols["X0"][j] if "X0" in cols else None)
        y0 = model.initial_state(params, ic) if states is None else states[j].copy()
        p = model.pack(params)
        point_model = model
        if swept_disorder:
            point_model, p = _realisation(model, p, cols, j, realisations)
        P.append(p)
        Y0.append(y0)
        H.append(max_step_for(point_model, params, y0, config.t_end, config.settings))
    return model, np.array(P), np.array(Y0), np.array(H), cols


def numeric_1d(name: str, v: object) -> np.ndarray:
    """``v`` as a 1-D float array (a number or a 1-D array of numbers, by name otherwise)."""
    a = as_float_array(name, v)
    if a.ndim > 1:
        raise ParameterError(name, f"array of shape {a.shape}", "must be a number or a 1-D array")
    return np.atleast_1d(a)


def _realisation(model, p: np.ndarray, cols: dict[str, np.ndarray], j: int,
                 cache: dict[tuple[float, int], Model]) -> tuple[Model, np.ndarray]:
    """Point j's swept strength/seed written into its packed vector p, and the model of that
    realisation (for the step cap, whose Jacobian depends on the potential)."""
    S = check_strength(float(cols["strength"][j])) if "strength" in cols else model.strength
    n = check_seed(check_finite("seed", cols["seed"][j])) if "seed" in cols else model.seed
    off = int(p[-1])      # DisorderedModel.offset, without packing again
    p[off] = S
    p[off + 1] = float(n)
    key = (S, n)
    if key not in cache:
        cache[key] = disordered(model.base, model.kind, S, n, model.wells)
    return cache[key], p
