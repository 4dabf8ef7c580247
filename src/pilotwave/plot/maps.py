"""Figures of a sweep Dataset: behaviour maps, |<X>| maps, class strips, bifurcation diagrams.

A sweep Dataset has one dimension per swept quantity (1 to 3 of A, B, sigma, r, x0, X0, each a
float64 coordinate), optionally ``maximum`` (the stored local maxima of X), data variables named
like ``pilotwave classify --json`` (``behavior`` int8 with CF flag attributes,
``sample_mean_velocity_run`` = the paper's <X>, ``maxima_X``, ...) and the fixed parameters,
``model`` and ``initial_condition`` as attributes. Variables with a ``chunk`` dimension are the
store's bookkeeping and are ignored.

Orientation follows the paper: (sigma, r) with sigma horizontal (Fig. 3); (A, B) with B
horizontal (Figs. 5, 6a-b, 8: "a horizontal transect at constant A"); (x0, X0) with x0
horizontal (Fig. 6c-f); (B, X0) with B horizontal (Fig. 7a-b). ``x=``/``y=`` override it.
"""

from __future__ import annotations

import math
import os
from typing import Any, Mapping

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..sweep.access import open_sweep  # noqa: F401  (re-exported: its old home)
from .style import behavior_cmap, behavior_handles, new_figure, root_figure, styled, symbol
# the dataset helpers and guide curves were defined here; their names stay importable from here
from .dataset import (EXTRA_DIMS, PARAMS, SWEPT, VELOCITY_VARIABLE, VERTICAL_RANK,  # noqa: F401
                      behavior_codes, clean, edges, fixed_text, missing_handles, orient, reduce,
                      speed, speed_label, swept_dims, value)
from .guides import (FREE_WALKER_STYLE, STABILITY_STYLE, draw_free_walker,  # noqa: F401
                     draw_guides, draw_stability_curve, shows_stability_curve,
                     stability_curve_points, stability_thresholds)


def _axes(ax: Axes | None, width: float, height: float) -> tuple[Figure, Axes]:
    if ax is not None:
        return root_figure(ax), ax
    fig = new_figure(width, height)
    return fig, fig.add_subplot()


def _outside_legend(ax: Axes, handles: list[Any]) -> None:
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0, handlelength=1.6)


# --------------------------------------------------------------------------------------------
# 2-D maps


@styled
def behavior_map(ds: xr.Dataset, x: str | None = None, y: str | None = None,
                 ax: Axes | None = None, stability_curve: bool = True, *,
                 select: Mapping[str, float] | None = None, free_walker: bool = True,
                 legend: bool = True, title: bool = True) -> Figure:
    """Categorical map of the behaviour classes in the paper's colours.

    Cells are ``pcolormesh`` cells around the coordinates (any spacing). The linear stability
    curve r = r_c (black) is overlaid on (sigma, r) and (A, B) axes for the full model started
    at rest; the free-walking speeds X0 = +-sqrt(r-1) on maps with an X0 axis (r > 1).
    A 3-D sweep shows the slice ``select={dim: value}`` (default: the first along the third).
    """
    sub, dims = reduce(ds, 2, select, keep=(x, y))
    x, y = orient(dims, x, y)
    fig, ax = _axes(ax, 6.4, 4.6)
    codes = behavior_codes(sub["behavior"].transpose(y, x))
    cmap, norm = behavior_cmap()
    ex, ey = edges(sub[x].values, x), edges(sub[y].values, y)
    mesh = ax.pcolormesh(ex, ey, codes, cmap=cmap, norm=norm, shading="flat",
                         rasterized=True)
    mesh.set_gid("behavior")
    ax.set_xlim(ex.min(), ex.max())
    ax.set_ylim(ey.min(), ey.max())
    extra = draw_guides(ax, sub, x, y, stability_curve, free_walker)
    ax.set_xlabel(symbol(x))
    ax.set_ylabel(symbol(y))
    if legend:
        _outside_legend(ax, behavior_handles(codes.compressed()) + missing_handles(codes) + extra)
    if title:
        ax.set_title(fixed_text(sub, (x, y)))
    return fig


