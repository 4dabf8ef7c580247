"""The attractor-following (hysteresis) transect: the brute-force bifurcation diagram that shows
a fold of cycles (docs/continuation.md, "Folds on a following transect").

A map started from one initial condition at every point (the paper's) shows where that
condition's trajectory ends; where two attractors coexist its class boundary is a basin
boundary. Stepping the parameter in one direction and starting each point from the previous
point's final state instead keeps the trajectory on the attractor it is on until that attractor
disappears (a fold) or loses stability, so the class changes there.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..analysis import RunConfig, evaluate_points
from ..errors import ParameterError
from ..model import Params
from .shooting import param_index, reduced

# a following start is already on (or near) the attractor: a shorter run than the paper's
# t_end = 2000 classifies it, the early exit ends it once it repeats
FOLLOWING_CONFIG = RunConfig(t_end=500.0, lyapunov=False, early_exit=True)
OUTPUTS = ("behavior", "flags", "period", "wavelengths_per_period", "maxima_per_period",
           "maxima_X", "final_state")


def following_transect(params: Params, vary: str, values: Sequence[float], y0: np.ndarray,
                       config: RunConfig = FOLLOWING_CONFIG) -> dict[str, np.ndarray]:
    """Classify the points ``vary`` = ``values`` (in the given order, fixed values from
    ``params``), the first started from the state ``y0``, each next one from the final state
    of the one before. Returns ``value`` and, per value, the outputs of ``evaluate_points``
    named in ``OUTPUTS`` (class, period, shift in wavelengths per period, ...)."""
    param_index(vary)
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ParameterError("values", values, "must be a non-empty 1-D list of finite numbers")
    state = np.array(y0, dtype=float)
    rows = []
    for v in values:
        point = {k: np.array([x]) for k, x in params.as_dict().items()}
        point[vary] = np.array([v])
        out = evaluate_points(point, config, states=state[None, :])
        rows.append({k: out[k][0] for k in OUTPUTS})
        state = reduced(out["final_state"][0], float(point["B"][0]))
    result = {k: np.array([row[k] for row in rows]) for k in OUTPUTS}
    result["value"] = values
    return result


__all__ = ["FOLLOWING_CONFIG", "following_transect"]
