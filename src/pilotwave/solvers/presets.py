"""The step-size cap that the tolerance presets switch on (the presets and ``SolverSettings``
themselves are defined in ``config``, with every other setting).

See docs/architecture.md, "The integrator".

``paper``     mirrors MATLAB ode45's defaults (rtol 1e-3, atol 1e-6, max step t_end/10): the
              set-up of the paper's figures, round-off growth near an equilibrium included.
``default``   rtol 1e-6, atol 1e-9 and a step cap from the linearisation, so that the growth of
              round-off on an unstable equilibrium happens at the physical rate max Re(lambda).
``reference`` rtol 1e-10, atol 1e-12 and the same cap: for tests and convergence checks.

Why the cap: parked on an equilibrium the state deviation (~1e-16) sits far below atol, the
error estimate is negligible and the controller lets h grow until round-off, not accuracy,
limits it. An explicit step with |h lambda| near the edge of the stability region then
multiplies the round-off of the fast modes every step, and the particle leaves the trough at a
numerical, not physical, time. Capping h at ``CAP_FACTOR / rho`` (rho = the largest |eigenvalue|
of the Jacobian at a trough, a peak and the initial state) keeps h lambda well inside the region
where DP5 reproduces the linear dynamics.

CAP_FACTOR = 1 was measured (tests/test_solvers.py, ``test_roundoff_departure*``): started on an
unstable trough with round-off only, the effective growth rate from the round-off seed to a
deviation of 1e-4, ln(q(t*)/q0)/t*, is within 7 % of max Re(lambda) at the `default` and
`reference` presets for Re(lambda) from 0.09 to 0.93 (seven points; the residual few % is the
ulp quantisation of the seed itself). The same rtol/atol as `paper` (1e-3, 1e-6) with the cap
also give the physical departure (within 7 %), while the `paper` preset without it departs up to
38 % early in rate (e.g. t = 127 instead of 175 at (sigma, r, A, B) = (10, 10, 1.05, 9)). At the
tight tolerances of `default`/`reference` the uncapped controller happens to stay within ~9 %
too; the cap makes that independent of the tolerance. Factors 2-5 gave similar rates at the
tight tolerances, so 1 is a margin, not a sharp limit; it costs steps mainly where the
trajectory rests: over t = 2000 on moving trajectories (custom x0 = 0.3, X0 = 1 at (10, 10),
(20, 15), (4.5, 19.5) with A, B = 1, 5) it adds 0.3-3 % steps at `default` and none at
`reference`, whose accuracy-limited step is already below 1/rho.
"""

from __future__ import annotations

import math
import numpy as np

# the presets and SolverSettings live in config (one place for every setting); named here too
from ..config import DEFAULT_MAX_STEPS, PRESETS, SolverSettings, resolve_settings  # noqa: F401

# h * rho <= 1: the linear dynamics are integrated with a local error ~ (h rho)^6 / 720 per step;
# the measured departure rates are in the module docstring (tests/test_solvers.py checks them).
CAP_FACTOR = 1.0


def spectral_radius(model, params, states) -> float:
    """Largest |eigenvalue| of the model's Jacobian over the given states.

    A state or Jacobian that is not finite (e.g. a custom IC whose X0**2 overflows) is
    skipped, and an overflowing spectrum counts as inf: the cap is then 0 and the kernel
    reports a step-size underflow instead of this function raising.
    """
    rho = 0.0
    for y in states:
        if not np.all(np.isfinite(y)):
            continue
        J = model.jacobian(params, y)
        if not np.all(np.isfinite(J)):
            rho = math.inf
            continue
        with np.errstate(over="ignore", invalid="ignore"):
            r = float(np.max(np.abs(np.linalg.eigvals(J))))
        rho = max(rho, r if math.isfinite(r) else math.inf)
    return rho


def max_step_for(model, params, y0: np.ndarray, t_end: float, settings: SolverSettings) -> float:
    """The step-size cap of one trajectory under ``settings`` (see the module docstring)."""
    h = t_end / 10.0  # ode45's default MaxStep
    if settings.max_step is not None:
        h = min(h, settings.max_step)
    if settings.linear_step_cap:
        states = [np.asarray(y0, dtype=float)]
        if params.B > 0.0:
            for x in (0.0, math.pi / params.B):  # a peak and a trough
                s = np.zeros_like(states[0])
                s[0] = x
                states.append(s)
        rho = spectral_radius(model, params, states)
        if rho > 0.0:
            h = min(h, CAP_FACTOR / rho)
    return h
