"""`pilotwave simulate` and `pilotwave classify`: one trajectory."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ParameterError
from . import options as o
from .app import app, emit_json

OUT_SUFFIXES = (".nc", ".csv", ".zarr")


@app.command()
def simulate(
    sigma: o.Sigma = None, r: o.R = None, A: o.A = None, B: o.B = None,
    model: o.Model = "full", wave: o.Wave = None, modes: o.Modes = None, decay: o.Decay = None,
    disorder: o.Disorder = None, seed: o.Seed = None,
    ic: o.IC = "stationary", x0: o.X0pos = None, X0: o.X0vel = None,
    perturbation: o.Perturbation = 0.0, t_end: o.TEnd = 2000.0, dt_out: o.DtOut = 0.1,
    preset: o.Preset = "default", rtol: o.Rtol = None, atol: o.Atol = None,
    max_step: o.MaxStep = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="write samples: .nc, .csv or .zarr")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="write a space-time + velocity figure (.png/.pdf)")] = None,
    json: o.Json = False,
) -> None:
    """Integrate one trajectory (paper eq. 3 or 9) and write samples or a figure."""
    from ..simulation import as_ic, trajectory

    if out is not None and out.suffix not in OUT_SUFFIXES:
        raise ParameterError("out", str(out), f"must end in one of {', '.join(OUT_SUFFIXES)}")
    params = o.params_from(sigma, r, A, B)
    model = o.model_spec(model, wave, modes, decay, disorder, seed)
    tr = trajectory(params, as_ic(ic, x0, X0, perturbation), model=model, t_end=t_end,
                    dt_out=dt_out, preset=preset, rtol=rtol, atol=atol, max_step=max_step)
    ds = tr.to_dataset()
    if out is not None:
        write_samples(ds, out)
    if plot is not None:
        from ..plot import save, trajectory_panel

        save(trajectory_panel(ds[["x", tr.model.variables[1]]]), plot)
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


def write_samples(ds, out: Path) -> None:
    """Samples to NetCDF-4 (h5netcdf), CSV (one column per variable) or Zarr v3."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".nc":
        ds.to_netcdf(out, engine="h5netcdf")
    elif out.suffix == ".csv":
        ds.to_dataframe().to_csv(out, float_format="%.17g")
    else:
        ds.to_zarr(out, mode="w", zarr_format=3, consolidated=False)


@app.command()
def classify(
    sigma: o.Sigma = None, r: o.R = None, A: o.A = None, B: o.B = None,
    model: o.Model = "full", wave: o.Wave = None, modes: o.Modes = None, decay: o.Decay = None,
    disorder: o.Disorder = None, seed: o.Seed = None,
    ic: o.IC = "stationary", x0: o.X0pos = None, X0: o.X0vel = None,
    perturbation: o.Perturbation = 0.0, t_end: o.TEnd = 2000.0, dt_out: o.DtOut = 0.1,
    preset: o.Preset = "default", rtol: o.Rtol = None, atol: o.Atol = None,
    window: o.Window = 0.5, lyapunov: o.Lyapunov = True,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="write the trajectory figure")] = None,
    json: o.Json = False,
) -> None:
    """Classify the long-time behaviour of one trajectory (paper Sec. IV)."""
    from ..analysis import RunConfig, classify_point
    from ..simulation import as_ic
    from ..solvers import resolve_settings

    params = o.params_from(sigma, r, A, B)
    model = o.model_spec(model, wave, modes, decay, disorder, seed)
    init = as_ic(ic, x0, X0, perturbation)
    cfg = RunConfig(model=model, ic=init.kind, perturbation=perturbation, t_end=t_end,
                    window=window, dt_out=dt_out, settings=resolve_settings(preset, rtol, atol),
                    lyapunov=lyapunov)
    res = classify_point(params, init, cfg)
    if plot is not None:
        from ..plot import save, trajectory_panel
        from ..simulation import simulate as run

        save(trajectory_panel(run(params, init, model=model, t_end=t_end, dt_out=dt_out,
                                  preset=preset, rtol=rtol, atol=atol)), plot)
    if json:
        emit_json(res)
    else:
        period = res["period"]
        typer.echo(f"{res['behavior']}  <X> = {res['mean_velocity']:.6g}  "
                   f"|<X>|(samples) = {abs(res['sample_mean_velocity']):.6g}  "
                   f"lyapunov = {res['lyapunov']:.4g}  "
                   + (f"period = {period:.6g} ({res['maxima_per_period']} maxima, "
                      f"{res['wavelengths_per_period']:+.0f} wavelengths)"
                      if res['maxima_per_period'] else "aperiodic")
                   + (f"  flags: {', '.join(res['flags'])}" if res['flags'] else ""))
