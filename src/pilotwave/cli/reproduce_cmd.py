"""`pilotwave reproduce`: every figure of the paper from one command."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..config import PRESET, T_END
from . import options as o
from .app import app, emit_json


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="output directory (figures, stores/)")] = Path("reproduce-out"),
    quick: Annotated[bool, typer.Option("--quick", help="coarse grids (32 x 32 maps); measured times: README.md, \"Times\"")] = False,
    only: Annotated[Optional[list[str]], typer.Option("--only", help="figure name, e.g. fig5 (repeatable)")] = None,
    grid: Annotated[Optional[int], typer.Option("--grid", help="cap every axis at N points (tests)")] = None,
    t_end: o.TEnd = T_END,
    preset: o.Preset = PRESET,
    early_exit: o.EarlyExit = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="dask address or local:N")] = None,
    report: Annotated[Optional[Path], typer.Option("--report", help="where to write the reproduction report (Markdown) [default: OUT/report.md]")] = None,
    no_report: Annotated[bool, typer.Option("--no-report", help="write no report")] = False,
    json: o.Json = False,
) -> None:
    """Regenerate the paper's figures (PNG + PDF) and the report of what pilotwave finds for
    each claim of the paper (OUT/report.md). Progress goes to stderr: a line as each store
    starts and ends, and a bar per store on a terminal."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..paper import reproduce as run

    summary = run(out, quick=quick, only=only, grid=grid, t_end=t_end, preset=preset,
                  early_exit=o.early_exit_choice(early_exit), scheduler=scheduler, progress=True,
                  report=False if no_report else (report or True))
    if json:
        emit_json(summary)
    else:
        for name, paths in summary["figures"].items():
            typer.echo(f"{name}: {', '.join(paths)}  ({summary['seconds'][name]:.1f} s)")
        if "report" in summary:
            typer.echo(f"report: {summary['report']}")
