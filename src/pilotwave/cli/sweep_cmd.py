"""`pilotwave sweep`: a 1-3 dimensional parameter sweep into a resumable Zarr store (DESIGN Sec. 5-6)."""

from __future__ import annotations

import sys
from typing import Annotated, Optional

import typer

from ..simulation import DEFAULT_DT_OUT, DEFAULT_T_END, DEFAULT_WINDOW
from .app import app, emit_json

VARY_HELP = ("Swept quantity: NAME=START:STOP:N (linspace; N=1 means START) or NAME=v1,v2,... "
             "with NAME one of A, B, sigma, r, x0, X0. Give 1 to 3; the first is the slowest "
             "dimension.")


@app.command()
def sweep(
    vary: Annotated[list[str], typer.Option("--vary", help=VARY_HELP)],
    store: Annotated[str, typer.Option("--store", help="Zarr store (directory) to create or resume.")],
    sigma: Annotated[Optional[float], typer.Option("--sigma", help="Fixed inverse mass sigma (> 0).")] = None,
    r: Annotated[Optional[float], typer.Option("--r", help="Fixed memory coefficient r (>= 0).")] = None,
    A: Annotated[Optional[float], typer.Option("--A", help="Fixed potential amplitude A (>= 0).")] = None,
    B: Annotated[Optional[float], typer.Option("--B", help="Fixed wavelength ratio B (> 0).")] = None,
    x0: Annotated[Optional[float], typer.Option("--x0", help="Fixed initial position (--ic custom; default pi/B).")] = None,
    X0: Annotated[Optional[float], typer.Option("--X0", help="Fixed initial velocity (--ic custom).")] = None,
    model: Annotated[str, typer.Option("--model", help="full | lowmemory")] = "full",
    ic: Annotated[str, typer.Option("--ic", help="stationary | walker | custom")] = "stationary",
    perturbation: Annotated[float, typer.Option("--perturbation", help="Offset added to the initial X.")] = 0.0,
    t_end: Annotated[float, typer.Option("--t-end", help="End time of every trajectory.")] = DEFAULT_T_END,
    dt_out: Annotated[float, typer.Option("--dt-out", help="Sampling step of the sample means.")] = DEFAULT_DT_OUT,
    window: Annotated[float, typer.Option("--window", help="Fraction of the run skipped before the analysis window.")] = DEFAULT_WINDOW,
    preset: Annotated[str, typer.Option("--preset", help="paper | default | reference")] = "default",
    rtol: Annotated[Optional[float], typer.Option("--rtol", help="Relative tolerance (overrides the preset).")] = None,
    atol: Annotated[Optional[float], typer.Option("--atol", help="Absolute tolerance (overrides the preset).")] = None,
    lyapunov: Annotated[bool, typer.Option("--lyapunov/--no-lyapunov", help="Compute the largest Lyapunov exponent.")] = True,
    chunk_size: Annotated[Optional[int], typer.Option("--chunk-size", help="Points per chunk (default 1024; a resumed store keeps its own).")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="local:N (a LocalCluster of N processes) or a dask address tcp://HOST:PORT; default: this machine's cores.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace a store that holds another sweep.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON summary object on stdout.")] = False,
) -> None:
    """Classify every point of a grid over 1 to 3 of (A, B, sigma, r, x0, X0) into a Zarr store.

    Rerunning the same command resumes an interrupted sweep (only missing chunks are computed).
    """
    from ..sweep import SweepInterrupted, make_spec, run_sweep_report

    spec = make_spec(vary, sigma=sigma, r=r, A=A, B=B, x0=x0, X0=X0, model=model, ic=ic,
                     perturbation=perturbation, t_end=t_end, window=window, dt_out=dt_out,
                     preset=preset, rtol=rtol, atol=atol, lyapunov=lyapunov)
    try:
        report = run_sweep_report(spec, store, chunk_size=chunk_size, scheduler=scheduler,
                                  progress=not as_json, overwrite=overwrite)
    except SweepInterrupted as exc:
        sys.stderr.write(f"pilotwave: interrupted with {exc.chunks_done} of {exc.n_chunks} chunks "
                         f"in {store}; rerun the same command to resume\n")
        raise typer.Exit(130) from None
    if as_json:
        emit_json(report.to_json())
        return
    typer.echo(summary(report))


def summary(report) -> str:
    d = report.to_json()
    grid = " x ".join(f"{n} {k}" for k, n in zip(d["dims"], d["shape"]))
    rate = d["trajectories_per_s"]
    lines = [
        f"{d['store']}: {d['trajectories']} trajectories ({grid}), {d['chunks']} chunks",
        f"computed {d['computed']} in {d['elapsed_s']:.2f} s"
        + (f" ({rate:,.1f} trajectories/s)" if rate else "")
        + (f"; {d['chunks_resumed']} chunks were already done" if d["chunks_resumed"] else "")
        + f" [{d['scheduler']}]",
        "counts: " + ", ".join(f"{k} {v}" for k, v in d["counts"].items()),
    ]
    return "\n".join(lines)
