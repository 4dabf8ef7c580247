"""The Python entry points of integration: one trajectory (`simulate`) or a batch (`run_batch`).

One trajectory runs in ``solvers.dopri5.integrate``; a batch runs in ``solvers.batch.integrate_batch``
(SIMD lanes for the paper's two models, else the same one-trajectory kernel in a numba
``prange`` loop; both give bitwise the same results) and returns features only (no trajectories
are kept: 40,000 x 20,000 samples would be 25 GB).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

from . import __version__
from .config import (DT_OUT, RING, T_END, WINDOW, RunConfig, as_ic, check_times, point_ic,
                     refuse_beside_config)
from .errors import ParameterError
from .model import InitialCondition, Model, Params, get_model
from .solvers import layout as L
from .solvers.batch import integrate_batch
from .solvers.dopri5 import integrate
from .budget import check_step_budget, with_budget
from .solvers.options import options
from .solvers.presets import SolverSettings, max_step_for, resolve_settings

if TYPE_CHECKING:
    import xarray as xr

# the defaults live in pilotwave.config; these names are kept for existing imports
DEFAULT_T_END = T_END
DEFAULT_DT_OUT = DT_OUT
DEFAULT_WINDOW = WINDOW
DEFAULT_RING = RING


@dataclass(frozen=True)
class Trajectory:
    """One integrated trajectory: samples plus the kernel's features."""

    model: Model
    params: Params
    ic: InitialCondition
    settings: SolverSettings
    time: np.ndarray
    samples: np.ndarray          # (n_samples, dim)
    features: np.ndarray         # layout.N_FEATURES
    maxima: np.ndarray           # (n_ring, dim + 1) rows (t, state) of the last local maxima of X
    final_state: np.ndarray
    t_end: float
    t_window: float
    h_max: float
    elapsed_s: float

    def feature(self, name: str) -> float:
        return float(self.features[L.FEATURE_NAMES.index(name)])

    def to_dataset(self) -> xr.Dataset:
        """The trajectory as an xarray Dataset: coordinate ``time``, one variable per state."""
        import xarray as xr     # here, not at import: xarray (with pandas) takes ~1 s

        data = {v: ("time", self.samples[:, i]) for i, v in enumerate(self.model.variables)}
        ds = xr.Dataset(data, coords={"time": self.time})
        ds["time"].attrs.update(long_name="dimensionless time t / (T_F Me)")
        ds["x"].attrs.update(long_name="particle position x_d (k_F x)")
        ds[self.model.variables[1]].attrs.update(long_name="particle velocity")
        ds.attrs.update(run_attrs(self.model, self.params, self.ic, self.settings,
                                  self.t_end, self.t_window))
        ds.attrs.update(
            solver_h_max=self.h_max,
            steps_accepted=int(self.feature("steps_accepted")),
            steps_rejected=int(self.feature("steps_rejected")),
            status=int(self.feature("status")),
            elapsed_s=self.elapsed_s,
        )
        return ds


def run_attrs(model: Model, params: Params | None, ic: InitialCondition, settings: SolverSettings,
              t_end: float, t_window: float) -> dict[str, object]:
    attrs: dict[str, object] = {"model": model.name, "model_description": model.description,
                                "initial_condition": ic.describe(), "t_end": t_end,
                                "t_window": t_window, "pilotwave_version": __version__}
    if params is not None:
        attrs.update(params.as_dict())
    attrs.update(settings.as_attrs())
    return attrs


def simulate(params: Params, ic: str | InitialCondition = "stationary", *,
             config: RunConfig | None = None, model: str | Model = "full",
             t_end: float = DEFAULT_T_END, dt_out: float = DEFAULT_DT_OUT, preset: str = "default",
             rtol: float | None = None, atol: float | None = None, max_step: float | None = None,
             window: float = DEFAULT_WINDOW, lyapunov: bool = False,
             ring_size: int = DEFAULT_RING) -> xr.Dataset:
    """Integrate one trajectory (paper eq. 3, or eq. 8 with ``model="lowmemory"``).

    Returns an xarray Dataset with coordinate ``time`` (0, dt_out, ... <= t_end) and one
    variable per state component (``x, X, Y, Z`` or ``x, v``); attributes hold parameters,
    initial condition, solver settings and step counts. ``config``: as for ``trajectory``.
    """
    return trajectory(params, ic, config=config, model=model, t_end=t_end, dt_out=dt_out,
                      preset=preset, rtol=rtol, atol=atol, max_step=max_step, window=window,
                      lyapunov=lyapunov, ring_size=ring_size).to_dataset()


def _from_config(config: RunConfig, ic, given: dict[str, object]):
    """(model, initial condition, settings, t_end, dt_out, window, lyapunov) of ``config``;
    refuses keywords given beside it (which of the two would win is not obvious)."""
    refuse_beside_config(config, trajectory, given)
    if isinstance(ic, str):
        if ic != "stationary":
            raise ParameterError("ic", ic, "cannot be a rule name with config= (the RunConfig "
                                 "holds the rule; pass an InitialCondition for x0/X0)")
        ic = point_ic(config, None, None)
    return (get_model(config.model), ic, config.settings, config.t_end, config.dt_out,
            config.window, config.lyapunov)


