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
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from ..sweep.access import open_sweep  # noqa: F401  (re-exported: its old home)
from .style import (behavior_cmap, behavior_handles, ic_kind, new_figure, not_computed_handle,
                    param_text, root_figure, styled, symbol)
from ..analysis.classify import Behavior
from ..stability import critical_r

SWEPT = ("A", "B", "sigma", "r", "x0", "X0")
PARAMS = ("A", "B", "sigma", "r")
# the higher the rank, the more a quantity belongs on the vertical axis (see module docstring)
VERTICAL_RANK = {"X0": 5, "r": 4, "A": 3, "sigma": 2, "B": 1, "x0": 0}
EXTRA_DIMS = ("maximum",)
VELOCITY_VARIABLE = "sample_mean_velocity_run"
CURVE_POINTS = 1000

STABILITY_STYLE = dict(color="k", lw=1.4, ls="-")
FREE_WALKER_STYLE = dict(color="k", lw=1.2, ls="--")   # dashed: told apart from r = r_c


# --------------------------------------------------------------------------------------------
# dataset handling


def clean(ds: xr.Dataset) -> xr.Dataset:
    """Drop the store's bookkeeping (anything along a ``chunk`` dimension)."""
    if "chunk" in ds.dims:
        ds = ds.drop_dims("chunk")
    return ds


def swept_dims(ds: xr.Dataset) -> list[str]:
    """The swept dimensions, in storage order."""
    if "behavior" in ds:
        dims = list(ds["behavior"].dims)
    elif isinstance(ds.attrs.get("swept"), str):
        dims = ds.attrs["swept"].split()
    else:
        dims = [d for d in ds.dims if d not in EXTRA_DIMS and d != "chunk"]
    return [d for d in dims if d not in EXTRA_DIMS and d != "chunk"]


def reduce(ds: xr.Dataset, ndim: int, select: Mapping[str, float] | None = None,
           keep: tuple[str | None, ...] = ()) -> tuple[xr.Dataset, list[str]]:
    """Cut ``ds`` down to ``ndim`` swept dimensions.

    ``select`` picks the nearest coordinate value along the given dims; remaining surplus dims
    (not in ``keep``) take their first value. Returns the cut dataset and its swept dims.
    """
    ds = clean(ds)
    dims = swept_dims(ds)
    if select:
        for name, value in select.items():
            if name not in dims:
                raise ValueError(f"select: {name!r} is not a swept dimension ({', '.join(dims)})")
            if name in keep:
                raise ValueError(f"select: {name!r} is plotted on an axis, it cannot be selected")
            ds = ds.sel({name: value}, method="nearest")
        dims = [d for d in dims if d not in select]
    wanted = [k for k in keep if k is not None]
    for k in wanted:
        if k not in dims:
            raise ValueError(f"{k!r} is not a swept dimension of this dataset "
                             f"(swept: {', '.join(dims) or 'none'})")
    if len(dims) < ndim:
        raise ValueError(f"this figure needs {ndim} swept dimension(s), the dataset has "
                         f"{len(dims)} ({', '.join(dims) or 'none'})")
    if len(wanted) > ndim:
        raise ValueError(f"this figure has {ndim} axis/axes, got {', '.join(wanted)}")
    remaining = [d for d in dims if d not in wanted]
    surplus = remaining[ndim - len(wanted):]      # the trailing dims: their first slice
    for d in surplus:
        ds = ds.isel({d: 0})
    return ds, [d for d in dims if d not in surplus]


def orient(dims: list[str], x: str | None, y: str | None) -> tuple[str, str]:
    """(horizontal, vertical) dims of a 2-D map, the paper's orientation unless given."""
    if x is not None and y is not None:
        if x == y:
            raise ValueError("x and y must be different dimensions")
        return x, y
    if x is not None:
        return x, next(d for d in dims if d != x)
    if y is not None:
        return next(d for d in dims if d != y), y
    a, b = dims[:2]
    return (a, b) if VERTICAL_RANK.get(b, -1) >= VERTICAL_RANK.get(a, -1) else (b, a)


def value(ds: xr.Dataset, name: str) -> float | None:
    """A fixed quantity: a scalar coordinate (after ``select``) or an attribute; else None."""
    if name in ds.coords and ds[name].ndim == 0:
        return float(ds[name])
    v = ds.attrs.get(name)
    if v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


NONNEGATIVE = ("A", "B", "sigma", "r")


def edges(c: np.ndarray, name: str | None = None) -> np.ndarray:
    """Cell edges around coordinate values (midpoints; the ends mirrored; any spacing).

    For a quantity that cannot be negative (A, B, sigma, r) the outer edges stop at 0.
    """
    c = np.asarray(c, dtype=float)
    if c.size == 1:
        half = 0.5 if c[0] == 0 else 0.05 * abs(c[0])
        e = np.array([c[0] - half, c[0] + half])
    else:
        mid = 0.5 * (c[:-1] + c[1:])
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    if name in NONNEGATIVE and np.all(c >= 0):
        e = np.maximum(e, 0.0)
    return e


