"""`pilotwave plot`: draw a sweep store."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ParameterError
from .app import app
from .inputs import check_figure_path, warn_unfinished

KINDS = ("behavior", "velocity", "bifurcation")
SPELLINGS = {"behaviour": "behavior"}   # both spellings of the help's own word


@app.command()
def plot(
    store: Annotated[Path, typer.Argument(help="a sweep store (.zarr) written by `pilotwave sweep`")],
    out: Annotated[Path, typer.Option("--out", help="figure file (.png, .pdf or .svg)")],
    kind: Annotated[str, typer.Option("--kind", help="behavior (or behaviour) | velocity | bifurcation")] = "behavior",
    normalise: Annotated[bool, typer.Option("--normalise", help="divide |<X>| by sqrt(r-1)")] = False,
    overlay: Annotated[Optional[list[Path]], typer.Option("--overlay", help="draw the two-parameter curves of a branch store (`pilotwave continue`) on the map (repeatable)")] = None,
) -> None:
    """Draw a behaviour map, an |<X>| map or a bifurcation diagram of a sweep store."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..plot import map_figure, save
    from ..sweep.access import open_sweep_store  # inside: xarray and zarr are slow to import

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
    if overlay:
        from ..plot.overlay import overlay_branches

        for path in overlay:
            overlay_branches(fig.axes[0], path, *map_axes(ds))
    out.parent.mkdir(parents=True, exist_ok=True)
    save(fig, out)
    typer.echo(str(out))


def map_axes(ds) -> tuple[str, str]:
    """The (horizontal, vertical) parameters of the map ``map_figure`` draws for ``ds``."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..plot.maps import clean, orient, swept_dims

    dims = swept_dims(clean(ds))
    if len(dims) < 2:
        raise ParameterError("overlay", None, "needs a map (a sweep with two swept parameters)")
    return orient(dims, None, None)