def trajectory(params: Params, ic: str | InitialCondition = "stationary", *,
               config: RunConfig | None = None,
               model: str | Model = "full", t_end: float = DEFAULT_T_END,
               dt_out: float | None = DEFAULT_DT_OUT, preset: str | SolverSettings = "default",
               rtol: float | None = None, atol: float | None = None,
               max_step: float | None = None, window: float = DEFAULT_WINDOW,
               lyapunov: bool = False, ring_size: int = DEFAULT_RING,
               y0: np.ndarray | None = None, max_steps: int | None = None) -> Trajectory:
    """Integrate one trajectory and keep samples and features (see ``simulate``).

    ``dt_out=None`` keeps no samples (features only). ``y0`` overrides the initial state.
    ``max_steps``: the step budget; a budget that cannot reach ``t_end`` is refused up front.

    ``config``: a ``RunConfig`` (what ``classify_point`` and sweeps take) instead of the
    keywords model, t_end, dt_out, preset/rtol/atol/max_step, window and lyapunov (giving one
    of them too is refused); the initial condition is then the config's rule
    (``config.point_ic``), or ``ic`` when it is an ``InitialCondition``.
    """
    if not isinstance(params, Params):
        raise ParameterError("params", params, "must be a pilotwave.model.Params")
    if config is not None:
        given = dict(model=model, t_end=t_end, dt_out=dt_out, preset=preset, rtol=rtol, atol=atol,
                     max_step=max_step, window=window, lyapunov=lyapunov)
        model, ic, settings, t_end, dt_out, window, lyapunov = _from_config(config, ic, given)
    else:
        model = get_model(model)
        settings = resolve_settings(preset, rtol, atol, max_step)
    ic = as_ic(ic)
    settings = with_budget(settings, max_steps)
    t_end, dt, t_w = check_times(t_end, dt_out, window)
    if isinstance(ring_size, bool) or not isinstance(ring_size, (int, np.integer)) or ring_size < 0:
        raise ParameterError("ring_size", ring_size, "must be an integer >= 0")
    if y0 is None:
        y = model.initial_state(params, ic).astype(np.float64)
    else:
        y = np.array(y0, dtype=np.float64)
        if y.shape != (model.dim,) or not np.all(np.isfinite(y)):
            raise ParameterError("y0", y0, f"must be {model.dim} finite numbers")
    h_max = max_step_for(model, params, y, t_end, settings)
    check_step_budget(t_end, h_max, settings)
    n_samples = int(math.floor(t_end / dt * (1.0 + 1e-12))) + 1 if dt > 0.0 else 0
    samples = np.full((n_samples, model.dim), np.nan)
    feats = np.zeros(L.N_FEATURES)
    ring = np.full((ring_size, model.dim + 1), np.nan)
    p = model.pack(params)
    opts = options(t_end, t_w, settings.rtol, settings.atol, dt, settings.max_steps,
                   with_lyapunov=lyapunov)
    # compile (or load from the cache) outside the timed region: a few steps on a copy
    integrate(model.rhs, model.jvp, y.copy(), p, h_max, opts._replace(t_end=min(t_end, 1e-3)),
              samples[:0], np.zeros(L.N_FEATURES), ring.copy())
    t0 = time.perf_counter()
    integrate(model.rhs, model.jvp, y, p, h_max, opts, samples, feats, ring)
    elapsed = time.perf_counter() - t0
    return Trajectory(model=model, params=params, ic=ic, settings=settings,
                      time=np.arange(n_samples) * dt, samples=samples, features=feats,
                      maxima=ring, final_state=y, t_end=t_end, t_window=t_w, h_max=h_max,
                      elapsed_s=elapsed)


@dataclass(frozen=True)
class BatchResult:
    """Features of a batch: ``features[j, L.*]``, ``maxima[j]`` ring buffers, final states."""

    features: np.ndarray
    maxima: np.ndarray
    final_state: np.ndarray
    elapsed_s: float


def run_batch(model: Model, P: np.ndarray, Y0: np.ndarray, H_MAX: np.ndarray, *, t_end: float,
              t_window: float, settings: SolverSettings, dt_out: float = DEFAULT_DT_OUT,
              lyapunov: bool = True, ring_size: int = DEFAULT_RING,
              exit_tol: float = 0.0, wavelengths: np.ndarray | None = None,
              kernel: str = "auto") -> BatchResult:
    """Integrate a batch of prepared trajectories in parallel (``solvers.batch.integrate_batch``).

    ``P`` (N, n_p) packed parameters, ``Y0`` (N, dim) initial states, ``H_MAX`` (N,) step caps;
    ``exit_tol`` > 0 stops settled periodic orbits early (see ``dopri5.integrate_kernel``;
    ``wavelengths`` (N,) 2 pi/B, inf for none). ``kernel``: "auto" (SIMD lanes for models with
    strided equations, ``solvers.lanes``), "lanes" or "scalar"; all give the same results.
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    Y = np.array(Y0, dtype=np.float64, order="C")
    H = np.ascontiguousarray(H_MAX, dtype=np.float64)
    N = Y.shape[0]
    feats = np.zeros((N, L.N_FEATURES))
    rings = np.full((N, ring_size, model.dim + 1), np.nan)
    t0 = time.perf_counter()
    if N:
        with numba.parallel_chunksize(1):
            integrate_batch(model.rhs, model.jvp, Y, P, H,
                            options(t_end, t_window, settings.rtol, settings.atol, dt_out,
                                    settings.max_steps, exit_tol, lyapunov),
                            feats, rings, wavelengths, kernel=kernel)
    return BatchResult(features=feats, maxima=rings, final_state=Y,
                       elapsed_s=time.perf_counter() - t0)
