"""`pilotwave plot`: draw a sweep store."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ParameterError
from .app import app
from .inputs import check_figure_path, open_sweep_store, warn_unfinished

KINDS = ("behavior", "velocity", "bifurcation")
SPELLINGS = {"behaviour": "behavior"}   # both spellings of the help's own word


@app.command()
def plot(
    store: Annotated[Path, typer.Argument(help="a sweep store (.zarr) written by `pilotwave sweep`")],
    out: Annotated[Path, typer.Option("--out", help="figure file (.png, .pdf or .svg)")],
    kind: Annotated[str, typer.Option("--kind", help="behavior (or behaviour) | velocity | bifurcation")] = "behavior",
    normalise: Annotated[bool, typer.Option("--normalise", help="divide |<X>| by sqrt(r-1)")] = False,
) -> None:
    """Draw a behaviour map, an |<X>| map or a bifurcation diagram of a sweep store."""
    from ..plot import map_figure, save

    kind = SPELLINGS.get(kind, kind)
    if kind not in KINDS:
        raise ParameterError("kind", kind, f"must be one of {', '.join(KINDS)}")
    check_figure_path("out", out)
    ds = open_sweep_store(store)
    warn_unfinished(store, ds)
    try:
        fig = map_figure(ds, kind=kind, **({"normalise": True} if normalise else {}))
    except ValueError as exc:
        raise ParameterError("store", str(store), str(exc)) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    save(fig, out)
    typer.echo(str(out))
