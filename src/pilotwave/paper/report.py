"""The reproduction report: for every claim of the paper's text, what pilotwave finds.

``write_report`` reads the stores that ``reproduce`` wrote (running any that are missing),
evaluates each claim with numbers, and writes Markdown. It is generated, never hand-edited:
``pilotwave reproduce --out DIR --report docs/reproduction.md``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .. import __version__
from ..analysis import Behavior, RunConfig, classify_point
from ..analysis.periodicity import signed_wavelengths
from ..model import Params
from ..solvers import resolve_settings
from ..stability import analyze, critical_r
from .recipes import FIGURES, MapPanel

NAMED = [  # (figure panel, (A, B, sigma, r), the paper's words)
    ("3(d)", (1, 5, 8, 15), "back_and_forth"),
    ("3(e)", (1, 5, 20, 15), "runaway"),
    ("3(f)", (1, 5, 4.5, 19.5), "irregular"),
    ("4(a)", (1, 5, 10, 10), "back_and_forth"),
    ("4(b)", (1, 5, 10, 40), "irregular"),
    ("4(c)", (1.05, 9, 10, 10), "irregular"),
    ("4(d)", (0.6, 1.55, 10, 10), "irregular"),
]


def _panel(fig: str, label: str) -> MapPanel:
    return next(p for p in FIGURES[fig].panels if isinstance(p, MapPanel) and p.label == label)


def _fractions(codes: np.ndarray) -> dict[str, float]:
    codes = np.asarray(codes).ravel()
    n = max(codes.size, 1)
    return {b.name: float(np.sum(codes == b)) / n for b in Behavior}


def _fmt_fr(fr: dict[str, float]) -> str:
    return ", ".join(f"{k} {100 * v:.1f} %" for k, v in fr.items() if v > 0) or "none"


def _transitions(codes: np.ndarray, axis: int) -> float:
    """Mean number of class changes along ``axis`` (per transect)."""
    c = np.asarray(codes)
    return float(np.mean(np.sum(np.diff(c, axis=axis) != 0, axis=axis)))


def section_named(lines: list[str], opts) -> None:
    lines += ["## Named trajectories (Figs. 3d-f, 4a-d)", "",
              f"IC stationary (pi/B, 0, 0, 0), t_end = {opts.t_end:g}, window the second half.", "",
              "| panel | (A, B, sigma, r) | paper | default preset | paper preset (ode45) | Lyapunov | period (maxima, wavelengths) |",
              "|---|---|---|---|---|---|---|"]
    for panel, (A, B, s, r), words in NAMED:
        p = Params(s, r, A, B)
        d = classify_point(p, "stationary", RunConfig(t_end=opts.t_end))
        q = classify_point(p, "stationary", RunConfig(t_end=opts.t_end, settings=resolve_settings("paper")))
        per = (f"{d['period']:.4g} ({d['maxima_per_period']}, {signed_wavelengths(d['wavelengths_per_period'])})"
               if d["maxima_per_period"] else "aperiodic")
        ok = "" if d["behavior"] == words else " **differs**"
        lines.append(f"| {panel} | ({A}, {B}, {s}, {r}) | {words} | {d['behavior']}{ok} | "
                     f"{q['behavior']} | {d['lyapunov']:.3f} | {per} |")
    lines.append("")


def section_stability(lines: list[str], opts, run_map) -> None:
    lines += ["## Linear stability and the (sigma, r) maps (Figs. 2, 3a-c)", ""]
    lines.append("The boundary r_c = 1 + AB sigma/(sigma+1) (eq. 5) and the onset frequency "
                 "omega^2 = AB sigma/(sigma+1) (eq. 6) are checked in `tests/test_stability.py` "
                 "against numpy's eigenvalues of the Jacobian at 50 random points (to 1e-9). "
                 "Example: " + _example_stability() + ".")
    lines.append("")
    lines += ["| map | cells below r_c that are stationary | cells above r_c that are not | "
              "classes in the band r_c < r < r_c + 2 | whole map |", "|---|---|---|---|---|"]
    for label in "abc":
        panel = _panel("fig3", label)
        ds = run_map(panel, opts)
        beh = ds["behavior"].transpose("sigma", "r").values
        S, R = np.meshgrid(ds["sigma"].values, ds["r"].values, indexing="ij")
        rc = critical_r(S, panel.fixed["A"], panel.fixed["B"])
        below, above = R < rc, R > rc
        band = (R > rc) & (R < rc + 2.0)
        st_below = np.mean(beh[below] == Behavior.stationary) if below.any() else math.nan
        un_above = np.mean(beh[above] != Behavior.stationary) if above.any() else math.nan
        lines.append(f"| 3({label}) (A, B) = ({panel.fixed['A']}, {panel.fixed['B']}) | "
                     f"{100 * st_below:.1f} % | {100 * un_above:.1f} % | "
                     f"{_fmt_fr(_fractions(beh[band]))} | {_fmt_fr(_fractions(beh))} |")
    lines += ["", "Stationary cells above r_c are trajectories that had not yet left the trough "
              "by t = 2000: started on the trough, the only perturbation is the round-off "
              "sin(fl(pi)) ~ 1e-16, and the departure takes about ln(1e16)/max Re(lambda); "
              "just above r_c, max Re(lambda) is small, so a band above the curve stays "
              "stationary for the whole run. Its width depends on the integrator (the paper "
              "preset departs earlier than the physical rate) — a property of round-off-only "
              "initial conditions, not of the model.", ""]


def _example_stability() -> str:
    res = analyze(Params(10.0, 10.0, 1.0, 5.0))
    return (f"(A, B, sigma, r) = (1, 5, 10, 10): r_c = {res.r_c:.4f}, max Re(lambda) = "
            f"{res.max_real_part:.4f}, omega = {res.omega:.4f}")


def section_ab(lines: list[str], opts, run_map) -> None:
    lines += ["## (A, B) maps: interference (Fig. 5)", "",
              "| panel | (sigma, r) | classes | class changes per transect at fixed A | at fixed B |",
              "|---|---|---|---|---|"]
    for panel in FIGURES["fig5"].panels:
        ds = run_map(panel, opts)
        beh = ds["behavior"].transpose("A", "B").values
        lines.append(f"| 5({panel.label}) | ({panel.fixed['sigma']:g}, {panel.fixed['r']:g}) | "
                     f"{_fmt_fr(_fractions(beh))} | {_transitions(beh, 1):.1f} | "
                     f"{_transitions(beh, 0):.1f} |")
    lines += ["", "The paper's checkerboard at (sigma, r) = (35, 35) (Fig. 5b) shows as frequent "
              "class changes along both transects between back-and-forth and runaway walkers.", ""]


def section_multistability(lines: list[str], opts, run_map) -> None:
    lines += ["## Multistability (Fig. 6)", ""]
    for lab5, lab6 in (("b", "a"), ("f", "b")):
        p5, p6 = _panel("fig5", lab5), _panel("fig6", lab6)
        d5, d6 = run_map(p5, opts), run_map(p6, opts)
        low5 = d5["behavior"].where(d5["A"] < 0.5, drop=True).values
        low6 = d6["behavior"].where(d6["A"] < 0.5, drop=True).values
        lines.append(f"- (sigma, r) = ({p6.fixed['sigma']:g}, {p6.fixed['r']:g}), A < 0.5: "
                     f"stationary IC (Fig. 5{lab5}): {_fmt_fr(_fractions(low5))}; walker IC "
                     f"(Fig. 6{lab6}): {_fmt_fr(_fractions(low6))}.")
    d6b = run_map(_panel("fig6", "b"), opts)
    beh = d6b["behavior"].transpose("A", "B").values
    Agrid, Bgrid = np.meshgrid(d6b["A"].values, d6b["B"].values, indexing="ij")
    stable = critical_r(10.0, Agrid, Bgrid) > 10.0
    if stable.any():
        lines.append(f"- Fig. 6(b): where the trough is linearly stable (r < r_c), the walker IC "
                     f"gives {_fmt_fr(_fractions(beh[stable]))}: runaway walkers coexist with the "
                     f"stable stationary state.")
    for label in "cdef":
        panel = _panel("fig6", label)
        ds = run_map(panel, opts)
        u = math.sqrt(panel.fixed["r"] - 1.0)
        beh = ds["behavior"].transpose("x0", "X0")
        near = np.abs(np.abs(ds["X0"]) - u) < 0.15 * u
        lines.append(f"- Basin 6({label}) (A, B, sigma, r) = ({panel.fixed['A']:g}, "
                     f"{panel.fixed['B']:g}, {panel.fixed['sigma']:g}, {panel.fixed['r']:g}): "
                     f"{_fmt_fr(_fractions(beh.values))}; with |X0| within 15 % of sqrt(r-1): "
                     f"{_fmt_fr(_fractions(beh.where(near, drop=True).values))}.")
    lines.append("")


def section_bragg(lines: list[str], opts, run_map) -> None:
    from .reproduce import _curve, dip_and_peak

    lines += ["## Bragg-like dips (Fig. 7)", ""]
    walker, rest = run_map(_panel("fig7", "c"), opts), run_map(_panel("fig7", "c0"), opts)
    for name, ds in (("X0 = sqrt(r-1)", walker), ("X0 = 0", rest)):
        B, v, beh = _curve(ds)
        bf = B[beh == Behavior.back_and_forth]
        lines.append(f"- {name}: |<X>|/sqrt(r-1) ranges {np.nanmin(v):.3f}-{np.nanmax(v):.3f}; "
                     f"back-and-forth (zero mean velocity) at B in "
                     f"{_ranges(bf, B)}; classes {_fmt_fr(_fractions(beh))}.")
    b_dip, b_peak = dip_and_peak(walker, rest)
    fmt = lambda b: "none on this grid" if b is None else f"{b:.3f}"  # noqa: E731
    lines.append(f"- Fig. 7(d): the deepest dip of the walker curve among runaway walkers is at "
                 f"B = {fmt(b_dip)} (the paper: a smaller second dip near B = 3, a change in the "
                 f"oscillations of the runaway walker); Fig. 7(e): the first small peak of the "
                 f"rest curve among runaway walkers is at B = {fmt(b_peak)}.")
    lines += ["", "The paper's |<X>| is the mean of X over the velocity series of the whole run; "
              "pilotwave reports it as `sample_mean_velocity_run` (uniform samples, dt = 0.1) and "
              "the exact time mean over the window as `mean_velocity`. They differ by the "
              "transient in the first half of the run; the maps use the paper's definition.", ""]


def _ranges(sel: np.ndarray, B: np.ndarray) -> str:
    if sel.size == 0:
        return "none"
    step = np.median(np.diff(B)) if B.size > 1 else 1.0
    out, start, prev = [], sel[0], sel[0]
    for b in sel[1:]:
        if b - prev > 1.5 * step:
            out.append((start, prev))
            start = b
        prev = b
    out.append((start, prev))
    return ", ".join(f"[{a:.2f}, {b:.2f}]" for a, b in out)


def section_lowmemory(lines: list[str], opts, run_map) -> None:
    ds = run_map(_panel("fig8", "a"), opts)
    res = analyze(Params(5.0, 5.0, 1.0, 1.0), model="lowmemory")
    lines += ["## Low-memory model (Fig. 8, appendix)", "",
              f"- Stability boundary r = e for odd k (appendix): at sigma = r = 5, "
              f"max Re(lambda) = {res.max_real_part:.3f} > 0 (unstable) for every A, B (for odd k "
              "the real part sigma (r/e - 1)/2 of the complex pair does not depend on AB).",
              f"- Fig. 8 classes: {_fmt_fr(_fractions(ds['behavior'].values))} (the paper: only "
              "back-and-forth and runaway walkers; a 2-D flow cannot be chaotic).", ""]


def write_report(opts, path: Path) -> Path:
    from .reproduce import run_map

    t0 = time.perf_counter()
    lines = ["# Reproduction of Perks & Valani: what pilotwave finds", "",
             f"Generated by `pilotwave reproduce` (pilotwave {__version__}), resolution "
             f"`{opts.resolution}`" + (" (every axis capped at that many points)" if opts.grid else "")
             + f", preset `{opts.preset}`, t_end = {opts.t_end:g}"
             + (", early exit on settled periodic orbits" if opts.early_exit else "")
             + f". Figures: `{opts.out}`.", ""]
    section_named(lines, opts)
    section_stability(lines, opts, run_map)
    section_ab(lines, opts, run_map)
    section_multistability(lines, opts, run_map)
    section_bragg(lines, opts, run_map)
    section_lowmemory(lines, opts, run_map)
    lines += ["## Integrator tolerance", "",
              "Started on a trough with round-off only, and with intermingled basins, a map's "
              "cells depend on the integrator. Measured on 32 x 32 grids (docs/architecture.md): "
              "at ode45's tolerances (`--preset paper`, the paper's set-up) 15 % of the Fig. 5(b) "
              "classes differ from the converged (`reference`) map and the irregular fraction "
              "doubles; the `default` preset used here differs by 1 %. In the basin of Fig. 6(f) "
              "default and reference agree on the fractions of each class but not cell by cell "
              "(29 % of cells swap between back-and-forth and runaway).", ""]
    if opts.timings:
        lines += ["## Timings", "", "Compute time per store in this run (a store reused from an "
                  "earlier run shows only the time to read it).", "",
                  "| store | seconds |", "|---|---|"]
        lines += [f"| {k} | {v:.1f} |" for k, v in opts.timings.items()]
        lines += [f"| total | {sum(opts.timings.values()):.1f} |", ""]
    lines.append(f"_Report written in {time.perf_counter() - t0:.0f} s._")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path
