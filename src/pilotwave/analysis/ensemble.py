"""Disorder ensembles: localisation statistics over realisations (docs/disorder.md).

``ensemble`` integrates one trajectory per (strength, seed) through ``simulation.trajectory``;
``ensemble_summary`` reduces a sweep over ``seed`` (``pilotwave ensemble STORE``). Both live
here, above the models and the simulation entry points, so ``pilotwave.model`` imports
nothing that integrates.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Sequence

import numpy as np
import xarray as xr

from ..config import T_END, check_times
from ..errors import ParameterError
from ..model.base import Model
from ..model.disorder import check_seed, check_strength
from ..model.params import InitialCondition, Params
from ..simulation import trajectory
from ..solvers.layout import checkpoint_times


def msd_exponent(t: np.ndarray, msd: np.ndarray, t_min: float, t_max: float) -> float:
    """Least-squares slope of log MSD against log t on [t_min, t_max] (NaN if undefined)."""
    sel = (t >= t_min) & (t <= t_max) & (msd > 0) & np.isfinite(msd)
    if sel.sum() < 3:
        return math.nan
    lt, lm = np.log(t[sel]), np.log(msd[sel])
    return float(np.polyfit(lt, lm, 1)[0])


def ensemble(model_factory: Callable[[float, int], Model], seeds: Sequence[int],
             strengths: Sequence[float], params: Params,
             ic: str | InitialCondition = "stationary", *, t_end: float = T_END,
             dt_out: float = 1.0, preset: str = "default", bound_wells: float = 4.0,
             bound_faraday: float = 4.0,
             fit_from: float = 0.05, lag_max: float = 0.1, progress: bool = False):
    """Localisation statistics over disorder realisations, per strength.

    ``model_factory(strength, seed)`` returns the model of one realisation (e.g.
    ``lambda S, n: disordered(FULL, "phase", S, n)``). For every (strength, seed) one
    trajectory is integrated by ``pilotwave.simulation.trajectory`` (samples every ``dt_out``).

    Returns an xarray Dataset with, per strength:
      ``bounded_fraction``  fraction of trajectories whose x range over the second half of the
                            run is below L_b = max(bound_wells 2 pi/B, bound_faraday 2 pi): a few
                            potential wells, or a few of the particle's own wavelengths 2 pi (the
                            size of a back-and-forth orbit, paper Sec. IV), whichever is larger.
                            Trapped states (at rest, back and forth) stay inside; runaway and
                            diffusive walkers leave;
      ``alpha``             exponent of the ensemble MSD(t) = <(x(t) - x(0))^2> ~ t^alpha,
                            fitted on t in [fit_from t_end, t_end] (2 ballistic, 1 diffusive,
                            0 localised);
      ``alpha_median``      median over realisations of the exponent of each trajectory's
                            time-averaged MSD over the second half (lags dt_out..lag_max t_end);
      ``speed``             mean over realisations of |<X>| (sample mean over the run);
    and per (strength, seed): ``bounded``, ``x_range``, ``mean_velocity``, ``alpha_traj``;
    and ``msd`` (strength, time).
    """
    seeds, strengths, t_end, dt_out = _checked(seeds, strengths, params, t_end, dt_out)
    wl = 2.0 * math.pi / params.B
    L_b = max(bound_wells * wl, bound_faraday * 2.0 * math.pi)
    nS, nN = len(strengths), len(seeds)
    n_t = int(math.floor(t_end / dt_out * (1 + 1e-12))) + 1
    tgrid = np.arange(n_t) * dt_out
    disp2 = np.full((nS, nN, n_t), np.nan)
    bounded = np.zeros((nS, nN), dtype=bool)
    xr_range = np.full((nS, nN), np.nan)
    speed = np.full((nS, nN), np.nan)
    alpha_t = np.full((nS, nN), np.nan)
    t0 = time.perf_counter()
    half = n_t // 2
    n_lag = max(2, int(lag_max * t_end / dt_out))
    lags = np.unique(np.round(np.geomspace(1, n_lag, 24)).astype(int))
    for i, S in enumerate(strengths):
        for j, n in enumerate(seeds):
            tr = trajectory(params, ic, model=model_factory(S, n), t_end=t_end, dt_out=dt_out,
                            preset=preset)
            x = tr.samples[:, 0]
            disp2[i, j] = (x - x[0]) ** 2
            xr_range[i, j], alpha_t[i, j] = _second_half(x[half:], lags, dt_out)
            bounded[i, j] = xr_range[i, j] < L_b and tr.feature("status") == 0
            speed[i, j] = abs(tr.feature("sample_mean_velocity_run"))
        if progress:
            print(f"strength {S:g}: {bounded[i].mean():.2f} bounded "
                  f"({time.perf_counter() - t0:.1f} s)", flush=True)
    msd = disp2.mean(axis=1)
    alpha = np.array([msd_exponent(tgrid, msd[i], fit_from * t_end, t_end) for i in range(nS)])
    ds = xr.Dataset(
        {
            "bounded_fraction": ("strength", bounded.mean(axis=1)),
            "alpha": ("strength", alpha),
            "alpha_median": ("strength", np.nanmedian(alpha_t, axis=1)),
            "speed": ("strength", np.nanmean(speed, axis=1)),
            "bounded": (("strength", "seed"), bounded),
            "x_range": (("strength", "seed"), xr_range),
            "mean_velocity": (("strength", "seed"), speed),
            "alpha_traj": (("strength", "seed"), alpha_t),
            "msd": (("strength", "time"), msd),
        },
        coords={"strength": np.array(strengths), "seed": np.array(seeds), "time": tgrid},
        attrs={"bound_wells": bound_wells, "bound_faraday": bound_faraday, "bound_length": L_b,
               "wavelength": wl, "t_end": t_end,
               "fit_from": fit_from, **params.as_dict(),
               "initial_condition": ic if isinstance(ic, str) else ic.describe(),
               "elapsed_s": time.perf_counter() - t0},
    )
    return ds


def _checked(seeds, strengths, params: Params, t_end: float, dt_out: float):
    """``ensemble``'s inputs, validated: (seeds, strengths, t_end, dt_out)."""
    seeds = [check_seed(s) for s in seeds]
    strengths = [check_strength(s) for s in strengths]
    t_end, dt_out, _ = check_times(t_end, dt_out, 0.5)
    if t_end < 20.0 * dt_out:
        raise ParameterError("t_end", t_end, f"must span at least 20 samples dt_out = {dt_out:g} "
                             "(the MSD fit needs them)")
    if not seeds or not strengths:
        raise ParameterError("seeds/strengths", (seeds, strengths), "must not be empty")
    if not params.B > 0.0:
        raise ParameterError("B", params.B, "must be > 0 for the wells of a disordered lattice")
    return seeds, strengths, t_end, dt_out


