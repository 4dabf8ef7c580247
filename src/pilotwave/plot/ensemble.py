"""Localisation statistics of a disorder ensemble (``analysis.ensemble.ensemble_summary``) as curves."""

from __future__ import annotations

import re

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .style import fmt, new_figure, styled, symbol


@styled
def localisation_figure(summary: xr.Dataset) -> Figure:
    """Bounded fraction, MSD exponent alpha and mean |<X>| against the one remaining swept
    quantity of an ensemble summary (e.g. the disorder strength S)."""
    dims = [d for d in summary["bounded_fraction"].dims]
    if len(dims) != 1:
        raise ValueError("a localisation plot needs exactly one quantity besides the "
                         f"realisations; this ensemble has {dims or 'none'}")
    x = dims[0]
    xv = np.asarray(summary[x].values, dtype=float)
    fig = new_figure(6.0, 6.5)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    ax1.plot(xv, summary["bounded_fraction"].values, "o-", color="C0")
    ax1.set_ylabel("bounded fraction")
    ax1.set_ylim(-0.05, 1.05)
    ax2.plot(xv, summary["alpha"].values, "s-", color="C3")
    regimes = {2.0: "ballistic", 1.0: "diffusive", 0.0: "localised"}
    for level in regimes:
        ax2.axhline(level, color="0.6", lw=0.8, ls=":")
    # the regime names as right-hand tick labels: outside the data (never under a marker)
    # and inside the layout (never clipped at the figure's edge)
    names = ax2.secondary_yaxis("right")
    names.set_yticks(list(regimes), labels=list(regimes.values()), fontsize=7, color="0.4")
    names.tick_params(length=0)
    names.set_gid("regimes")
    ax2.set_ylabel(r"MSD exponent $\alpha$")
    ax3.plot(xv, summary["speed"].values, "^-", color="C2")
    ax3.set_ylabel(r"mean $|\langle X\rangle|$")
    ax3.set_xlabel(symbol(x))
    ax2.set_ylim(min(-0.2, float(np.nanmin(summary["alpha"].values, initial=0.0)) - 0.1),
                 max(2.3, float(np.nanmax(summary["alpha"].values, initial=0.0)) + 0.1))
    fig.suptitle(title(summary), fontsize=8)
    return fig


def title(summary: xr.Dataset) -> str:
    """E.g. 'phase disorder, A = 1, B = 5, sigma = 10, r = 10, IC walker: 64 realisations'."""
    attrs = summary.attrs
    kind = re.search(r"kind=(\w+)", str(attrs.get("model", "")))
    fixed = [f"${symbol(k).strip('$')} = {fmt(attrs[k])}$" for k in ("A", "B", "sigma", "r")
             if k in attrs]
    ic = attrs.get("initial_condition")
    n = summary["n_realisations"].values
    count = f"{int(n.min())}" if n.min() == n.max() else f"{int(n.min())}-{int(n.max())}"
    head = f"{kind.group(1)} disorder" if kind else str(attrs.get("model", ""))
    return ", ".join([head, *fixed] + ([f"IC {ic}"] if ic else [])) + f": {count} realisations"