def fixed_text(ds: xr.Dataset, axes: tuple[str, ...]) -> str:
    """Title: the fixed parameters, the model and the initial condition."""
    vals = {n: value(ds, n) for n in SWEPT if n not in axes}
    text = param_text({k: v for k, v in vals.items() if v is not None},
                      names=("A", "B", "sigma", "r", "x0", "X0"))
    ic = ic_kind(ds.attrs)
    parts = [text] if text else []
    if ic:
        parts.append(f"IC {ic}")
    if ds.attrs.get("model") == "lowmemory":
        parts.append("low-memory model")
    return "; ".join(parts)


def behavior_codes(da: xr.DataArray) -> np.ma.MaskedArray:
    """Class codes as a float masked array; unknown codes (uncomputed cells) masked."""
    vals = np.asarray(da.values, dtype=float)
    flags = da.attrs.get("flag_values")
    allowed = np.asarray(flags if flags is not None else [b.value for b in Behavior], dtype=float)
    return np.ma.masked_array(vals, mask=~np.isin(vals, allowed))


def missing_handles(codes: np.ma.MaskedArray) -> list[Any]:
    """The "not computed" legend entry when some cells have no class yet."""
    return [not_computed_handle()] if np.ma.getmaskarray(codes).any() else []


def speed(ds: xr.Dataset, variable: str, normalise: bool) -> xr.DataArray:
    """|variable|, divided by the free-walking speed sqrt(r-1) when ``normalise``."""
    if variable not in ds:
        raise ValueError(f"the dataset has no variable {variable!r}")
    out = abs(ds[variable].astype(float))
    if normalise:
        if "r" in out.dims:
            r = ds["r"]
        else:
            r = value(ds, "r")
            if r is None:
                raise ValueError("normalise=True needs r (a fixed attribute or a swept dim)")
        free = np.sqrt(xr.where(r > 1.0, r - 1.0, np.nan)) if isinstance(r, xr.DataArray) \
            else (math.sqrt(r - 1.0) if r > 1.0 else math.nan)
        if not isinstance(free, xr.DataArray) and not math.isfinite(free):
            raise ValueError(f"normalise=True needs r > 1 (free walking speed sqrt(r-1)); r = {r:g}")
        out = out / free
    return out


def speed_label(variable: str, normalise: bool) -> str:
    if variable.startswith("sample_mean_velocity"):
        base = r"|\langle X \rangle|"
    else:
        escaped = variable.replace("_", r"\_")
        base = rf"|\mathrm{{{escaped}}}|"
    return f"${base}/\\sqrt{{r-1}}$" if normalise else f"${base}$"


# --------------------------------------------------------------------------------------------
# overlays


def shows_stability_curve(ds: xr.Dataset) -> bool:
    """The trough's linear stability boundary (a property of the parameters, whatever the
    start) belongs on the full model's maps: started at rest it bounds the stationary
    region (Figs. 3, 5), from a walker it shows where the stable state coexists with
    walkers (Fig. 6a, b). Not on maps of initial conditions (other axes: no curve)."""
    return ds.attrs.get("model", "full") == "full" and ic_kind(ds.attrs) in ("stationary", "walker")


def _grid(lo: float, hi: float, positive: bool = True) -> np.ndarray:
    lo, hi = min(lo, hi), max(lo, hi)
    if positive:
        lo = max(lo, 1e-9 * max(abs(hi), 1.0))
    if not hi > lo:
        return np.array([])
    return np.linspace(lo, hi, CURVE_POINTS)


def stability_curve_points(ds: xr.Dataset, x: str, y: str,
                           xlim: tuple[float, float], ylim: tuple[float, float]
                           ) -> tuple[np.ndarray, np.ndarray] | None:
    """Points (x, y) of r = r_c (paper eq. 5) on (sigma, r) or (A, B) axes, else None."""
    if not shows_stability_curve(ds):
        return None
    lims = {x: xlim, y: ylim}
    pair = {x, y}
    if pair == {"sigma", "r"}:
        A, B = value(ds, "A"), value(ds, "B")
        if A is None or B is None:
            return None
        sigma = _grid(*lims["sigma"])
        if sigma.size == 0:
            return None
        curve = {"sigma": sigma, "r": np.asarray(critical_r(sigma, A, B), dtype=float)}
    elif pair == {"A", "B"}:
        sigma, r = value(ds, "sigma"), value(ds, "r")
        if sigma is None or r is None or not sigma > 0 or r < 1.0:
            return None
        # r = r_c(sigma, A, B) = 1 + AB sigma/(sigma+1) is the hyperbola AB = c
        c = (r - 1.0) / (float(critical_r(sigma, 1.0, 1.0)) - 1.0)
        B = _grid(*lims["B"])
        if B.size == 0:
            return None
        curve = {"B": B, "A": c / B}
    else:
        return None
    return curve[x], curve[y]


