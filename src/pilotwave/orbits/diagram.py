"""The continuation diagram: branches (stable solid, unstable dashed) and special points over
a brute-force bifurcation diagram of the same transect (docs/continuation.md)."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
from matplotlib.figure import Figure

from ..plot.style import fmt, new_figure, save, styled, symbol
from .store import open_branches
from ..analysis import RunConfig, evaluate_points
from ..model import InitialCondition, Params, get_model
from .following import FOLLOWING_CONFIG, following_transect

MARKERS = {"hopf": ("s", "tab:red"), "fold": ("^", "tab:orange"),
           "period-doubling": ("o", "tab:purple"), "neimark-sacker": ("D", "tab:green")}
BRANCH_COLORS = ("black", "tab:red", "tab:brown", "tab:cyan", "tab:olive", "tab:pink")


def brute_force(attrs: dict, n: int, following: bool = False) -> dict[str, np.ndarray]:
    """The existing sweep's maxima of X and periods on ``n`` points of the transect: each from
    the store's initial condition (paper set-up, t_end = 2000), or with ``following`` an
    attractor-following transect up the range and back down (``following.following_transect``:
    each point from the previous one's final state, the first from the initial condition)."""
    vary = attrs["vary"]
    lo, hi = attrs["range"]
    values = np.linspace(lo, hi, n)
    ic = attrs.get("initial_condition", "stationary")
    ic = "stationary" if ic == "none" else ic
    if following:
        return following_both_ways(attrs, values, ic)
    pts = {k: np.full(n, float(attrs[k])) for k in ("sigma", "r", "A", "B")}
    pts[vary] = values
    cfg = RunConfig(model=attrs["model"], ic=ic, lyapunov=False, early_exit=True)
    out = evaluate_points(pts, cfg)
    return {"value": values, "maxima_X": out["maxima_X"], "period": out["period"]}


def following_both_ways(attrs: dict, values: np.ndarray, ic: str) -> dict[str, np.ndarray]:
    """A following transect over ``values`` and back, started from ``ic`` at the first value."""
    model = get_model(attrs["model"])
    params = Params(*(float(attrs[k]) for k in ("sigma", "r", "A", "B")))
    start = model.initial_state(replace(params, **{attrs["vary"]: float(values[0])}),
                                InitialCondition(ic))
    cfg = replace(FOLLOWING_CONFIG, model=model.name)
    up = following_transect(params, attrs["vary"], values, start, cfg)
    down = following_transect(params, attrs["vary"], values[::-1], up["final_state"][-1], cfg)
    return {k: np.concatenate([up[k], down[k]]) for k in ("value", "maxima_X", "period")} | {
        "label": "following simulations, up and down (maxima of X)"}


def _runs(stable: np.ndarray) -> list[tuple[int, int, bool]]:
    """Index ranges [i, j] (inclusive, overlapping by one point) of constant stability."""
    out, i = [], 0
    for j in range(1, len(stable) + 1):
        if j == len(stable) or stable[j] != stable[i]:
            out.append((i, min(j, len(stable) - 1), bool(stable[i])))
            i = j
    return out


@styled
def continuation_diagram(path: str | os.PathLike, brute: dict[str, np.ndarray] | None = None
                         ) -> Figure:
    attrs, branches, special = open_branches(path)
    vary = attrs["vary"]
    fig = new_figure(7.0, 6.0)
    ax, axT = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    if brute is not None:
        v = np.repeat(brute["value"][:, None], brute["maxima_X"].shape[1], axis=1)
        ax.plot(v.ravel(), brute["maxima_X"].ravel(), ".", ms=1.5, color="0.55", rasterized=True)
        ax.plot([], [], ".", color="0.55", label=brute.get("label", "simulations (maxima of X)"))
        axT.plot(brute["value"], brute["period"], ".", ms=2, color="0.55")
    origins: list[str] = []
    for br in branches:
        if br.kind not in ("equilibrium", "periodic"):
            continue
        d = br.data
        new = br.origin not in origins
        if new:
            origins.append(br.origin)
        color = "tab:blue" if br.kind == "equilibrium" else \
            BRANCH_COLORS[origins.index(br.origin) % len(BRANCH_COLORS)]
        for i, j, stable in _runs(d["stable"] > 0.5):
            sl = slice(i, j + 1)
            ls = "-" if stable else "--"
            ax.plot(d["param"][sl], d["max_X"][sl], ls, color=color, lw=1.3)
            axT.plot(d["param"][sl], d["period"][sl], ls, color=color, lw=1.3)
        label = "trough equilibrium" if br.kind == "equilibrium" else \
            f"orbits from the {br.origin}" + (f", n = {br.n_shift}" if br.n_shift else "")
        if new:
            ax.plot([], [], "-", color=color, label=label)
    ax.plot([], [], "-", color="0.3", label="stable")
    ax.plot([], [], "--", color="0.3", label="unstable")
    for kind, (marker, color) in MARKERS.items():
        sel = special["name"] == kind
        if np.any(sel):
            ax.plot(special["param"][sel], special["max_X"][sel], marker, color=color, ms=7,
                    mfc="none", mew=1.6, label=kind)
            axT.plot(special["param"][sel], special["period"][sel], marker, color=color, ms=7,
                     mfc="none", mew=1.6)
    ax.set_ylabel("max X on the orbit")
    axT.set_ylabel("period T")
    axT.set_xlabel(symbol(vary))
    fixed = ", ".join(f"{symbol(k)} = {fmt(attrs[k])}" for k in ("A", "B", "sigma", "r")
                      if k != vary)
    ax.set_title(f"{attrs['model']} model, {fixed}")
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    lo, hi = attrs["range"]
    ax.set_xlim(lo, hi)
    return fig


def save_diagram(store: str | os.PathLike, out: str | os.PathLike, brute_points: int = 0,
                 following: bool = False) -> str:
    attrs, _, _ = open_branches(store)
    brute = brute_force(attrs, brute_points, following) if brute_points else None
    return save(continuation_diagram(store, brute), out)


__all__ = ["brute_force", "continuation_diagram", "save_diagram"]
