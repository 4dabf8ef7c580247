"""The step budget of a trajectory: set it (``--max-steps``) and refuse up front a run whose
step cap cannot reach ``t_end`` within it (issue 14, item 5; docs/sweeps.md)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .errors import ParameterError

MAX_STEP_BUDGET = 10**12   # ~ a day of one core at ~100 ns per step


def with_budget(settings, max_steps: int | None):
    """``settings`` (a ``SolverSettings``) with the step budget ``max_steps`` (None: keep it)."""
    if max_steps is None:
        return settings
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) \
            or not 1 <= max_steps <= MAX_STEP_BUDGET:
        raise ParameterError("max_steps", max_steps, f"must be an integer from 1 to "
                             f"{MAX_STEP_BUDGET:.0e}")
    return replace(settings, max_steps=int(max_steps))


def check_step_budget(t_end: float, h_max: float, settings) -> None:
    """Refuse a run whose step cap cannot reach ``t_end`` within the step budget: every step is
    at most ``h_max``, so at least ``t_end / h_max`` steps are needed. (A cap of 0, from a
    Jacobian that is not finite, is left to the kernel: that start fails as non-finite.)"""
    if not h_max > 0.0 or not math.isfinite(h_max):
        return
    need = t_end / h_max
    if need > MAX_STEP_BUDGET:
        raise ParameterError("t_end", t_end, f"cannot be reached: steps are at most {h_max:.3g} "
                             f"here (the solver's step cap at these parameters), so at least "
                             f"{need:.3g} steps are needed, more than any step budget "
                             f"(--max-steps <= {MAX_STEP_BUDGET:.0e}); use a shorter --t-end "
                             "or other parameters")
    if need > settings.max_steps:
        raise ParameterError("max_steps", None, f"{settings.max_steps} (the step budget) cannot "
                             f"reach t_end = {t_end:g}: steps are at most {h_max:.3g}, so at least "
                             f"{need:.3g} are needed; raise --max-steps (or --max-step), or "
                             "shorten --t-end")
