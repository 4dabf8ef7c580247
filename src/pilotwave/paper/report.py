"""The reproduction report: for every claim of the paper's text, a verdict from this run.

``write_report`` reads the stores of the figures that ``reproduce`` drew (a figure not drawn in
this run is used when its store is already in the output folder, else its claims are "not
comparable"), evaluates each claim and writes Markdown: a summary table of every claim with
its verdict, then a section per figure with the numbers. Every number is computed from the
run; the one exception (the integrator-tolerance comparison, when the run holds stores of one
preset only) is labelled as quoted from docs/architecture.md with its date. Generated, never
hand-edited: ``pilotwave reproduce --out DIR --report docs/reproduction.md``.

Verdicts: **agrees** when the run meets the claim as the rule beside it states it (a claim that
says "nearly all", "only" or "mostly" is met by at least ``MOST`` = 90 % of the cells, "a
mixture" by every class named holding at least ``SOME`` = 1 %); **differs** when it does not;
**not comparable** when the run cannot test it (the figure was not run, or the claim is about
a shape that no number here captures).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.signal import find_peaks

from .. import __version__
from ..analysis import Behavior, RunConfig, classify_point
from ..analysis.periodicity import signed_wavelengths
from ..model import Params
from ..sweep.access import open_sweep
from ..solvers import resolve_settings
from ..stability import analyze, critical_r
from .recipes import FIGURES
from .runner import curve, dip_and_peak, store_path
from .verdicts import (NAMED, MOST, SOME, AGREES, DIFFERS, NOT_COMPARABLE, Claim, judged,
                       claim_table, Run, map_panel, fractions, format_fractions, transitions,
                       percent)


def section_named(lines: list[str], claims: list[Claim], opts, names: set[str]) -> None:
    rows = [(panel, pt, words) for panel, pt, words in NAMED if f"fig{panel[0]}" in names]
    if not rows:
        return
    lines += ["## Named trajectories (Figs. 3d-f, 4a-d)", "",
              f"IC stationary (pi/B, 0, 0, 0), t_end = {opts.t_end:g}, window the second half.", "",
              "| panel | (A, B, sigma, r) | paper | default preset | verdict | paper preset (ode45) | Lyapunov | period (maxima, wavelengths) |",
              "|---|---|---|---|---|---|---|---|"]
    for panel, (A, B, s, r), words in rows:
        p = Params(s, r, A, B)
        d = classify_point(p, "stationary", RunConfig(t_end=opts.t_end, lyapunov=True))
        q = classify_point(p, "stationary", RunConfig(t_end=opts.t_end, settings=resolve_settings("paper")))
        per = (f"{d['period']:.4g} ({d['maxima_per_period']}, {signed_wavelengths(d['wavelengths_per_period'])})"
               if d["maxima_per_period"] else "aperiodic")
        verdict = judged(d["behavior"] == words)
        lines.append(f"| {panel} | ({A}, {B}, {s}, {r}) | {words} | {d['behavior']} | **{verdict}** | "
                     f"{q['behavior']} | {d['lyapunov']:.3f} | {per} |")
        claims.append(Claim(f"Fig. {panel}", f"({A}, {B}, {s}, {r}) is {words}", verdict,
                            f"{d['behavior']} (Lyapunov {d['lyapunov']:.3f}; ode45 tolerances: {q['behavior']})"))
    lines.append("")


def section_stability(lines: list[str], claims: list[Claim], run: Run) -> None:
    maps = {label: run.map("fig3", label) for label in "abc"}
    if all(ds is None for ds in maps.values()):
        return
    lines += ["## Linear stability and the (sigma, r) maps (Figs. 2, 3a-c)", ""]
    lines.append("The boundary r_c = 1 + AB sigma/(sigma+1) (eq. 5) and the onset frequency "
                 "omega^2 = AB sigma/(sigma+1) (eq. 6) are checked in `tests/test_stability.py` "
                 "against numpy's eigenvalues of the Jacobian at random points. "
                 "Example: " + _example_stability() + ".")
    lines.append("")
    lines += ["| map | cells below r_c that are stationary | cells above r_c that are not | "
              "classes in the band r_c < r < r_c + 2 | whole map |", "|---|---|---|---|---|"]
    local: list[Claim] = []
    for label, ds in maps.items():
        if ds is None:
            continue
        panel = map_panel("fig3", label)
        beh = ds["behavior"].transpose("sigma", "r").values
        S, R = np.meshgrid(ds["sigma"].values, ds["r"].values, indexing="ij")
        rc = critical_r(S, panel.fixed["A"], panel.fixed["B"])
        below, above = R < rc, R > rc
        band = (R > rc) & (R < rc + 2.0)
        st_below = np.mean(beh[below] == Behavior.stationary) if below.any() else math.nan
        un_above = np.mean(beh[above] != Behavior.stationary) if above.any() else math.nan
        fr_band = fractions(beh[band])
        lines.append(f"| 3({label}) (A, B) = ({panel.fixed['A']}, {panel.fixed['B']}) | "
                     f"{percent(st_below)} | {percent(un_above)} | "
                     f"{format_fractions(fr_band)} | {format_fractions(fractions(beh))} |")
        where = f"Fig. 3({label})"
        local.append(Claim(where, "stationary below the black curve r_c (eq. 5)",
                           judged(st_below >= MOST if below.any() else None),
                           f"{percent(st_below)} of the cells below r_c stationary"))
        local.append(Claim(where, "unsteady above r_c", judged(un_above >= MOST if above.any() else None),
                           f"{percent(un_above)} of the cells above r_c unsteady"))
        unsteady = {k: v for k, v in fr_band.items() if k != "stationary"}
        total = sum(unsteady.values())
        if label == "a":
            sel = band & (S > 6.0)
            fr6 = fractions(beh[sel]) if sel.any() else {}
            three = ("back_and_forth", "runaway", "irregular")
            ok = bool(fr6) and all(fr6.get(k, 0.0) >= SOME for k in three)
            local.append(Claim(where, "just above r_c for sigma > 6, a mixture of all three unsteady behaviours",
                               judged(ok if fr6 else None), format_fractions(fr6) if fr6 else "no such cells"))
            ab = beh[above]
            counts = {b.name: float(np.mean(ab == b)) for b in Behavior if b != Behavior.stationary}
            top = max(counts, key=counts.get)
            local.append(Claim(where, "a large region above r_c of runaway walkers",
                               judged(top == "runaway"),
                               f"most frequent class above r_c: {top} ({percent(counts[top])})"))
        else:
            bf = unsteady.get("back_and_forth", 0.0) / total if total else math.nan
            local.append(Claim(where, "only back-and-forth walkers just above r_c",
                               judged(bf >= MOST if total else None),
                               f"back-and-forth {percent(bf)} of the unsteady cells in the band"))
    lines += ["", "Stationary cells above r_c are trajectories that had not yet left the trough "
              "by t_end: started on the trough, the only perturbation is the round-off "
              "sin(fl(pi)) ~ 1e-16, and the departure takes about ln(1e16)/max Re(lambda); "
              "just above r_c, max Re(lambda) is small, so a band above the curve stays "
              "stationary for the whole run (a property of round-off-only initial conditions, "
              "not of the model). The band is r_c < r < r_c + 2.", ""]
    lines += claim_table(local, with_where=True) + [""]
    claims += local


def _example_stability() -> str:
    res = analyze(Params(10.0, 10.0, 1.0, 5.0))
    return (f"(A, B, sigma, r) = (1, 5, 10, 10): r_c = {res.r_c:.4f}, max Re(lambda) = "
            f"{res.max_real_part:.4f}, omega = {res.omega:.4f}")


def _stable_region(ds, sigma: float, r: float) -> np.ndarray:
    """Cells of an (A, B) map where the trough is linearly stable (r < r_c, eq. 5)."""
    Agrid, Bgrid = np.meshgrid(ds["A"].values, ds["B"].values, indexing="ij")
    return critical_r(sigma, Agrid, Bgrid) > r


def _alternation(beh: np.ndarray) -> tuple[float, dict[str, float]]:
    """Class changes per transect along B (axis 1) and the classes of the unsteady cells."""
    return transitions(beh, 1), fractions(beh[beh != Behavior.stationary])


def section_ab(lines: list[str], claims: list[Claim], run: Run) -> None:
    maps = {p.label: run.map("fig5", p.label) for p in FIGURES["fig5"].panels}
    if all(ds is None for ds in maps.values()):
        return
    lines += ["## (A, B) maps: interference (Fig. 5)", "",
              "| panel | (sigma, r) | classes | class changes per transect at fixed A | at fixed B | stationary where r < r_c |",
              "|---|---|---|---|---|---|"]
    local: list[Claim] = []
    for label, ds in maps.items():
        if ds is None:
            continue
        panel = map_panel("fig5", label)
        s, r = panel.fixed["sigma"], panel.fixed["r"]
        beh = ds["behavior"].transpose("A", "B").values
        stable = _stable_region(ds, s, r)
        st = float(np.mean(beh[stable] == Behavior.stationary)) if stable.any() else math.nan
        lines.append(f"| 5({label}) | ({s:g}, {r:g}) | {format_fractions(fractions(beh))} | "
                     f"{transitions(beh, 1):.1f} | {transitions(beh, 0):.1f} | {percent(st)} |")
        if stable.any():
            local.append(Claim(f"Fig. 5({label})", "stationary inside the black curve (r < r_c)",
                               judged(st >= MOST), f"{percent(st)} of {int(stable.sum())} cells"))
    b = maps.get("b")
    if b is not None:
        low = b.where(b["A"] < 0.5, drop=True)["behavior"].transpose("A", "B").values
        changes, fr = _alternation(low)
        two = sorted(fr, key=fr.get, reverse=True)[:2]
        ok = changes >= 4.0 and set(two) == {"back_and_forth", "runaway"}
        text = (f"at A < 0.5 the class changes {changes:.1f} times per transect along B; "
                f"unsteady cells {format_fractions(fr)}")
        lines += ["", f"The checkerboard of Fig. 5(b) (sigma = r = 35, low A): {text}. "
                  "Verdict rule: at least 4 changes per transect between back-and-forth and "
                  "runaway walkers, the two most frequent unsteady classes.", ""]
        local.append(Claim("Fig. 5(b)", "a checkerboard pattern at low A (alternating unsteady behaviours)",
                           judged(ok), text))
    lines += claim_table(local) + [""]
    claims += local


def section_multistability(lines: list[str], claims: list[Claim], run: Run) -> None:
    maps6 = {label: run.map("fig6", label) for label in "abcdef"}
    if all(ds is None for ds in maps6.values()):
        return
    lines += ["## Multistability (Fig. 6)", ""]
    local: list[Claim] = []
    for lab5, lab6 in (("b", "a"), ("f", "b")):
        d6 = maps6[lab6]
        p6 = map_panel("fig6", lab6)
        d5 = run.map("fig5", lab5)
        where = f"Figs. 5({lab5}), 6({lab6})"
        words = ("the low-A checkerboard of Fig. 5(b) is replaced by runaway walkers" if lab6 == "a"
                 else "a similar change between Figs. 5(f) and 6(b)")
        if d6 is None or d5 is None:
            local.append(Claim(where, words, NOT_COMPARABLE, "fig5 and fig6 both needed"))
            continue
        low5 = d5["behavior"].where(d5["A"] < 0.5, drop=True).values
        low6 = d6["behavior"].where(d6["A"] < 0.5, drop=True).values
        f5, f6 = fractions(low5), fractions(low6)
        ok = f6.get("runaway", 0.0) >= MOST and f5.get("runaway", 0.0) < MOST
        text = (f"A < 0.5: stationary IC {format_fractions(f5)}; walker IC {format_fractions(f6)}")
        lines.append(f"- (sigma, r) = ({p6.fixed['sigma']:g}, {p6.fixed['r']:g}), {text}.")
        local.append(Claim(where, words, judged(ok),
                           f"runaway {percent(f5.get('runaway', 0.0))} (stationary IC) -> "
                           f"{percent(f6.get('runaway', 0.0))} (walker IC) at A < 0.5"))
    d6b = maps6["b"]
    if d6b is not None:
        beh = d6b["behavior"].transpose("A", "B").values
        stable = _stable_region(d6b, 10.0, 10.0)
        fr = fractions(beh[stable]) if stable.any() else {}
        lines.append(f"- Fig. 6(b): where the trough is linearly stable (r < r_c), the walker IC "
                     f"gives {format_fractions(fr) if fr else 'no such cells'}.")
        local.append(Claim("Fig. 6(b)", "runaway walkers where the stationary state is stable: the two coexist",
                           judged(fr.get("runaway", 0.0) >= SOME if fr else None),
                           f"runaway {percent(fr.get('runaway', math.nan))} of the stable cells"))
    for label in "cdef":
        ds = maps6[label]
        if ds is None:
            continue
        panel = map_panel("fig6", label)
        u = math.sqrt(panel.fixed["r"] - 1.0)
        beh = ds["behavior"].transpose("x0", "X0")
        near = np.abs(np.abs(ds["X0"]) - u) < 0.15 * u
        fr_all, fr_near = fractions(beh.values), fractions(beh.where(near, drop=True).values)
        lines.append(f"- Basin 6({label}) (A, B, sigma, r) = ({panel.fixed['A']:g}, "
                     f"{panel.fixed['B']:g}, {panel.fixed['sigma']:g}, {panel.fixed['r']:g}): "
                     f"{format_fractions(fr_all)}; with |X0| within 15 % of sqrt(r-1): {format_fractions(fr_near)}; "
                     f"same class one potential wavelength further in x0: {percent(_periodic_match(ds, panel))}.")
        if label == "c":
            ok = fr_near.get("runaway", 0.0) > 0.5 and fr_all.get("back_and_forth", 0.0) > 0.5
            local.append(Claim("Fig. 6(c)", "runaway near the free-walking speed, back-and-forth for most other starts",
                               judged(ok), f"runaway {percent(fr_near.get('runaway', 0.0))} with abs(X0) near "
                               f"sqrt(r-1); back-and-forth {percent(fr_all.get('back_and_forth', 0.0))} overall"))
        if label in "de":
            m = _periodic_match(ds, panel)
            local.append(Claim(f"Fig. 6({label})", "features periodic with the potential (in x0)",
                               judged(m >= MOST), f"{percent(m)} of the cells have the class of the cell "
                               "one wavelength 2 pi/B further"))
    lines.append("")
    lines += claim_table(local) + [""]
    claims += local


def _periodic_match(ds, panel) -> float:
    """Fraction of cells of a basin whose class equals that of the cell one potential
    wavelength 2 pi/B further along x0 (nearest grid point)."""
    x0 = ds["x0"].values
    beh = ds["behavior"].transpose("x0", "X0").values
    if x0.size < 3:
        return math.nan
    shift = int(round(2 * math.pi / panel.fixed["B"] / (x0[1] - x0[0])))
    if not 0 < shift < x0.size:
        return math.nan
    return float(np.mean(beh[shift:] == beh[:-shift]))


def _lowest_runaway(B: np.ndarray, v: np.ndarray, beh: np.ndarray, lo: float, hi: float) -> float | None:
    sel = (beh == Behavior.runaway) & (B >= lo) & (B <= hi) & np.isfinite(v)
    return float(B[sel][np.argmin(v[sel])]) if sel.any() else None


def section_bragg(lines: list[str], claims: list[Claim], run: Run) -> None:

    walker, rest = run.map("fig7", "c"), run.map("fig7", "c0")
    if walker is None or rest is None:
        return
    lines += ["## Bragg-like dips (Fig. 7)", ""]
    local: list[Claim] = []
    for name, ds in (("X0 = sqrt(r-1)", walker), ("X0 = 0", rest)):
        B, v, beh = curve(ds)
        bf = B[beh == Behavior.back_and_forth]
        lines.append(f"- {name}: |<X>|/sqrt(r-1) ranges {np.nanmin(v):.3f}-{np.nanmax(v):.3f}; "
                     f"back-and-forth (zero mean velocity) at B in "
                     f"{_ranges(bf, B)}; classes {format_fractions(fractions(beh))}.")
    B, v, beh = curve(walker)
    fr = fractions(beh)
    bf = B[beh == Behavior.back_and_forth]
    near15 = bool(np.any(np.abs(bf - 1.5) < 0.2))
    local.append(Claim("Fig. 7(a, c)", "X0 = sqrt(r-1): runaway for every B except back-and-forth near B = 1.5 (the first dip, to zero)",
                       judged(near15 and fr.get("runaway", 0.0) >= MOST),
                       f"runaway {percent(fr.get('runaway', 0.0))}; back-and-forth at B in {_ranges(bf, B)}"))
    b_dip, b_peak = dip_and_peak(walker, rest)
    u = math.sqrt(float(walker.attrs["r"]) - 1.0)
    tm = np.abs(walker["mean_velocity"].values) / u
    b_tm = _lowest_runaway(B, tm, beh, 2.0, 4.0)
    fmt = lambda b: "none on this grid" if b is None else f"B = {b:.3f}"  # noqa: E731
    ok = b_dip is not None and 2.5 <= b_dip <= 3.5
    local.append(Claim("Fig. 7(c, d)", "a smaller second dip of the walker curve near B = 3 (runaway walkers)",
                       judged(ok), f"deepest dip among runaway walkers at {fmt(b_dip)} (whole-run "
                       f"sample mean, the paper's); time mean on the window: lowest at {fmt(b_tm)}"))
    Br, vr, behr = curve(rest)

    dips, _ = find_peaks(-np.nan_to_num(vr, nan=0.0), prominence=0.05)
    local.append(Claim("Fig. 7(c)", "X0 = 0: several dips and a complex structure",
                       judged(len(dips) >= 2), f"{len(dips)} dips of prominence >= 0.05 sqrt(r-1)"))
    ur = math.sqrt(float(rest.attrs["r"]) - 1.0)
    peaks_tm, _ = find_peaks(np.nan_to_num(np.abs(rest["mean_velocity"].values) / ur, nan=0.0),
                             prominence=0.05)
    run_peaks = [float(Br[i]) for i in peaks_tm if behr[i] == Behavior.runaway]
    b_peak_tm = min(run_peaks) if run_peaks else None
    local.append(Claim("Fig. 7(c, e)", "X0 = 0: small peaks from runaway walkers' nonlinear oscillations",
                       judged(b_peak is not None), f"first small peak among runaway walkers at "
                       f"{fmt(b_peak)} (whole-run sample mean); time mean on the window: {fmt(b_peak_tm)}"))
    lines += ["", "Two measures of the mean velocity: the paper's |<X>| is the mean of X over the "
              "velocity series of the whole run, transient included (`sample_mean_velocity_run`, "
              "uniform samples); `mean_velocity` is the exact time mean over the analysis window "
              "(the second half of the run). The map and the curve use the paper's; the dip and "
              f"peak positions from each are: walker dip {fmt(b_dip)} (whole run) and {fmt(b_tm)} "
              f"(window); rest peak {fmt(b_peak)} (whole run) and {fmt(b_peak_tm)} (window). The "
              "window's time mean is the robust one: it measures the settled orbit only, while "
              "the whole-run mean mixes in a transient whose length varies from one B to the next "
              "(and with t_end), which can move or make a dip.", ""]
    lines += claim_table(local) + [""]
    claims += local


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



def section_lowmemory(lines: list[str], claims: list[Claim], run: Run) -> None:
    ds = run.map("fig8", "a")
    if ds is None:
        return
    res = analyze(Params(5.0, 5.0, 1.0, 1.0), model="lowmemory")
    codes = ds["behavior"].values.ravel()
    n = codes.size
    n_irr = int(np.sum(codes == Behavior.irregular))
    n_st = int(np.sum(codes == Behavior.stationary))
    fr = fractions(codes[codes != Behavior.irregular])
    local = [
        Claim("App. A", "odd k: stable for r < e, unstable for r > e (eq. A1)",
              judged(res.max_real_part > 0), f"sigma = r = 5: max Re(lambda) = {res.max_real_part:.3f} > 0"),
        Claim("Fig. 8", "only back-and-forth and runaway walkers (a 2-D flow: never chaotic)",
              judged((n - n_irr - n_st) / n >= MOST),
              f"{n - n_irr - n_st} of {n} cells; {n_irr} cells classified irregular (integrator artefacts)"),
    ]
    lines += ["## Low-memory model (Fig. 8, appendix)", "",
              f"- Stability boundary r = e for odd k (appendix, eq. A1): at sigma = r = 5, "
              f"max Re(lambda) = {res.max_real_part:.3f} (for odd k the real part sigma (r/e - 1)/2 "
              "of the complex pair does not depend on AB).",
              f"- Fig. 8 classes, of the {n - n_irr} cells with a regular class: {format_fractions(fr)}.",
              f"- {n_irr} of {n} cells were classified irregular. The low-memory model is a 2-D "
              "autonomous flow, which cannot be chaotic (Poincare-Bendixson), so these are "
              "integrator artefacts (a long transient or a step-size-limited orbit read as "
              "aperiodic), not a class of the model; they are left out of the fractions above.", ""]
    lines += claim_table(local) + [""]
    claims += local


ARCHITECTURE_QUOTE = ("Quoted from docs/architecture.md (measured 2026-12-15 on 32 x 32 grids, not "
                      "by this run): at ode45's tolerances (`--preset paper`) 14.9 % of the Fig. "
                      "5(b) cells differ from the converged `reference` map and the irregular "
                      "fraction doubles (21.4 % against 10.6 %); the `default` preset differs by "
                      "1.0 %. In the basin of Fig. 6(f), default and reference agree on the class "
                      "fractions but 28.6 % of the cells differ.")


def section_tolerance(lines: list[str], opts) -> None:
    """Cell-by-cell agreement between stores of the same map at other presets, when the output
    folder holds them (``reproduce --preset paper`` into the same folder); else the quote."""

    lines += ["## Integrator tolerance", "",
              "Started on a trough with round-off only, and with intermingled basins, a map's "
              "cells depend on the integrator."]
    rows = []
    for fig, panels in (("fig5", FIGURES["fig5"].panels), ("fig6", FIGURES["fig6"].panels)):
        for panel in panels:
            paths = {pr: store_path(replace(opts, preset=pr), panel) for pr in ("paper", "default", "reference")}
            have = {pr: p for pr, p in paths.items() if p.exists()}
            if len(have) < 2:
                continue
            beh = {pr: open_sweep(p)["behavior"].values for pr, p in have.items()}
            names = list(beh)
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    if beh[a].shape == beh[b].shape:
                        d = float(np.mean(beh[a] != beh[b]))
                        rows.append(f"| {fig}{panel.label} | {a} vs {b} | {percent(d)} |")
    if rows:
        lines += ["Computed from the stores of this output folder at several presets:", "",
                  "| map | presets | cells that differ |", "|---|---|---|"] + rows + [""]
    else:
        lines += [ARCHITECTURE_QUOTE + " To compute it for this run, draw the figures again "
                  "into the same folder with `--preset paper` (and `--preset reference`).", ""]


def write_report(opts, path: Path, names: list[str] | None = None) -> Path:
    """Write the report on the figures ``names`` (default: all) of the run ``opts``."""
    t0 = time.perf_counter()
    names = list(FIGURES) if names is None else list(names)
    run = Run(opts, names)
    body: list[str] = []
    claims: list[Claim] = []
    section_named(body, claims, opts, set(names))
    section_stability(body, claims, run)
    section_ab(body, claims, run)
    section_multistability(body, claims, run)
    section_bragg(body, claims, run)
    section_lowmemory(body, claims, run)
    section_tolerance(body, opts)
    count = {v: sum(c.verdict == v for c in claims) for v in (AGREES, DIFFERS, NOT_COMPARABLE)}
    lines = ["# Reproduction of Perks & Valani: what pilotwave finds", "",
             f"Generated by `pilotwave reproduce` (pilotwave {__version__}), resolution "
             f"`{opts.resolution}`" + (" (every axis capped at that many points)" if opts.grid else "")
             + f", preset `{opts.preset}`, t_end = {opts.t_end:g}"
             + (", early exit on settled periodic orbits" if opts.early_exit else "")
             + f". Figures: `{opts.out}` ({', '.join(names)}).", "",
             "## Summary", "",
             f"{len(claims)} claims of the paper: {count[AGREES]} agree, {count[DIFFERS]} differ, "
             f"{count[NOT_COMPARABLE]} not comparable (verdict rules: `pilotwave.paper.report`; "
             "'nearly all' / 'only' means at least 90 % of the cells).", ""]
    lines += claim_table(claims) + [""] + body
    if opts.timings:
        lines += ["## Timings", "", "Wall time per store in this run (a store reused from an "
                  "earlier run shows only the time to open it).", "",
                  "| store | seconds |", "|---|---|"]
        lines += [f"| {k} | {v:.1f} |" for k, v in opts.timings.items()]
        lines += [f"| total | {sum(opts.timings.values()):.1f} |", ""]
    lines.append(f"_Report written in {time.perf_counter() - t0:.0f} s._")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path