@styled
def velocity_map(ds: xr.Dataset, x: str | None = None, y: str | None = None,
                 ax: Axes | None = None, normalise: bool = False,
                 variable: str = VELOCITY_VARIABLE, *, select: Mapping[str, float] | None = None,
                 levels: int = 20, cmap: str = "viridis", stability_curve: bool = True,
                 free_walker: bool = True, title: bool = True, colorbar: bool = True,
                 top: float | None = None) -> Figure:
    """Filled contours of |<X>| (``variable``) with a colour bar, optionally / u* (the free
    walking speed, sqrt(r-1) for eq. 3). ``top``: the colour scale's upper end (default the
    data's maximum; a shared scale for maps side by side); ``colorbar=False`` leaves the bar
    to the caller (the contour set has gid ``velocity``)."""
    sub, dims = reduce(ds, 2, select, keep=(x, y))
    x, y = orient(dims, x, y)
    fig, ax = _axes(ax, 6.4, 4.6)
    data = speed(sub, variable, normalise).transpose(y, x).values
    xc, yc = sub[x].values, sub[y].values
    finite = data[np.isfinite(data)]
    if top is None:
        top = float(finite.max()) if finite.size else 1.0
    if not top > 0:
        top = 1.0
    bounds = MaxNLocator(levels).tick_values(0.0, top)
    label = speed_label(variable, normalise, sub)
    if xc.size >= 2 and yc.size >= 2:
        art = ax.contourf(xc, yc, np.ma.masked_invalid(data), levels=bounds, cmap=cmap)
        ax.set_xlim(xc.min(), xc.max())
        ax.set_ylim(yc.min(), yc.max())
    else:  # a single row or column: contouring is undefined, show the cells
        ex, ey = edges(xc, x), edges(yc, y)
        art = ax.pcolormesh(ex, ey, np.ma.masked_invalid(data), cmap=cmap, vmin=0.0, vmax=top)
        ax.set_xlim(ex.min(), ex.max())
        ax.set_ylim(ey.min(), ey.max())
    art.set_gid("velocity")
    if colorbar:
        fig.colorbar(art, ax=ax, label=label)
    extra = draw_guides(ax, sub, x, y, stability_curve, free_walker)
    if extra:  # inside the axes: above them it collides with a long (panel-labelled) title
        ax.legend(handles=extra, loc="best", fontsize="small", frameon=True, framealpha=0.85)
    ax.set_xlabel(symbol(x))
    ax.set_ylabel(symbol(y))
    if title:
        ax.set_title(fixed_text(sub, (x, y)))
    return fig


# --------------------------------------------------------------------------------------------
# 1-D sweeps


def _one_dim(ds: xr.Dataset, x: str | None, select: Mapping[str, float] | None
             ) -> tuple[xr.Dataset, str]:
    sub, dims = reduce(ds, 1, select, keep=(x,))
    return sub, (x or dims[0])


@styled
def behavior_strip(ds: xr.Dataset, axes: tuple[Axes, Axes] | None = None, *,
                   normalise: bool = False, variable: str = VELOCITY_VARIABLE,
                   x: str | None = None, select: Mapping[str, float] | None = None,
                   stability_curve: bool = True, title: bool = True) -> Figure:
    """A 1-D sweep: the |<X>| curve above a strip coloured by class (cf. the paper's Fig. 7c).

    ``axes=(curve_ax, strip_ax)`` draws into existing axes.
    """
    sub, p = _one_dim(ds, x, select)
    if axes is None:
        fig = new_figure(6.4, 3.8)
        curve_ax, strip_ax = fig.subplots(2, 1, sharex=True, height_ratios=[1.0, 0.12])
    else:
        curve_ax, strip_ax = axes
        fig = root_figure(curve_ax)
    pc = sub[p].values.astype(float)
    ep = edges(pc, p)
    order = np.argsort(pc)
    if variable in sub:
        sp = speed(sub, variable, normalise).values
        curve_ax.plot(pc[order], sp[order], color="k", lw=1.0,
                      marker="o" if pc.size <= 60 else None, ms=2.5, gid="velocity")
        curve_ax.set_ylabel(speed_label(variable, normalise, sub))
        curve_ax.set_ylim(bottom=0.0)
    codes = behavior_codes(sub["behavior"])
    cmap, norm = behavior_cmap()
    mesh = strip_ax.pcolormesh(ep, [0.0, 1.0], codes[np.newaxis, :], cmap=cmap, norm=norm,
                               shading="flat", rasterized=True)
    mesh.set_gid("behavior")
    strip_ax.set_yticks([])
    strip_ax.set_xlim(ep.min(), ep.max())
    strip_ax.set_xlabel(symbol(p))
    curve_ax.tick_params(labelbottom=False)
    extra: list[Any] = []
    if stability_curve:
        for i, v in enumerate(stability_thresholds(sub, p, ep.min(), ep.max())):
            extra.append(curve_ax.axvline(v, color="k", ls=":", lw=1.0, gid="stability_curve",
                                          label="$r = r_c$" if i == 0 else None))
    if p == "X0":
        r = value(sub, "r")
        if r is not None and r > 1.0:
            for s in (1.0, -1.0):
                v = s * math.sqrt(r - 1.0)
                if ep.min() <= v <= ep.max():
                    extra.append(curve_ax.axvline(
                        v, color="k", ls="-", lw=1.0, gid="free_walker",
                        label=r"$\pm\sqrt{r-1}$" if not any(
                            e.get_gid() == "free_walker" for e in extra) else None))
    handles = behavior_handles(codes.compressed()) + missing_handles(codes) + [e for e in extra if e.get_label()
                                                      and not e.get_label().startswith("_")]
    _outside_legend(curve_ax, handles)
    if title:
        curve_ax.set_title(fixed_text(sub, (p,)))
    return fig


