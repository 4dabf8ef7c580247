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
    stores: Annotated[list[Path], typer.Argument(metavar="STORE", help="a sweep store (.zarr) written by `pilotwave sweep`; several: their maps side by side (same two swept parameters)")],
    out: Annotated[Path, typer.Option("--out", help="figure file (.png, .pdf or .svg)")],
    kind: Annotated[Optional[list[str]], typer.Option("--kind", metavar="<str>", help="behavior (or behaviour) | velocity | bifurcation; repeatable with several stores: one row per kind (behavior, velocity)")] = None,
    normalise: Annotated[bool, typer.Option("--normalise", help="divide |<X>| by the free walking speed (sqrt(r-1) for eq. 3, the model's own walker otherwise)")] = False,
    overlay: Annotated[Optional[list[Path]], typer.Option("--overlay", help="draw the two-parameter curves of a branch store (`pilotwave continue`) on the map (repeatable)")] = None,
) -> None:
    """Draw a behaviour map, an |<X>| map or a bifurcation diagram of a sweep store; with
    several stores, their maps side by side (one row per --kind)."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..plot import save
    from ..sweep.access import open_sweep_store  # inside: xarray and zarr are slow to import

    kinds = [SPELLINGS.get(k, k) for k in (kind or ["behavior"])]
    for k in kinds:
        if k not in KINDS:
            raise ParameterError("kind", k, f"must be one of {', '.join(KINDS)}")
    check_figure_path("out", out)
    datasets = []
    for store in stores:
        datasets.append(open_sweep_store(store))
        warn_unfinished(store, datasets[-1])
    if len(stores) > 1 or len(kinds) > 1:
        fig = _side_by_side_figure(stores, datasets, kinds, normalise, overlay)
    else:
        fig = _one_store_figure(stores[0], datasets[0], kinds[0], normalise, overlay)
    out.parent.mkdir(parents=True, exist_ok=True)
    save(fig, out)
    typer.echo(str(out))


def _one_store_figure(store: Path, ds, kind: str, normalise: bool,
                      overlay: Optional[list[Path]]):
    from ..plot import map_figure

    try:
        fig = map_figure(ds, kind=kind, **({"normalise": True} if normalise else {}))
    except ValueError as exc:
        raise ParameterError("store", str(store), str(exc)) from None
    if overlay:
        from ..plot.overlay import overlay_branches

        for path in overlay:
            overlay_branches(fig.axes[0], path, *map_axes(ds))
    return fig


def _side_by_side_figure(stores: list[Path], datasets: list, kinds: list[str], normalise: bool,
                         overlay: Optional[list[Path]]):
    from ..plot.compare import compare_figure

    if overlay:
        raise ParameterError("overlay", [str(p) for p in overlay],
                             "draws on one map: give one store and one --kind")
    try:
        return compare_figure(datasets, kinds, normalise=normalise)
    except ValueError as exc:
        raise ParameterError("store", " ".join(map(str, stores)), str(exc)) from None


def map_axes(ds) -> tuple[str, str]:
    """The (horizontal, vertical) parameters of the map ``map_figure`` draws for ``ds``."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..plot.maps import clean, orient, swept_dims

    dims = swept_dims(clean(ds))
    if len(dims) < 2:
        raise ParameterError("overlay", None, "needs a map (a sweep with two swept parameters)")
    return orient(dims, None, None)
