"""`pilotwave sweep`: a 1-3 dimensional parameter sweep into a resumable Zarr store.

See docs/sweeps.md and docs/cli.md.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..config import DT_OUT as DEFAULT_DT_OUT, PRESET, T_END as DEFAULT_T_END, WINDOW as DEFAULT_WINDOW
from . import options as o
from .app import app, emit_json

VARY_HELP = ("Swept quantity: NAME=START:STOP:N (linspace; N=1 means START) or NAME=v1,v2,... "
             "with NAME one of A, B, sigma, r, x0, X0 (and seed, strength with --disorder). "
             "Give 1 to 3; the first is the slowest dimension.")


@app.command()
def sweep(
    vary: Annotated[list[str], typer.Option("--vary", help=VARY_HELP)],
    store: Annotated[str, typer.Option("--store", help="Zarr store (directory) to create or resume.")],
    sigma: o.Sigma = None, r: o.R = None, A: o.A = None, B: o.B = None,
    x0: o.X0pos = None, X0: o.X0vel = None,
    model: o.Model = "full", wave: o.Wave = None, modes: o.Modes = None, decay: o.Decay = None,
    disorder: o.Disorder = None, seed: o.Seed = None,
    ic: o.IC = "stationary", perturbation: o.Perturbation = 0.0,
    t_end: o.TEnd = DEFAULT_T_END, dt_out: o.DtOut = DEFAULT_DT_OUT,
    window: o.Window = DEFAULT_WINDOW, preset: o.Preset = PRESET,
    rtol: o.Rtol = None, atol: o.Atol = None, max_step: o.MaxStep = None,
    max_steps: o.MaxSteps = None,
    lyapunov: o.Lyapunov = "needed", no_lyapunov: o.NoLyapunov = False,
    early_exit: o.EarlyExit = None,
    chunk_size: Annotated[Optional[int], typer.Option("--chunk-size", help="Points per chunk (default 1024; a resumed store keeps its own).")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="local:N (a LocalCluster of N processes) or a dask address tcp://HOST:PORT; default: this machine's cores.")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace a pilotwave store that holds another sweep (never anything else).")] = False,
    wait: Annotated[bool, typer.Option("--wait", help="If another process is writing the store, wait for it instead of refusing.")] = False,
    max_points: Annotated[Optional[int], typer.Option("--max-points", help="Allow a grid of up to this many points (default limit 10^8).")] = None,
    tls_ca_file: Annotated[Optional[str], typer.Option("--tls-ca-file", help="tls:// scheduler: the CA certificate (PEM) the cluster's certificates are signed with.")] = None,
    tls_cert: Annotated[Optional[str], typer.Option("--tls-cert", help="tls:// scheduler: this client's certificate (PEM).")] = None,
    tls_key: Annotated[Optional[str], typer.Option("--tls-key", help="tls:// scheduler: this client's private key (PEM).")] = None,
    worker_timeout: Annotated[Optional[float], typer.Option("--worker-timeout", help="Stop (resumably) after this many seconds with no live dask worker.")] = None,
    as_json: o.Json = False,
) -> None:
    """Classify every point of a grid over 1 to 3 of (A, B, sigma, r, x0, X0, seed, strength).

    Rerunning the same command resumes an interrupted sweep (only missing chunks are computed).
    """
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..errors import check_range
    from ..sweep import ClusterOptions, SweepInterrupted, SweepStopped, make_spec, run_sweep_report
    from ..sweep.access import check_store_path

    check_store_path(Path(store))

    swept = {v.partition("=")[0].strip() for v in vary}
    if seed is not None and "seed" in swept:
        from ..errors import ParameterError

        raise ParameterError("seed", seed, "is swept (--vary seed=...); give one of them")
    model = o.model_spec(model, wave, modes, decay, disorder, seed)
    spec = make_spec(vary, sigma=sigma, r=r, A=A, B=B, x0=x0, X0=X0, model=model, ic=ic,
                     perturbation=perturbation, t_end=t_end, window=window, dt_out=dt_out,
                     preset=preset, rtol=rtol, atol=atol, max_step=max_step, max_steps=max_steps,
                     lyapunov=o.lyapunov_everywhere(lyapunov, no_lyapunov),
                     early_exit=o.early_exit_choice(
                         early_exit, o.lyapunov_everywhere(lyapunov, no_lyapunov)))
    if worker_timeout is not None:
        check_range("worker-timeout", worker_timeout, gt=0.0)
    cluster = ClusterOptions(tls_ca_file, tls_cert, tls_key, worker_timeout)
    cluster.security()  # the certificate files, checked before anything starts
    try:
        report = run_sweep_report(spec, store, chunk_size=chunk_size, scheduler=scheduler,
                                  progress=not as_json, overwrite=overwrite, wait=wait,
                                  max_points=max_points, cluster=cluster)
    except SweepInterrupted as exc:
        sys.stderr.write(f"pilotwave: interrupted with {exc.chunks_done} of {exc.n_chunks} chunks "
                         f"in {store}; rerun the same command to resume\n")
        raise typer.Exit(130) from None
    except SweepStopped as exc:
        sys.stderr.write(f"pilotwave: error: {exc}\n")
        raise typer.Exit(3) from None
    failed = report.counts.get("failed", 0)
    if failed:
        sys.stderr.write(f"pilotwave: warning: {failed} of {report.trajectories} trajectories "
                         "failed (class 'failed', the reason in their flags: "
                         "pilotwave.analysis.flag_names)\n")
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
