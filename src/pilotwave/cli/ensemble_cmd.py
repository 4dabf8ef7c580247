"""`pilotwave ensemble`: localisation statistics of a sweep over disorder realisations."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ParameterError
from .app import app, emit_json
from .inputs import check_figure_path, warn_unfinished


@app.command()
def ensemble(
    store: Annotated[Path, typer.Argument(help="a sweep store with a seed axis (pilotwave sweep "
                                               "--disorder ... --vary seed=...)")],
    over: Annotated[str, typer.Option("--over", help="the dimension of the realisations")] = "seed",
    fit_from: Annotated[float, typer.Option("--fit-from", help="fit the MSD exponent on "
                                                                "[FIT_FROM t_end, t_end]")] = 0.05,
    plot: Annotated[Path | None, typer.Option("--plot", help="figure (.png, .pdf or .svg) of "
                                                             "the statistics")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Bounded fraction, MSD growth exponent and mean speed over the realisations of a sweep."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..analysis.ensemble import ensemble_summary
    from ..sweep.access import open_sweep_store
    from ..plot import save
    from ..plot.ensemble import localisation_figure

    if not (math.isfinite(fit_from) and 0.0 < fit_from < 1.0):
        raise ParameterError("fit-from", fit_from, "must be in (0, 1)")
    if plot is not None:
        check_figure_path("plot", plot)
    ds = open_sweep_store(store)
    fraction = warn_unfinished(store, ds)
    summ = ensemble_summary(ds, over=over, fit_from=fit_from)
    rows = summ[["bounded_fraction", "alpha", "speed", "n_realisations"]].to_dataframe() \
        if summ["bounded_fraction"].ndim else None
    if plot is not None:
        try:
            fig = localisation_figure(summ)
        except ValueError as exc:
            raise ParameterError("plot", str(plot), str(exc)) from None
        plot.parent.mkdir(parents=True, exist_ok=True)
        save(fig, plot)
    if as_json:
        emit_json({"over": over, "fit_from": fit_from, "done_fraction": fraction,
                   "coords": {d: summ[d].values.tolist() for d in summ["bounded_fraction"].dims},
                   **{k: summ[k].values.tolist() for k in
                      ("bounded_fraction", "alpha", "speed", "n_realisations")}})
        return
    typer.echo(rows.to_string() if rows is not None else
               f"bounded_fraction {float(summ.bounded_fraction):.3f}  alpha "
               f"{float(summ.alpha):.3f}  speed {float(summ.speed):.4g}  "
               f"n {int(summ.n_realisations)}")
