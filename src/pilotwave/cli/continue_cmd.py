"""`pilotwave continue`: periodic orbits and equilibria continued in one parameter
(docs/continuation.md)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ParameterError
from .app import app
from .inputs import check_figure_path
from .options import A, B, R, Model, Sigma, params_from


@app.command("continue")
def continue_(
    vary: Annotated[str, typer.Option("--vary", help="parameter and range, e.g. r=5:40")],
    out: Annotated[Path, typer.Option("--out", help="branch store to write (.zarr)")],
    sigma: Sigma = None, r: R = None, A: A = None, B: B = None,
    model: Model = "full",
    from_ic: Annotated[str, typer.Option("--from-ic", help="seed orbit from the trajectory of: stationary | walker | none")] = "stationary",
    plot: Annotated[Optional[Path], typer.Option("--plot", help="draw the diagram (.png, .pdf, .svg)")] = None,
    brute: Annotated[int, typer.Option("--brute", help="points of the brute-force transect under the diagram (0: none)")] = 60,
    brute_following: Annotated[bool, typer.Option("--brute-following", help="brute-force transect that follows the attractor (each point from the previous one's final state, up the range and back) instead of starting every point from --from-ic: it shows folds and hysteresis")] = False,
    max_points: Annotated[int, typer.Option("--max-points", help="points per branch at most")] = 300,
    ds: Annotated[float, typer.Option("--ds", help="first arclength step")] = 0.02,
    ds_max: Annotated[float, typer.Option("--ds-max", help="largest arclength step")] = 0.5,
    segments: Annotated[Optional[int], typer.Option("--segments", help="shooting segments (default: from the period)")] = None,
    no_hopf: Annotated[bool, typer.Option("--no-hopf", help="skip the branch born at the Hopf point")] = False,
    curve: Annotated[Optional[str], typer.Option("--curve", help="follow folds and period doublings in a second parameter, e.g. sigma=6:12")] = None,
    curve_points: Annotated[int, typer.Option("--curve-points", help="values of the second parameter on --curve")] = 13,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="replace an existing branch store")] = False,
) -> None:
    """Continue the equilibrium, the Hopf branch and the orbit of a trajectory in one
    parameter; write the branches (as they grow) and optionally draw the diagram."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..orbits.continuation import Settings
    from ..orbits.driver import continue_branches, parse_vary
    from ..orbits.store import BRANCH_FORMAT

    params = params_from(sigma, r, A, B)
    name, lo, hi = parse_vary(vary)
    if not lo <= getattr(params, name) <= hi:
        raise ParameterError(f"--{name}", getattr(params, name), f"must lie in the range {lo:g}:{hi:g} of --vary")
    if from_ic not in ("stationary", "walker", "none"):
        raise ParameterError("from-ic", from_ic, "must be stationary, walker or none")
    curve_spec = None
    if curve is not None:
        name2, lo2, hi2 = parse_vary(curve)
        if name2 == name:
            raise ParameterError("curve", curve, "must name another parameter than --vary")
        if curve_points < 2:
            raise ParameterError("curve-points", curve_points, "must be >= 2")
        curve_spec = (name2, lo2, hi2, curve_points)
    from ..sweep.access import check_store_path  # inside: the sweep layer loads xarray, zarr

    check_store_path(out)
    if out.suffix != ".zarr":
        raise ParameterError("out", str(out), "must end in .zarr")
    if plot is not None:
        check_figure_path("plot", plot)
    for opt, v in (("max-points", max_points), ("brute", brute + 1)):
        if v < 1:
            raise ParameterError(opt, v, "must be >= 1" if opt == "max-points" else "must be >= 0")
    if not 0 < ds <= ds_max:
        raise ParameterError("ds", ds, f"must satisfy 0 < ds <= ds-max = {ds_max:g}")
    if segments is not None and not 1 <= segments <= 64:
        raise ParameterError("segments", segments, "must be in 1..64")
    if out.exists():
        if not overwrite:
            raise ParameterError("out", str(out), "exists (pass --overwrite to replace it)")
        if not (out / "zarr.json").is_file() or BRANCH_FORMAT not in (out / "zarr.json").read_text():
            raise ParameterError("out", str(out), "is not a branch store: not replaced")
        shutil.rmtree(out)

    def echo(line: str) -> None:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()

    settings = Settings(ds=ds, ds_max=ds_max, max_points=max_points)
    report = continue_branches(params, name, lo, hi, out=str(out), model=model,
                               ic=None if from_ic == "none" else from_ic, settings=settings,
                               segments=segments, hopf=not no_hopf, curve=curve_spec,
                               echo=echo)
    if plot is not None:
        from ..orbits.diagram import save_diagram

        kind = "following brute-force transect" if brute_following else "brute-force transect"
        echo(f"drawing {plot}" + (f" over a {kind} of {brute} points" if brute else ""))
        save_diagram(out, plot, brute, brute_following)
    typer.echo(str(out))
    del report