@styled
def bifurcation(ds: xr.Dataset, ax: Axes | None = None, *, x: str | None = None,
                select: Mapping[str, float] | None = None, variable: str = "maxima_X",
                markersize: float | None = None, title: bool = True) -> Figure:
    """Local maxima of X on the analysis window against the swept parameter (small dots)."""
    if variable not in ds:
        raise ValueError(f"the dataset has no {variable!r} (local maxima of X); "
                         "it is stored by sweeps with features on")
    sub, p = _one_dim(ds, x, select)
    fig, ax = _axes(ax, 6.4, 4.0)
    da = sub[variable]
    other = [d for d in da.dims if d != p]
    vals = da.transpose(p, *other).values.reshape(sub.sizes[p], -1)
    pc = np.repeat(sub[p].values.astype(float)[:, None], vals.shape[1], axis=1)
    ok = np.isfinite(vals)
    if markersize is None:   # fine dots for dense sweeps, visible ones for coarse sweeps
        markersize = 1.5 if sub.sizes[p] > 200 else 3.0
    ax.plot(pc[ok], vals[ok], ls="none", marker=".", ms=markersize, color="k", mew=0,
            gid="maxima", rasterized=True)
    ep = edges(sub[p].values, p)
    ax.set_xlim(min(sub[p].values.min(), ep.min()), max(sub[p].values.max(), ep.max()))
    ax.set_xlabel(symbol(p))
    ax.set_ylabel(r"local maxima of $X$")
    if title:
        ax.set_title(fixed_text(sub, (p,)))
    return fig


# --------------------------------------------------------------------------------------------
# dispatch (``pilotwave plot STORE --kind ...``)

KINDS = ("behavior", "velocity", "bifurcation")


def map_figure(ds: xr.Dataset | str | os.PathLike[str], kind: str = "behavior",
               **kwargs: Any) -> Figure:
    """The figure of a sweep: ``kind`` one of behavior, velocity, bifurcation.

    Two or more swept dims give a map (``behavior_map`` / ``velocity_map``); one gives the
    class strip with the |<X>| curve (``behavior_strip``) for both behavior and velocity;
    ``bifurcation`` needs (or cuts down to) one swept dim. ``ds`` may be a store path.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if isinstance(ds, (str, os.PathLike)):
        ds = open_sweep(ds)
    ds = clean(ds)
    select = kwargs.get("select") or {}
    n = len([d for d in swept_dims(ds) if d not in select])
    if n == 0:
        raise ValueError("the dataset has no swept dimension to plot")
    if kind == "bifurcation":
        kwargs.pop("normalise", None)
        if kwargs.get("variable") == VELOCITY_VARIABLE:
            kwargs.pop("variable")
        return bifurcation(ds, **kwargs)
    if n == 1:
        allowed = {"normalise", "variable", "x", "select", "stability_curve", "title"}
        return behavior_strip(ds, **{k: v for k, v in kwargs.items() if k in allowed})
    if kind == "velocity":
        return velocity_map(ds, **kwargs)
    kwargs.pop("normalise", None)
    kwargs.pop("variable", None)
    return behavior_map(ds, **kwargs)


__all__ = ["behavior_map", "behavior_strip", "bifurcation", "map_figure", "open_sweep",
           "velocity_map"]
