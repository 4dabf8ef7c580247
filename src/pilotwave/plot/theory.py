"""Figures that need no integration: the stability summary (Fig. 2) and the schematic (Fig. 1).

Stability of the stationary states x = k pi/B (paper Sec. III). The nontrivial factor of the
characteristic polynomial (eq. 4) is the cubic

    lambda^3 + (sigma+1) lambda^2 + sigma (1 - r - (-1)^k AB) lambda - (-1)^k AB sigma,

whose discriminant (odd k: alpha_1 = sigma+1, alpha_2 = sigma (1-r+AB), alpha_3 = AB sigma)

    Delta = a1^2 a2^2 - 4 a2^3 - 4 a1^3 a3 - 27 a3^2 + 18 a1 a2 a3

is negative for one real root and a complex pair, positive for three real roots. Both come
from ``pilotwave.stability`` (``stability_map``, ``discriminant_map``), for whole grids at once.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..analysis.classify import COLORS, Behavior
from ..model.full import wave_field
from ..stability import discriminant_map, stability_map
from .style import fmt, new_figure, param_text, root_figure, styled
from ..stability import critical_r

# regions of the odd-k (trough) panel: (label, colour)
REGIONS = (
    ("stable, three real eigenvalues ($\\Delta > 0$)", "#9ec5f4"),
    ("stable, complex pair ($\\Delta < 0$)", "#d3e5fb"),
    ("unstable, complex pair ($\\Delta < 0$)", "#fbd3d0"),
    ("unstable, real eigenvalues ($\\Delta > 0$)", "#f4a29b"),
)
CURVE_STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))


def odd_k_regions(sigma: np.ndarray, r: np.ndarray, AB: float) -> np.ndarray:
    """Region codes 0..3 of ``REGIONS`` on the grid sigma x r (shape (len(r), len(sigma)))."""
    S, R = np.meshgrid(sigma, r)
    delta = discriminant_map(S, R, AB, 1.0, k=1)
    unstable = stability_map(S, R, AB, 1.0, k=1) > 0.0
    real = delta > 0.0
    return np.where(unstable, np.where(real, 3, 2), np.where(real, 0, 1)).astype(float)


def _centres_to_edges(c: np.ndarray) -> np.ndarray:
    mid = 0.5 * (c[:-1] + c[1:])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


@styled
def stability_summary(ab_values: Sequence[float] = (0.5, 2.5, 5, 10), sigma_max: float = 40.0,
                      r_max: float | None = None, *, shade_ab: float | None = None,
                      resolution: int = 300) -> Figure:
    """Fig. 2: linear stability of the stationary states in the (sigma, r) plane.

    (a) odd k (troughs): the regions for AB = ``shade_ab`` (default: the second of
    ``ab_values``), told apart by the sign of max Re(lambda) and of the discriminant Delta,
    the line r = 1 + AB where Descartes' count changes, and the Hopf curves
    r_c = 1 + AB sigma/(sigma+1) (eq. 5) for every AB in ``ab_values``.
    (b) even k (peaks): max Re(lambda) for the same AB; it is positive everywhere.
    """
    ab_values = [float(v) for v in ab_values]
    if not ab_values or any(not (math.isfinite(v) and v > 0) for v in ab_values):
        raise ValueError(f"ab_values must be positive numbers, got {ab_values!r}")
    if not (math.isfinite(sigma_max) and sigma_max > 0):
        raise ValueError(f"sigma_max must be > 0, got {sigma_max!r}")
    ab = float(shade_ab) if shade_ab is not None else ab_values[min(1, len(ab_values) - 1)]
    if r_max is None:
        r_max = 1.25 * (1.0 + max(ab_values))
    sigma = np.linspace(sigma_max / resolution, sigma_max, resolution)
    r = np.linspace(0.0, r_max, resolution)
    es, er = _centres_to_edges(sigma), _centres_to_edges(r)
    es[0], er[0] = max(es[0], 0.0), max(er[0], 0.0)

    fig = new_figure(10.0, 4.4)
    ax_odd, ax_even = fig.subplots(1, 2)

    # (a) odd k
    regions = odd_k_regions(sigma, r, ab)
    cmap = ListedColormap([c for _, c in REGIONS])
    norm = BoundaryNorm(np.arange(-0.5, len(REGIONS)), cmap.N)
    mesh = ax_odd.pcolormesh(es, er, regions, cmap=cmap, norm=norm, shading="flat",
                             rasterized=True)
    mesh.set_gid("regions")
    dense = np.linspace(sigma_max / (10 * resolution), sigma_max, 1000)
    handles: list[Any] = [Patch(facecolor=c, label=l) for l, c in REGIONS
                          if np.any(regions == REGIONS.index((l, c)))]
    for i, v in enumerate(ab_values):
        (line,) = ax_odd.plot(dense, critical_r(dense, v, 1.0), color="k",
                              lw=1.8 if v == ab else 1.0, ls=CURVE_STYLES[i % len(CURVE_STYLES)],
                              label=f"$r_c$, $AB = {fmt(v)}$", gid="critical_r")
        handles.append(line)
    (desc,) = ax_odd.plot([0, sigma_max], [1 + ab, 1 + ab], color="0.3", lw=0.8,
                          ls=(0, (2, 2)), label=f"$r = 1 + AB$ ($AB = {fmt(ab)}$)",
                          gid="descartes")
    handles.append(desc)
    ax_odd.set_xlim(0.0, sigma_max)
    ax_odd.set_ylim(0.0, r_max)
    ax_odd.set_xlabel(r"$\sigma$")
    ax_odd.set_ylabel("$r$")
    ax_odd.set_title(f"(a) odd $k$ (troughs), regions for $AB = {fmt(ab)}$")

    # (b) even k
    S, R = np.meshgrid(sigma, r)
    growth = stability_map(S, R, ab, 1.0, k=0)
    low = float(growth.min())
    im = ax_even.pcolormesh(es, er, growth, cmap="Reds", vmin=0.0, shading="flat",
                            rasterized=True)
    im.set_gid("even_growth")
    fig.colorbar(im, ax=ax_even, label=r"max Re$(\lambda)$")
    verdict = ("unstable everywhere" if low > 0 else "NOT unstable everywhere")
    ax_even.text(0.97, 0.05, f"{verdict}:\nmin of max Re$(\\lambda)$ = {low:.2g}",
                 transform=ax_even.transAxes, ha="right", va="bottom", fontsize=9,
                 bbox=dict(boxstyle="round", fc="white", ec="0.6", alpha=0.9))
    ax_even.set_xlim(0.0, sigma_max)
    ax_even.set_ylim(0.0, r_max)
    ax_even.set_xlabel(r"$\sigma$")
    ax_even.set_ylabel("$r$")
    ax_even.set_title(f"(b) even $k$ (peaks), $AB = {fmt(ab)}$")

    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    return fig


# --------------------------------------------------------------------------------------------
# Fig. 1


def _params(params: Any) -> dict[str, float]:
    if isinstance(params, Mapping):
        d = dict(params)
    elif hasattr(params, "as_dict"):
        d = params.as_dict()
    else:
        raise TypeError("params must be a pilotwave.model.Params or a mapping with "
                        "sigma, r, A, B")
    missing = [n for n in ("sigma", "r", "A", "B") if n not in d]
    if missing:
        raise ValueError(f"params lacks {', '.join(missing)}")
    return {n: float(d[n]) for n in ("sigma", "r", "A", "B")}


def _draw_potential(ax: Axes, x: np.ndarray, A: float, B: float,
                    hmax: float) -> tuple[float, float, np.ndarray, float]:
    """U(x) = (A/B) cos(Bx) in a band below the wave, scaled to a fixed height: (the band's
    level, its half-height, U, the scale of U)."""
    band = -(hmax + 1.0)
    amp = 0.5 * hmax
    U = (A / B) * np.cos(B * x) if B > 0 else np.zeros_like(x)
    scale = amp / (A / B) if (B > 0 and A > 0) else 0.0
    ax.plot(x, band + scale * U, color=COLORS[Behavior.back_and_forth], lw=1.6, gid="potential")
    ax.text(x[0], band + amp * 1.25, r"$U(x) = (A/B)\cos(Bx)$", color=COLORS[Behavior.back_and_forth],
            fontsize=9, va="bottom")
    return band, amp, U, scale


def _draw_forces(ax: Axes, x_d: float, forces: list[tuple[str, float, float]],
                 half_width: float, A: float) -> None:
    """An arrow per (label, force, height) from the particle, its length proportional to the
    force (relative to the largest, never to a round-off-sized one; a minimum length keeps a
    small force visible); a force at round-off level (e.g. at rest) is written, not drawn."""
    scale = max(max(abs(f) for _, f, _ in forces), A, 1.0)
    for label, f, y in forces:
        if abs(f) <= 1e-9 * scale:   # no force (e.g. at rest): no arrow
            ax.text(x_d + 0.03 * half_width, y, f"{label} $\\approx$ 0", ha="left",
                    va="center", fontsize=8.5)
            continue
        length = max(0.35 * half_width * abs(f) / scale, 0.08 * half_width)
        sign = 1.0 if f > 0 else -1.0
        ax.annotate("", xy=(x_d + sign * length, y), xytext=(x_d, y),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.2))
        ax.text(x_d + sign * (length + 0.03 * half_width), y, f"{label} = {f:.3g}",
                ha="left" if sign > 0 else "right", va="center", fontsize=8.5)


@styled
def schematic(state: Sequence[float], params: Any, ax: Axes | None = None, *,
              half_width: float | None = None) -> Figure:
    """Fig. 1: the particle (blue dot) at x_d on its wave field h(x) (blue filled), above the
    sinusoidal potential U(x) = (A/B) cos(Bx) (red), with the three horizontal forces.

    ``state`` is a full-model state (x_d, X, Y, Z). The forces on the particle are the wave
    force -r dh/dx at x_d (= Y), the drag -X and the potential force A sin(B x_d); arrow
    lengths are proportional to them (with a minimum length so a small force stays visible;
    a force at round-off level, e.g. at rest, gets no arrow).
    The potential is drawn in its own band below the wave, scaled to a fixed height.
    """
    p = _params(params)
    if len(state) < 4:
        raise ValueError("state must be a full-model state (x_d, X, Y, Z)")
    x_d, X, Y, Z = (float(v) for v in state[:4])
    A, B, r = p["A"], p["B"], p["r"]
    if ax is None:
        fig = new_figure(7.0, 4.0)
        ax = fig.add_subplot()
    else:
        fig = root_figure(ax)
    if half_width is None:
        half_width = max(2.0 * math.pi, 2.0 * math.pi / B if B > 0 else 0.0)
    x = np.linspace(x_d - half_width, x_d + half_width, 1200)

    h = wave_field(x, state, r)
    hmax = max(float(np.abs(h).max()), 0.2)
    wave_color = COLORS[Behavior.stationary]
    ax.fill_between(x, 0.0, h, color=wave_color, alpha=0.35, lw=0, gid="wave_field")
    ax.plot(x, h, color=wave_color, lw=1.0)
    ax.axhline(0.0, color="0.6", lw=0.5)

    band, amp, U, scale = _draw_potential(ax, x, A, B, hmax)
    ax.text(x[0], hmax * 1.05, r"$h(x,t)$", color=wave_color, fontsize=9, va="bottom")

    # the particle
    h_d = float(wave_field(np.array([x_d]), state, r)[0])
    y_p = h_d + 0.12 * hmax
    ax.plot([x_d], [y_p], "o", color=wave_color, ms=10, mec="k", mew=0.8, zorder=5,
            gid="particle")
    ax.plot([x_d, x_d], [band - amp * 1.1, y_p], color="0.4", lw=0.6, ls=":")
    ax.plot([x_d], [band + scale * float(U[np.argmin(np.abs(x - x_d))])], "o", color="0.2",
            ms=4, zorder=5)

    # forces
    # the wave and particle forces in rows above the highest crest, so no label crosses the wave
    top = max(y_p, hmax) + 0.1 * hmax
    ax.plot([x_d, x_d], [y_p, top + 0.75 * hmax], color="0.4", lw=0.6, ls=":")
    forces = [
        (r"propulsion $-r\,\partial h/\partial x|_{x_d}$", Y, top + 0.3 * hmax),
        (r"drag $-\dot{x}_d$", -X, top + 0.65 * hmax),
        (r"$A\sin(Bx_d)$", A * math.sin(B * x_d), band - amp * 1.6),
    ]
    _draw_forces(ax, x_d, forces, half_width, A)

    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(band - amp * 2.3, top + 0.95 * hmax)
    ax.set_yticks([])
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)
    ax.set_xlabel("$x$")
    ax.set_title(param_text(p) + rf"; $x_d = {x_d:.3g}$, $\dot x_d = {X + 0.0:.3g}$")
    return fig