def _second_half(xh: np.ndarray, lags: np.ndarray, dt_out: float) -> tuple[float, float]:
    """The x range of one trajectory's second half and the exponent of its time-averaged MSD
    over the lags (0 for a trajectory that does not move)."""
    tamsd = np.array([np.mean((xh[L:] - xh[:-L]) ** 2) for L in lags if L < xh.size])
    alpha = msd_exponent(lags[:tamsd.size] * dt_out, tamsd + 1e-300, 0.0, np.inf) \
        if np.any(tamsd > 1e-20) else 0.0
    return float(np.max(xh) - np.min(xh)), alpha


def ensemble_summary(ds, over: str = "seed", *, bound_wells: float = 4.0,
                     bound_faraday: float = 4.0, fit_from: float = 0.05):
    """Localisation statistics of a sweep over disorder realisations (``--vary seed=...``).

    ``ds``: a sweep Dataset (``run_sweep`` / ``open_store``) with an ``over`` dimension. A point
    is bounded (localised) when its run ended normally (``status`` 0) and its ``x_range`` on
    the sweep's window is below L_b = max(bound_wells 2 pi/B, bound_faraday 2 pi) (as in
    ``ensemble``, which uses the second half of the run instead of the window); B comes from the
    coordinate if B is swept, else from the ``B`` attribute. Points not computed yet (NaN
    ``x_range``) are left out of the counts.

    Returns an xarray Dataset over the remaining coordinates with ``bounded_fraction`` (in
    [0, 1]; NaN where no realisation is computed or B <= 0), ``speed`` (mean over realisations
    of |mean_velocity|), ``n_realisations`` (computed points per coordinate) and per point
    ``bounded``, and ``bound_length`` L_b; and from the stored ``displacement`` (x(t_k) - x(0)
    at the octave-spaced checkpoint times t_k, see ``solvers.layout.checkpoint_times``):
    ``msd`` (coordinates x ``checkpoint``), the ensemble mean-square displacement
    <(x(t_k) - x(0))^2> over realisations, and ``alpha``, its growth exponent: the least-squares
    slope of log MSD against log t over the checkpoints in [fit_from t_end, t_end] (the same
    definition as ``ensemble``; 2 ballistic, 1 diffusive, 0 localised).
    """
    if over not in ds.dims:
        raise ParameterError("over", over, f"is not a dimension of the sweep "
                             f"({', '.join(map(str, ds.dims)) or 'none'})")
    for name in ("x_range", "mean_velocity"):
        if name not in ds:
            raise ParameterError("dataset", name, "is missing: not a pilotwave sweep")
    if "B" in ds.coords:
        B = ds["B"].astype(np.float64)
    elif "B" in ds.attrs:
        B = xr.DataArray(float(ds.attrs["B"]))
    else:
        raise ParameterError("B", None, "is neither a coordinate nor an attribute of the sweep")
    with np.errstate(divide="ignore", invalid="ignore"):
        wl = xr.where(B > 0, 2.0 * math.pi / B.where(B > 0), np.nan)
    L_b = np.maximum(bound_wells * wl, bound_faraday * 2.0 * math.pi).where(B > 0)
    x_range = ds["x_range"].astype(np.float64)
    computed = np.isfinite(x_range)
    bounded = computed & (x_range < L_b)
    if "status" in ds:
        bounded = bounded & (ds["status"] == 0)
    n = computed.sum(over)
    frac = (bounded.sum(over) / n.where(n > 0)).where(np.isfinite(L_b))
    speed = np.abs(ds["mean_velocity"].astype(np.float64)).where(computed).mean(over)
    msd, alpha = _msd_of_sweep(ds, over, computed, fit_from)
    out = xr.Dataset(
        {"bounded_fraction": frac, "speed": speed, "n_realisations": n.astype(np.int64),
         "bounded": bounded, "bound_length": L_b, "msd": msd, "alpha": alpha},
        attrs={"over": over, "bound_wells": bound_wells, "bound_faraday": bound_faraday,
               **{k: ds.attrs[k] for k in ("model", "t_end", "t_window", "initial_condition",
                                           "A", "B", "sigma", "r") if k in ds.attrs}},
    )
    out["bounded_fraction"].attrs["long_name"] = (
        f"fraction of bounded trajectories over {over} (x_range < bound_length, status 0)")
    out["speed"].attrs["long_name"] = f"mean over {over} of |mean_velocity|"
    out["alpha"].attrs["long_name"] = (f"growth exponent of the MSD over {over}, fitted on "
                                       f"t in [{fit_from:g} t_end, t_end]")
    return out


def _msd_of_sweep(ds, over: str, computed, fit_from: float):
    """Ensemble MSD at the checkpoint times and its fitted exponent (``ensemble_summary``)."""
    if "displacement" not in ds or "t_end" not in ds.attrs:
        raise ParameterError("dataset", "displacement",
                             "is missing: a store written before pilotwave kept displacements; "
                             "rerun the sweep with --overwrite")
    t_end = float(ds.attrs["t_end"])
    times = np.asarray(checkpoint_times(t_end))
    disp = ds["displacement"].astype(np.float64).where(computed)
    msd = (disp ** 2).mean(over).assign_coords(checkpoint_time=("checkpoint", times))
    msd.attrs["long_name"] = f"mean over {over} of (x(t_k) - x(0))^2"
    alpha = xr.apply_ufunc(lambda m: msd_exponent(times, m, fit_from * t_end, t_end), msd,
                           input_core_dims=[["checkpoint"]], vectorize=True)
    return msd, alpha