def draw_stability_curve(ax: Axes, ds: xr.Dataset, x: str, y: str) -> Line2D | None:
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    pts = stability_curve_points(ds, x, y, xlim, ylim)
    if pts is None:
        return None
    px, py = pts
    visible = ((px >= min(xlim)) & (px <= max(xlim)) & (py >= min(ylim)) & (py <= max(ylim)))
    if not visible.any():   # e.g. the hyperbola AB = c lies beyond the plotted (A, B) range
        return None
    (line,) = ax.plot(*pts, label="linear stability, $r = r_c$", gid="stability_curve",
                      **STABILITY_STYLE)
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    return line


def draw_free_walker(ax: Axes, ds: xr.Dataset, x: str, y: str) -> list[Line2D]:
    """X0 = +-sqrt(r-1) on maps with an X0 axis (r fixed: straight lines; r swept: curves)."""
    if "X0" not in (x, y):
        return []
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    other = y if x == "X0" else x
    lines: list[Line2D] = []
    signs: list[float] = []
    if other == "r":
        rlim = xlim if x == "r" else ylim
        r = _grid(max(min(rlim), 1.0), max(rlim))
        if r.size == 0:
            return []
        for s in (1.0, -1.0):
            v = s * np.sqrt(r - 1.0)
            pts = (r, v) if x == "r" else (v, r)
            lines += ax.plot(*pts, gid="free_walker", **FREE_WALKER_STYLE)
            signs.append(s)
    else:
        r = value(ds, "r")
        if r is None or not r > 1.0:
            return []
        vlim = ylim if y == "X0" else xlim
        for s in (1.0, -1.0):
            v = s * math.sqrt(r - 1.0)
            if not min(vlim) <= v <= max(vlim):
                continue
            draw = ax.axhline if y == "X0" else ax.axvline
            lines.append(draw(v, gid="free_walker", **FREE_WALKER_STYLE))
            signs.append(s)
    if lines:   # the legend names the lines drawn: +-, + or - sqrt(r-1)
        sign = r"\pm" if len(set(signs)) == 2 else ("" if signs[0] > 0 else "-")
        lines[0].set_label(rf"free walker, $X_0 = {sign}\sqrt{{r-1}}$")
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    return lines


def _overlays(ax: Axes, ds: xr.Dataset, x: str, y: str, stability_curve: bool,
              free_walker: bool) -> list[Line2D]:
    drawn: list[Line2D] = []
    if stability_curve:
        line = draw_stability_curve(ax, ds, x, y)
        if line is not None:
            drawn.append(line)
    if free_walker:
        walker = draw_free_walker(ax, ds, x, y)
        drawn += walker[:1]
    return drawn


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
    extra = _overlays(ax, sub, x, y, stability_curve, free_walker)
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
                 free_walker: bool = True, title: bool = True) -> Figure:
    """Filled contours of |<X>| (``variable``) with a colour bar, optionally / sqrt(r-1)."""
    sub, dims = reduce(ds, 2, select, keep=(x, y))
    x, y = orient(dims, x, y)
    fig, ax = _axes(ax, 6.4, 4.6)
    data = speed(sub, variable, normalise).transpose(y, x).values
    xc, yc = sub[x].values, sub[y].values
    finite = data[np.isfinite(data)]
    top = float(finite.max()) if finite.size else 1.0
    if not top > 0:
        top = 1.0
    bounds = MaxNLocator(levels).tick_values(0.0, top)
    label = speed_label(variable, normalise)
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
    fig.colorbar(art, ax=ax, label=label)
    extra = _overlays(ax, sub, x, y, stability_curve, free_walker)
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


def stability_thresholds(ds: xr.Dataset, p: str, lo: float, hi: float) -> np.ndarray:
    """Values of the swept ``p`` in [lo, hi] where r crosses r_c (1-D sweeps)."""
    if p not in PARAMS or not shows_stability_curve(ds):
        return np.array([])
    vals = {n: value(ds, n) for n in PARAMS if n != p}
    if any(v is None for v in vals.values()):
        return np.array([])
    grid = _grid(lo, hi, positive=p != "r")
    if grid.size == 0:
        return np.array([])
    vals[p] = grid
    f = vals["r"] - np.asarray(critical_r(vals["sigma"], vals["A"], vals["B"]), dtype=float)
    f = np.broadcast_to(f, grid.shape)
    i = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    # linear interpolation of the crossing
    return grid[i] - f[i] * (grid[i + 1] - grid[i]) / (f[i + 1] - f[i])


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
        curve_ax.set_ylabel(speed_label(variable, normalise))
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
