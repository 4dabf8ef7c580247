"""Maps of several sweeps side by side (``pilotwave plot A.zarr B.zarr --kind behavior --kind
velocity``): one column per store, one row per kind, the same axes, one class legend above
the grid and one |<X>| colour scale (a shared bar below the grid), so columns stay aligned
and colours compare across stores (e.g. two wave forms over the same (A, B) window,
docs/multimode.md)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .dataset import (VELOCITY_VARIABLE, behavior_codes, clean, fixed_text, missing_handles,
                      model_label, orient, reduce, speed, speed_label, swept_dims)
from .maps import behavior_map, velocity_map
from .style import behavior_handles, new_figure, styled

COMPARE_KINDS = ("behavior", "velocity")


def _common_axes(datasets: Sequence[xr.Dataset]) -> tuple[str, str]:
    axes = [tuple(orient(swept_dims(ds)[:2], None, None)) for ds in datasets]
    if any(len(swept_dims(ds)) != 2 for ds in datasets):
        raise ValueError("side-by-side maps need stores with exactly two swept parameters")
    if len(set(axes)) != 1:
        raise ValueError("side-by-side maps need the same two swept parameters in every store, "
                         f"got {', '.join('(' + ', '.join(a) + ')' for a in axes)}")
    return axes[0]


def _speed_top(datasets: Sequence[xr.Dataset], normalise: bool) -> float:
    tops = []
    for ds in datasets:
        v = speed(ds, VELOCITY_VARIABLE, normalise).values
        v = v[np.isfinite(v)]
        if v.size:
            tops.append(float(v.max()))
    top = max(tops) if tops else 1.0
    return top if top > 0 and math.isfinite(top) else 1.0


def _column_title(ds: xr.Dataset, axes: tuple[str, str]) -> str:
    """The model on the first line (eq. (3) named too: the columns differ by it), the fixed
    parameters and start below."""
    label = model_label(str(ds.attrs.get("model", "full"))) or "eq. (3)"
    return f"{label}\n{fixed_text(ds, axes, model=False)}"


def _speed_reference(datasets: Sequence[xr.Dataset]) -> xr.Dataset:
    """A store whose free-speed symbol names the shared bar: u* if any model is not eq. (3)."""
    return next((ds for ds in datasets if ds.attrs.get("model", "full") != "full"), datasets[0])


@styled
def compare_figure(datasets: Sequence[xr.Dataset], kinds: Sequence[str] = ("behavior",),
                   normalise: bool = False) -> Figure:
    """A grid of maps: column j is ``datasets[j]``, row i the kind ``kinds[i]`` (behavior or
    velocity). Each column is titled by its store's model and fixed parameters."""
    datasets = [clean(ds) for ds in datasets]
    if not datasets:
        raise ValueError("no store to plot")
    for kind in kinds:
        if kind not in COMPARE_KINDS:
            raise ValueError(f"side-by-side maps draw {' or '.join(COMPARE_KINDS)}, got {kind!r}")
    x, y = _common_axes(datasets)
    fig = new_figure(3.9 * len(datasets) + 0.4, 3.3 * len(kinds) + 1.0)
    grid = fig.subplots(len(kinds), len(datasets), squeeze=False, sharex=True, sharey=True)
    top = _speed_top(datasets, normalise) if "velocity" in kinds else 1.0
    handles: dict[str, object] = {}     # the guide lines, by label
    codes_drawn: list[np.ndarray] = []
    missing: dict[str, object] = {}
    velocity_art = []
    for i, kind in enumerate(kinds):
        for j, ds in enumerate(datasets):
            ax = grid[i, j]
            if kind == "behavior":
                behavior_map(ds, x, y, ax=ax, legend=False, title=False)
                codes = behavior_codes(reduce(ds, 2, keep=(x, y))[0]["behavior"])
                codes_drawn.append(codes.compressed())
                missing.update({h.get_label(): h for h in missing_handles(codes)})
            else:
                velocity_map(ds, x, y, ax=ax, normalise=normalise, title=False, colorbar=False,
                             top=top)
                velocity_art += [c for c in ax.collections if c.get_gid() == "velocity"]
            for line in ax.get_lines():
                if line.get_gid() in ("stability_curve", "free_walker") and \
                        not line.get_label().startswith("_"):
                    handles.setdefault(line.get_label(), line)
            if i == 0:
                ax.set_title(_column_title(ds, (x, y)), fontsize="medium")
            if i < len(kinds) - 1:
                ax.set_xlabel("")
            if j > 0:
                ax.set_ylabel("")
            if kind == "velocity" and ax.get_legend() is not None:
                ax.get_legend().remove()   # the guide lines are named in the figure's legend
    legend = (behavior_handles(np.concatenate(codes_drawn)) if codes_drawn else []) + \
        list(missing.values()) + list(handles.values())   # classes in the paper's order
    if legend:
        fig.legend(handles=legend, loc="outside upper center", ncols=min(len(legend), 6),
                   frameon=False)
    if velocity_art:
        row = [grid[kinds.index("velocity"), j] for j in range(len(datasets))]
        fig.colorbar(velocity_art[0], ax=row, location="bottom", shrink=0.6, aspect=40,
                     label=speed_label(VELOCITY_VARIABLE, normalise, _speed_reference(datasets)))
    return fig
