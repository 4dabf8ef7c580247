"""Guide curves on maps, from closed forms: the trough's stability boundary r = r_c (paper
eq. 5) on (sigma, r) and (A, B) axes, and the free walker's X0 = +-sqrt(r - 1) on X0 axes.

For a multi-mode wave form the rest state's linearisation is that of eq. (3) with r replaced by
r_eff = r kappa, kappa = -W''(0) (docs/multimode.md, "Equilibria"), so its boundary is
r kappa = r_c; its free walker is the wave's own (``dataset.free_speed``). The low-memory model
(its trough's stability is eq. A1, not eq. 5) and disordered potentials (no lattice of troughs)
get no stability curve."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from ..stability import critical_r
from .dataset import PARAMS, free_speed, model_of, speed_symbol, value
from .style import ic_kind

CURVE_POINTS = 1000
STABILITY_STYLE = dict(color="k", lw=1.4, ls="-")
FREE_WALKER_STYLE = dict(color="k", lw=1.2, ls="--")   # dashed: told apart from r = r_c


def trough_r_scale(ds: xr.Dataset) -> float | None:
    """kappa with r_eff = kappa r for the trough's linear stability (eq. 5 with r_eff): 1 for
    eq. (3), -W''(0) for a clean multi-mode wave; None where eq. 5 does not apply."""
    name = str(ds.attrs.get("model", "full"))
    if name == "full":
        return 1.0
    # a multi-mode model has a spectrum; the low-memory model (eq. A1) and disordered models
    # (their ``base`` carries it, the model itself does not) have none
    spectrum = getattr(model_of(name), "spectrum", None)
    kappa = float(spectrum.curvature()) if spectrum is not None else math.nan
    return kappa if math.isfinite(kappa) and kappa > 0.0 else None


def shows_stability_curve(ds: xr.Dataset) -> bool:
    """The trough's linear stability boundary (a property of the parameters, whatever the
    start) belongs on the maps of eq. (3) and of the clean multi-mode waves: started at rest
    it bounds the stationary region (Figs. 3, 5), from a walker it shows where the stable
    state coexists with walkers (Fig. 6a, b). Not on maps of initial conditions (other axes:
    no curve)."""
    return ic_kind(ds.attrs) in ("stationary", "walker") and trough_r_scale(ds) is not None


def stability_label(ds: xr.Dataset) -> str:
    return ("linear stability, $r = r_c$" if str(ds.attrs.get("model", "full")) == "full"
            else r"linear stability, $r_{\mathrm{eff}} = r_c$")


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
    kappa = float(trough_r_scale(ds))
    lims = {x: xlim, y: ylim}
    pair = {x, y}
    if pair == {"sigma", "r"}:
        A, B = value(ds, "A"), value(ds, "B")
        if A is None or B is None:
            return None
        sigma = _grid(*lims["sigma"])
        if sigma.size == 0:
            return None
        curve = {"sigma": sigma, "r": np.asarray(critical_r(sigma, A, B), dtype=float) / kappa}
    elif pair == {"A", "B"}:
        sigma, r = value(ds, "sigma"), value(ds, "r")
        if sigma is None or r is None or not sigma > 0 or kappa * r < 1.0:
            return None
        # kappa r = r_c(sigma, A, B) = 1 + AB sigma/(sigma+1) is the hyperbola AB = c
        c = (kappa * r - 1.0) / (float(critical_r(sigma, 1.0, 1.0)) - 1.0)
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
    (line,) = ax.plot(*pts, label=stability_label(ds), gid="stability_curve",
                      **STABILITY_STYLE)
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    return line


def draw_free_walker(ax: Axes, ds: xr.Dataset, x: str, y: str) -> list[Line2D]:
    """X0 = +-u* on maps with an X0 axis (r fixed: straight lines; r swept: curves); u* the
    model's free walking speed, sqrt(r-1) for eq. (3)."""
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
        u = free_speed(ds, r)
        for s in (1.0, -1.0):
            v = s * u
            pts = (r, v) if x == "r" else (v, r)
            lines += ax.plot(*pts, gid="free_walker", **FREE_WALKER_STYLE)
            signs.append(s)
    else:
        r = value(ds, "r")
        u = float(free_speed(ds, r)) if r is not None else math.nan
        if not math.isfinite(u):
            return []
        vlim = ylim if y == "X0" else xlim
        for s in (1.0, -1.0):
            v = s * u
            if not min(vlim) <= v <= max(vlim):
                continue
            draw = ax.axhline if y == "X0" else ax.axvline
            lines.append(draw(v, gid="free_walker", **FREE_WALKER_STYLE))
            signs.append(s)
    if lines:   # the legend names the lines drawn: +-, + or - sqrt(r-1)
        sign = r"\pm" if len(set(signs)) == 2 else ("" if signs[0] > 0 else "-")
        lines[0].set_label(rf"free walker, $X_0 = {sign}{speed_symbol(ds)}$")
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    return lines


def draw_guides(ax: Axes, ds: xr.Dataset, x: str, y: str, stability_curve: bool,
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


def stability_thresholds(ds: xr.Dataset, p: str, lo: float, hi: float) -> np.ndarray:
    """Values of the swept ``p`` in [lo, hi] where r (r_eff) crosses r_c (1-D sweeps)."""
    if p not in PARAMS or not shows_stability_curve(ds):
        return np.array([])
    vals = {n: value(ds, n) for n in PARAMS if n != p}
    if any(v is None for v in vals.values()):
        return np.array([])
    grid = _grid(lo, hi, positive=p != "r")
    if grid.size == 0:
        return np.array([])
    vals[p] = grid
    kappa = float(trough_r_scale(ds))
    f = kappa * vals["r"] - np.asarray(critical_r(vals["sigma"], vals["A"], vals["B"]), dtype=float)
    f = np.broadcast_to(f, grid.shape)
    i = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    # linear interpolation of the crossing
    return grid[i] - f[i] * (grid[i + 1] - grid[i]) / (f[i + 1] - f[i])
