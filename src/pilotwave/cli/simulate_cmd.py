"""`pilotwave simulate` and `pilotwave classify`: one trajectory."""

from __future__ import annotations

from pathlib import Path

import typer

from ..config import DT_OUT, PRESET, T_END, WINDOW
from . import options as o
from .app import app, emit_json
from .inputs import check_figure_path, check_samples_path


@app.command()
def simulate(
    sigma: o.SigmaRequired, r: o.RRequired, A: o.ARequired, B: o.BRequired,
    model: o.Model = "full", wave: o.Wave = None, modes: o.Modes = None, decay: o.Decay = None,
    disorder: o.Disorder = None, seed: o.Seed = None,
    ic: o.IC = "stationary", x0: o.X0pos = None, X0: o.X0vel = None,
    perturbation: o.Perturbation = 0.0, t_end: o.TEnd = T_END, dt_out: o.DtOut = DT_OUT,
    preset: o.Preset = PRESET, rtol: o.Rtol = None, atol: o.Atol = None,
    max_step: o.MaxStep = None, max_steps: o.MaxSteps = None,
    out: o.SamplesOut = None, overwrite: o.OverwriteOut = False, plot: o.TrajectoryPlot = None,
    json: o.Json = False,
) -> None:
    """Integrate one trajectory (paper eq. 3 or 8) and write samples or a figure.

    Exits with code 3 (one line on stderr: the reason and the option to change) when the
    integration fails before t_end."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..simulation import as_ic, trajectory

    check_outputs(out, overwrite, plot)
    params = o.params_from(sigma, r, A, B)
    model = o.model_spec(model, wave, modes, decay, disorder, seed)
    tr = trajectory(params, as_ic(ic, x0, X0, perturbation), model=model, t_end=t_end,
                    dt_out=dt_out, preset=preset, rtol=rtol, atol=atol, max_step=max_step,
                    max_steps=max_steps)
    ds = tr.to_dataset()
    write_outputs(ds, tr.model.variables, out, plot)
    summary = {
        "steps_accepted": int(tr.feature("steps_accepted")),
        "steps_rejected": int(tr.feature("steps_rejected")),
        "elapsed_s": tr.elapsed_s,
        "final_state": [float(v) for v in tr.final_state],
        "t_end": tr.t_end,
        "status": int(tr.feature("status")),
        "h_max": tr.h_max,
        "samples": int(ds.sizes["time"]),
        "variables": list(tr.model.variables),
        "out": None if out is None else str(out),
        "plot": None if plot is None else str(plot),
    }
    if json:
        emit_json(summary)
    else:
        typer.echo(f"{tr.model.description}: {summary['steps_accepted']} steps accepted, "
                   f"{summary['steps_rejected']} rejected in {tr.elapsed_s:.3f} s; final state "
                   + ", ".join(f"{v}={x:.6g}" for v, x in zip(tr.model.variables, tr.final_state)))
    if summary["status"] != 0:
        from ..analysis.classify import failure_flags  # here: analysis loads the kernels (numba)

        why = failure_flags([summary["status"]], [summary["steps_accepted"]], [tr.final_state])[0]
        fail(why, tr.feature("t_final"), summary["steps_accepted"], tr.settings.max_steps)


EXIT_FAILED = 3


def fail(flags: int, t_final: float, steps: int, budget: int) -> None:
    """The one-line exit-3 report of a failed integration (``Behavior.failed``), or nothing for
    a run that diverged (|state| without bound: a result)."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    import sys

    from ..analysis.classify import Flag, failure_reason

    if int(flags) & Flag.unbounded:
        return
    what, option = failure_reason(int(flags))
    budget_text = f" (budget {budget})" if int(flags) & Flag.step_budget else ""
    sys.stderr.write(f"pilotwave: error: the integration failed: {what} at t = {t_final:.6g} "
                     f"after {steps} steps{budget_text}; {option}\n")
    raise typer.Exit(EXIT_FAILED)


def check_outputs(out: Path | None, overwrite: bool, plot: Path | None) -> None:
    """Refuse bad --out/--plot paths before anything is integrated."""
    if out is not None:
        check_samples_path("out", out, overwrite)
    if plot is not None:
        check_figure_path("plot", plot)


