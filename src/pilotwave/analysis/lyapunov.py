"""A two-trajectory (finite-difference) estimate of the largest Lyapunov exponent.

The kernel computes the exponent from the variational equations (``lyapunov`` feature). This
module gives an independent check by the classic Benettin two-trajectory method: a companion
trajectory started ``d0`` away is integrated beside the reference one; every ``segment`` time
units their separation is measured, logged and renormalised back to ``d0``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import check_range
from ..model import InitialCondition, Params, get_model
from ..config import T_END, as_ic
from ..simulation import trajectory
from ..solvers.presets import resolve_settings


def lyapunov_two_trajectory(params: Params, ic: str | InitialCondition = "stationary", *,
                            model: str = "full", t_end: float = T_END, window: float = 0.5,
                            d0: float = 1e-8, segment: float = 1.0,
                            preset: str = "reference") -> float:
    """Largest Lyapunov exponent over [window * t_end, t_end] from two nearby trajectories."""
    d0 = check_range("d0", d0, gt=0.0, le=1e-3)
    segment = check_range("segment", segment, gt=0.0)
    m = get_model(model)
    settings = resolve_settings(preset)
    ic = as_ic(ic)
    t_w = window * t_end
    # the reference trajectory up to the window start, in one piece
    y = trajectory(params, ic, model=m, t_end=t_w, dt_out=None, preset=settings,
                   window=0.0).final_state if t_w > 0 else m.initial_state(params, ic)
    companion = y + d0 * np.ones_like(y) / math.sqrt(y.size)
    t = t_w
    log_sum = 0.0
    while t < t_end - 1e-12:
        h = min(segment, t_end - t)
        y = trajectory(params, ic, model=m, t_end=h, dt_out=None, preset=settings,
                       window=0.0, y0=y).final_state
        other = trajectory(params, ic, model=m, t_end=h, dt_out=None, preset=settings,
                           window=0.0, y0=companion).final_state
        d = float(np.linalg.norm(other - y))
        log_sum += math.log(d / d0)
        companion = y + (other - y) * (d0 / d)
        t += h
    return log_sum / (t_end - t_w)
