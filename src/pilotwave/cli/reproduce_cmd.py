"""`pilotwave reproduce`: every figure of the paper from one command."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from . import options as o
from .app import app, emit_json


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="output directory (figures, stores/)")] = Path("reproduce-out"),
    quick: Annotated[bool, typer.Option("--quick", help="coarse grids: the whole set in < 15 min on 2 cores")] = False,
    only: Annotated[Optional[list[str]], typer.Option("--only", help="figure name, e.g. fig5 (repeatable)")] = None,
    grid: Annotated[Optional[int], typer.Option("--grid", help="cap every axis at N points (tests)")] = None,
    t_end: o.TEnd = 2000.0,
    preset: o.Preset = "default",
    early_exit: o.EarlyExit = False,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="dask address or local:N")] = None,
    report: Annotated[Optional[Path], typer.Option("--report", help="write the reproduction report (Markdown) here")] = None,
    json: o.Json = False,
) -> None:
    """Regenerate the paper's figures (PNG + PDF) and, with --report, the comparison report."""
    import sys

    from ..paper import reproduce as run

    summary = run(out, quick=quick, only=only, grid=grid, t_end=t_end, preset=preset,
                  early_exit=early_exit, scheduler=scheduler, progress=not json and sys.stderr.isatty(), report=report)
    if json:
        emit_json(summary)
    else:
        for name, paths in summary["figures"].items():
            typer.echo(f"{name}: {', '.join(paths)}  ({summary['seconds'][name]:.1f} s)")