def write_outputs(ds, variables, out: Path | None, plot: Path | None) -> None:
    """The samples ``ds`` to ``out`` and the space-time + velocity figure to ``plot``."""
    if out is not None:
        write_samples(ds, out)
    if plot is not None:
        # imported here, not at the top: `pilotwave --help` and the other commands do not load this
        # work (numpy/xarray/matplotlib)
        from ..plot import save, trajectory_panel

        save(trajectory_panel(ds[["x", variables[1]]]), plot)


def write_samples(ds, out: Path) -> None:
    """Samples to NetCDF-4 (h5netcdf), CSV (one column per variable) or Zarr v3 (``out`` was
    checked by ``check_samples_path``: new, or a file/Zarr store the user asked to replace)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".nc":
        ds.to_netcdf(out, engine="h5netcdf")
    elif out.suffix == ".csv":
        ds.to_dataframe().to_csv(out, float_format="%.17g")
    else:
        ds.to_zarr(out, mode="w", zarr_format=3, consolidated=False)


@app.command()
def classify(
    sigma: o.SigmaRequired, r: o.RRequired, A: o.ARequired, B: o.BRequired,
    model: o.Model = "full", wave: o.Wave = None, modes: o.Modes = None, decay: o.Decay = None,
    disorder: o.Disorder = None, seed: o.Seed = None,
    ic: o.IC = "stationary", x0: o.X0pos = None, X0: o.X0vel = None,
    perturbation: o.Perturbation = 0.0, t_end: o.TEnd = T_END, dt_out: o.DtOut = DT_OUT,
    preset: o.Preset = PRESET, rtol: o.Rtol = None, atol: o.Atol = None,
    max_step: o.MaxStep = None, max_steps: o.MaxSteps = None, window: o.Window = WINDOW,
    lyapunov: o.Lyapunov = "needed", no_lyapunov: o.NoLyapunov = False,
    out: o.SamplesOut = None, overwrite: o.OverwriteOut = False, plot: o.TrajectoryPlot = None,
    json: o.Json = False,
) -> None:
    """Classify the long-time behaviour of one trajectory (paper Sec. IV).

    Exits with code 3 (one line on stderr: the reason and the option to change) when the
    integration fails before t_end (class 'failed')."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..analysis import RunConfig, classify_point
    from ..analysis.periodicity import signed_wavelengths
    from ..simulation import as_ic, trajectory
    from ..budget import with_budget
    from ..solvers import resolve_settings

    check_outputs(out, overwrite, plot)
    params = o.params_from(sigma, r, A, B)
    model = o.model_spec(model, wave, modes, decay, disorder, seed)
    init = as_ic(ic, x0, X0, perturbation)
    cfg = RunConfig(model=model, ic=init.kind, perturbation=perturbation, t_end=t_end,
                    window=window, dt_out=dt_out,
                    settings=with_budget(resolve_settings(preset, rtol, atol, max_step), max_steps),
                    lyapunov=o.lyapunov_everywhere(lyapunov, no_lyapunov))
    res = classify_point(params, init, cfg)
    if out is not None or plot is not None:
        tr = trajectory(params, init, model=model, t_end=t_end, dt_out=dt_out, preset=preset,
                        rtol=rtol, atol=atol, max_step=max_step, max_steps=max_steps)
        write_outputs(tr.to_dataset(), tr.model.variables, out, plot)
    res["out"] = None if out is None else str(out)
    res["plot"] = None if plot is None else str(plot)
    if json:
        emit_json(res)
    else:
        period = res["period"]
        typer.echo(f"{res['behavior']}  <X> = {res['mean_velocity']:.6g}  "
                   f"|<X>|(samples) = {abs(res['sample_mean_velocity']):.6g}  "
                   f"lyapunov = {res['lyapunov']:.4g}  "
                   + (f"period = {period:.6g} ({res['maxima_per_period']} maxima, "
                      f"{signed_wavelengths(res['wavelengths_per_period'])} wavelengths)"
                      if res['maxima_per_period'] else "aperiodic")
                   + (f"  flags: {', '.join(res['flags'])}" if res['flags'] else ""))
    if res["behavior"] == "failed":
        from ..analysis.classify import Flag  # here: analysis loads the kernels (numba)

        bits = sum(int(Flag[n]) for n in res["flags"])
        fail(bits, float(res["t_final"]), int(res["steps_accepted"]), cfg.settings.max_steps)
