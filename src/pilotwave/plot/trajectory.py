"""Figures of one trajectory (the Dataset of ``pilotwave.simulation.simulate``).

Paper style (Figs. 3d-f, 4, 7d-e): time on the horizontal axis, the particle position x_d
vertical, the maxima of the potential U = (A/B) cos(Bx), x = 2 k pi/B, as thin black horizontal
lines; velocity series with their mean dashed; (X, Y, Z) phase portraits in 3-D.

Long series are decimated for drawing (``decimate``): per bucket of consecutive samples the
first sample and the minimum and maximum of every plotted component are kept, so the envelope
and every extremum survive while at most ``MAX_POINTS`` points reach the renderer.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .style import new_figure, param_text, root_figure, styled

MAX_POINTS = 20_000       # points handed to matplotlib per line
LINES_PER_INCH = 18       # denser maxima lines would merge into a grey block
TRAJECTORY_COLOR = "#1f4fd6"
LINE_WIDTH = 0.8

TRange = Sequence[float | None] | None


# --------------------------------------------------------------------------------------------
# helpers


def decimate(*ys: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """Sorted sample indices, at most about ``max_points``, that keep the extrema of each ``ys``.

    Per bucket of consecutive samples: the first index and the argmin and argmax of every
    series. NaNs are ignored (a bucket of NaNs keeps its first index, a gap in the line).
    """
    n = len(ys[0])
    if n <= max_points:
        return np.arange(n)
    per_bucket = 1 + 2 * len(ys)
    n_buckets = max(1, (max_points - 1) // per_bucket)
    size = math.ceil(n / n_buckets)
    n_buckets = math.ceil(n / size)
    total = n_buckets * size
    starts = np.arange(n_buckets) * size
    keep = [starts, np.array([n - 1])]
    for y in ys:
        y = np.asarray(y, dtype=float)
        pad = np.full(total - n, np.nan)
        yy = np.concatenate([y, pad]).reshape(n_buckets, size)
        lo = np.where(np.isnan(yy), np.inf, yy).argmin(axis=1)
        hi = np.where(np.isnan(yy), -np.inf, yy).argmax(axis=1)
        keep += [starts + lo, starts + hi]
    idx = np.unique(np.concatenate(keep))
    return idx[idx < n]


def window(ds: xr.Dataset, t_range: TRange) -> xr.Dataset:
    """The samples with ``t_range[0] <= time <= t_range[1]`` (None: open end)."""
    if t_range is None:
        return ds
    if len(t_range) != 2:
        raise ValueError(f"t_range must be (t_start, t_stop), got {t_range!r}")
    lo, hi = t_range
    out = ds.sel(time=slice(lo, hi))
    if out.sizes["time"] == 0:
        raise ValueError(f"no samples in t_range {t_range!r} (time runs from "
                         f"{float(ds.time[0]):g} to {float(ds.time[-1]):g})")
    return out


def velocity_name(ds: xr.Dataset) -> str:
    for name in ("X", "v"):
        if name in ds:
            return name
    raise ValueError("the dataset has no velocity variable (X for the full model, v for the "
                     "low-memory model)")


def potential(ds: xr.Dataset) -> tuple[float, float]:
    """(A, B) from the attributes (NaN when absent)."""
    return (float(ds.attrs.get("A", math.nan)), float(ds.attrs.get("B", math.nan)))


def _axes(ax: Axes | None, width: float, height: float, **kw: Any) -> tuple[Figure, Axes]:
    if ax is not None:
        return root_figure(ax), ax
    fig = new_figure(width, height)
    return fig, fig.add_subplot(**kw)


def _title(ds: xr.Dataset) -> str:
    text = param_text(ds.attrs)
    model = ds.attrs.get("model")
    if model == "lowmemory":
        text += " (low-memory model)"
    return text


def auto_max_lines(ax: Axes) -> int:
    """How many horizontal lines the axes can show apart (LINES_PER_INCH of its height)."""
    fig = root_figure(ax)
    height = ax.get_position().height * fig.get_figheight()
    return max(8, int(LINES_PER_INCH * height))


def draw_potential_maxima(ax: Axes, B: float, lo: float, hi: float,
                          max_lines: int | None = None) -> int:
    """Thin dashed black lines at the maxima x = 2 k pi/B inside [lo, hi]; returns how many.

    None are drawn when more than ``max_lines`` (default: ``auto_max_lines``) would show.
    """
    if not (math.isfinite(B) and B > 0.0 and math.isfinite(lo) and math.isfinite(hi)):
        return 0
    lam = 2.0 * math.pi / B
    edge = 0.005 * (hi - lo)          # a line on the frame would look like a doubled spine
    k = np.arange(math.ceil((lo + edge) / lam), math.floor((hi - edge) / lam) + 1)
    if max_lines is None:
        max_lines = auto_max_lines(ax)
    if k.size == 0 or k.size > max_lines:
        return 0
    # black and dashed: a thin solid line beside a blue trajectory reads as a second blue
    lines = ax.hlines(k * lam, 0.0, 1.0, transform=ax.get_yaxis_transform(), colors="k",
                      linewidths=0.7, linestyles=(0, (4, 3)), zorder=1)
    lines.set_gid("potential_maxima")
    return int(k.size)


# --------------------------------------------------------------------------------------------
# single panels


@styled
def space_time(ds: xr.Dataset, ax: Axes | None = None, t_range: TRange = None, *,
               potential_lines: bool = True, max_lines: int | None = None,
               color: str = TRAJECTORY_COLOR) -> Figure:
    """x_d(t): time horizontal, position vertical, potential maxima as thin black lines.

    The lines (x = 2 k pi/B, the maxima of U = (A/B) cos(Bx)) are drawn when A > 0 and at most
    ``max_lines`` of them fall in the visible range (default: about 18 per inch of axes height;
    a long runaway walker crosses thousands, which would paint the axes grey).
    """
    fig, ax = _axes(ax, 6.0, 3.2)
    sel = window(ds, t_range)
    t = sel["time"].values
    x = sel["x"].values
    idx = decimate(x)
    ax.plot(t[idx], x[idx], color=color, lw=LINE_WIDTH, zorder=2)
    ax.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1.0)

    A, B = potential(ds)
    lam = 2.0 * math.pi / B if (math.isfinite(B) and B > 0) else 2.0 * math.pi
    finite = x[np.isfinite(x)]
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        half = max(1.05 * half, 0.6 * lam)   # a particle at rest still shows its two maxima
        ax.set_ylim(mid - half, mid + half)
    if potential_lines and math.isfinite(A) and A > 0.0:
        draw_potential_maxima(ax, B, *ax.get_ylim(), max_lines=max_lines)
    ax.set_xlabel("$t$")
    ax.set_ylabel("$x_d$")
    return fig


@styled
def velocity_series(ds: xr.Dataset, ax: Axes | None = None, t_range: TRange = None, *,
                    color: str = TRAJECTORY_COLOR) -> Figure:
    """X(t) (``v`` for the low-memory model) with its mean over the shown samples dashed."""
    fig, ax = _axes(ax, 6.0, 2.6)
    name = velocity_name(ds)
    sel = window(ds, t_range)
    t = sel["time"].values
    v = sel[name].values
    idx = decimate(v)
    ax.plot(t[idx], v[idx], color=color, lw=LINE_WIDTH)
    mean = float(np.nanmean(v)) if np.isfinite(v).any() else math.nan
    if math.isfinite(mean):
        line = ax.axhline(mean, color="k", ls="--", lw=1.0,
                          label=rf"$\langle {name} \rangle = {mean:.4g}$")
        line.set_gid("mean_velocity")
        ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.1,
                  handlelength=2.0)
    ax.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1.0)
    ax.set_xlabel("$t$")
    ax.set_ylabel(f"${name}$")
    return fig


def _is_3d(ax: Axes) -> bool:
    return getattr(ax, "name", "") == "3d"


@styled
def phase_space(ds: xr.Dataset, ax: Axes | None = None, t_range: TRange = None, *,
                color: str = TRAJECTORY_COLOR) -> Figure:
    """(X, Y, Z) as a 3-D line; for the low-memory model (x mod 2 pi/B, v) in 2-D.

    A given ``ax`` must be a 3-D axes (``projection="3d"``) for the full model.
    """
    sel = window(ds, t_range)
    full = all(v in ds for v in ("X", "Y", "Z"))
    if full:
        if ax is not None and not _is_3d(ax):
            raise ValueError("phase_space of the full model needs a 3-D axes "
                             "(fig.add_subplot(projection='3d'))")
        fig, ax = _axes(ax, 4.8, 4.4, projection="3d")
        X, Y, Z = (sel[v].values for v in ("X", "Y", "Z"))
        idx = decimate(X, Y, Z)
        ax.plot(X[idx], Y[idx], Z[idx], color=color, lw=0.6)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(5))
        ax.set_xlabel("$X$")
        ax.set_ylabel("$Y$")
        ax.set_zlabel("$Z$")
        ax.set_box_aspect(None, zoom=0.85)   # room for the z label
        return fig

    # low-memory model (or any model without Y, Z): position in one period of the potential
    fig, ax = _axes(ax, 4.8, 3.6)
    name = velocity_name(ds)
    x = sel["x"].values
    v = sel[name].values
    _, B = potential(ds)
    if math.isfinite(B) and B > 0:
        lam = 2.0 * math.pi / B
        xm = np.mod(x, lam)
        idx = decimate(xm, v)
        xs, vs = xm[idx], v[idx].astype(float)
        jumps = np.flatnonzero(np.abs(np.diff(xs)) > 0.5 * lam)
        xs = np.insert(xs, jumps + 1, np.nan)
        vs = np.insert(vs, jumps + 1, np.nan)
        ax.plot(xs, vs, color=color, lw=0.6)
        ax.set_xlim(0.0, lam)
        ax.set_xlabel(r"$x_d \;\mathrm{mod}\; 2\pi/B$")
    else:
        idx = decimate(x, v)
        ax.plot(x[idx], v[idx], color=color, lw=0.6)
        ax.set_xlabel("$x_d$")
    ax.set_ylabel(f"${name}$")
    return fig


# --------------------------------------------------------------------------------------------
# combined panels


SHOWN_WINDOW = 50.0   # time units ``trajectory_panel`` shows by default (the end of the run)


@styled
def trajectory_panel(ds: xr.Dataset, t_range: TRange = None) -> Figure:
    """``pilotwave simulate --plot``: a strip of x_d over the whole run with the shown window
    shaded, above the space-time plot and the velocity series of that window (``t_range``,
    default the last ``SHOWN_WINDOW`` time units: a whole 0-2000 run at this size is a solid
    band)."""
    t = ds["time"].values
    if t_range is None:
        t_range = (max(float(t[0]), float(t[-1]) - SHOWN_WINDOW), float(t[-1]))
    fig = new_figure(7.0, 6.0)
    over, top, bottom = fig.subplots(3, 1, height_ratios=[0.55, 1.4, 1.0])
    bottom.sharex(top)
    idx = decimate(ds["x"].values)
    over.plot(t[idx], ds["x"].values[idx], color=TRAJECTORY_COLOR, lw=LINE_WIDTH)
    over.axvspan(*t_range, color="0.5", alpha=0.25, lw=0, gid="shown_window")
    over.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1.0)
    over.set_ylabel("$x_d$")
    over.set_title(f"whole run; below: $t$ in [{t_range[0]:g}, {t_range[1]:g}] (shaded)",
                   fontsize=9, loc="left")
    over.set_gid("overview")
    space_time(ds, ax=top, t_range=t_range)
    velocity_series(ds, ax=bottom, t_range=t_range)
    top.set_xlabel("")
    top.tick_params(labelbottom=False)
    fig.suptitle(_title(ds))
    return fig


def _emptiest_corner(ax: Axes, t: np.ndarray, x: np.ndarray,
                     size: tuple[float, float]) -> list[float]:
    """Inset bounds (axes fraction) in the corner that covers the fewest trajectory points."""
    (t0, t1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ft = (t - t0) / (t1 - t0)
    fy = (x - y0) / (y1 - y0)
    w, h = size
    m, ml, mb = 0.03, 0.08, 0.09   # left/bottom margins leave room for the inset's tick labels
    candidates = [[1 - m - w, 1 - m - h], [ml, 1 - m - h], [1 - m - w, mb], [ml, mb]]
    best, best_count = candidates[0], None
    for cx, cy in candidates:
        inside = (ft >= cx) & (ft <= cx + w) & (fy >= cy) & (fy <= cy + h)
        count = int(inside.sum())
        if best_count is None or count < best_count:
            best, best_count = [cx, cy], count
    return [best[0], best[1], w, h]


@styled
def intricate_panel(ds: xr.Dataset, inset: TRange = None, t_range: TRange = None) -> Figure:
    """The paper's Fig. 4 layout: space-time plot and phase portrait side by side.

    ``inset=(t0, t1)`` adds a small-scale view of that time range inside the space-time plot,
    placed in the emptiest corner, with the zoomed region marked.
    """
    full = all(v in ds for v in ("X", "Y", "Z"))
    fig = new_figure(10.0, 4.0)
    gs = fig.add_gridspec(1, 2, width_ratios=[1.5, 1.0])
    left = fig.add_subplot(gs[0, 0])
    right = fig.add_subplot(gs[0, 1], projection="3d" if full else None)
    space_time(ds, ax=left, t_range=t_range)
    phase_space(ds, ax=right, t_range=t_range)
    if inset is not None:
        sel = window(window(ds, t_range), inset)
        main = window(ds, t_range)
        bounds = _emptiest_corner(left, main["time"].values, main["x"].values, (0.36, 0.36))
        iax = left.inset_axes(bounds)
        space_time(ds, ax=iax, t_range=(float(sel.time[0]), float(sel.time[-1])))
        iax.set_xlabel("")
        iax.set_ylabel("")
        iax.tick_params(labelsize=7, length=2, pad=1)
        iax.xaxis.set_major_locator(MaxNLocator(3))
        iax.yaxis.set_major_locator(MaxNLocator(3))
        iax.set_gid("inset")
        left.indicate_inset_zoom(iax, edgecolor="0.35", alpha=0.8)
    fig.suptitle(_title(ds))
    return fig

