"""Curves of a branch store (`pilotwave continue`) drawn over a behaviour map."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.axes import Axes
from ..orbits.store import open_branches

CURVE_STYLE = {"fold-curve": ("tab:orange", "fold of cycles"),
               "pd-curve": ("tab:purple", "period doubling")}


def overlay_branches(ax: Axes, store: str | os.PathLike, x: str, y: str) -> list:
    """Draw the two-parameter curves of ``store`` whose parameters are the map's axes (x, y);
    returns the legend handles. Other curves are skipped."""
    attrs, branches, _ = open_branches(store)
    handles = []
    for br in branches:
        if br.kind not in CURVE_STYLE:
            continue
        names = (br.attrs.get("vary"), br.attrs.get("vary2"))
        if set(names) != {x, y}:
            continue
        d = {names[0]: br.data["param"], names[1]: br.data["param2"]}
        color, label = CURVE_STYLE[br.kind]
        order = np.argsort(br.data["param2"])   # the curve is traced both ways from its start
        (line,) = ax.plot(d[x][order], d[y][order], "-o", color=color, ms=3, lw=2.0, label=label,
                          mec="black", mew=0.5)
        handles.append(line)
    return handles
