"""`pilotwave plot`: draw a sweep store."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ParameterError
from .app import app

KINDS = ("behavior", "velocity", "bifurcation")
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


@app.command()
def plot(
    store: Annotated[Path, typer.Argument(help="a sweep store (.zarr) written by `pilotwave sweep`")],
    out: Annotated[Path, typer.Option("--out", help="figure file (.png, .pdf or .svg)")],
    kind: Annotated[str, typer.Option("--kind", help="behavior | velocity | bifurcation")] = "behavior",
    normalise: Annotated[bool, typer.Option("--normalise", help="divide |<X>| by sqrt(r-1)")] = False,
) -> None:
    """Draw a behaviour map, an |<X>| map or a bifurcation diagram of a sweep store."""
    from ..plot import map_figure, open_sweep, save

    if kind not in KINDS:
        raise ParameterError("kind", kind, f"must be one of {', '.join(KINDS)}")
    if out.suffix not in FIGURE_SUFFIXES:
        raise ParameterError("out", str(out), f"must end in one of {', '.join(FIGURE_SUFFIXES)}")
    if not store.exists():
        raise ParameterError("store", str(store), "does not exist")
    try:
        ds = open_sweep(store)
    except Exception as exc:  # not a Zarr store, or not a pilotwave sweep
        raise ParameterError("store", str(store), f"is not a readable sweep store ({exc})") from None
    try:
        fig = map_figure(ds, kind=kind, **({"normalise": True} if normalise else {}))
    except ValueError as exc:
        raise ParameterError("store", str(store), str(exc)) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    save(fig, out)
    typer.echo(str(out))
