"""Early exit, decided on a sample (issue 17 item 5): for every map of the full-resolution
`pilotwave reproduce` (the paper's recipes, `paper.recipes.FIGURES`), integrate a random sample
of its grid cells with and without `--early-exit` (the same specification otherwise) and
compare the classes cell by cell.

    python benchmarks/early_exit_sample.py [--fraction 0.02] [--seed 1] [--only fig5] [--json OUT]

Prints, per map, the sampled cells, the class changes (each with its parameters and both runs'
features, to explain it) and the time of both runs over the sample; their ratio scales a full
run's time with the early exit to the time without it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from pilotwave.analysis import evaluate_points
from pilotwave.analysis.classify import Behavior
from pilotwave.paper.recipes import FIGURES, MapPanel
from pilotwave.sweep import make_spec

SHOWN = ("period", "lyapunov", "wavelengths_per_period", "sample_mean_velocity_run", "t_end")


def panel_spec(panel: MapPanel):
    """The full-resolution specification `reproduce` sweeps for ``panel`` (early exit off)."""
    vary = {a.name: (a.start, a.stop, a.count(False, None)) for a in panel.axes}
    return make_spec(vary, model=panel.model, ic=panel.ic, **panel.fixed)


def sample_panel(panel: MapPanel, fraction: float, seed: int) -> dict:
    spec = panel_spec(panel)
    k = min(spec.size, max(200, int(round(fraction * spec.size))))   # >= 200 per map
    idx = np.sort(np.random.default_rng(seed).choice(spec.size, size=k, replace=False))
    every = spec.points(tuple(slice(None) for _ in spec.axes))
    pts = {n: v[idx] for n, v in every.items()}
    times, res = {}, {}
    for name, exit_on in (("early_exit", True), ("full_run", False)):
        cfg = dataclasses.replace(spec.config, early_exit=exit_on)
        t0 = time.perf_counter()
        res[name] = evaluate_points(pts, cfg)
        times[name] = time.perf_counter() - t0
    ee, full = res["early_exit"]["behavior"], res["full_run"]["behavior"]
    changed = np.flatnonzero(ee != full)
    rows = []
    for i in changed:
        rows.append({"params": {n: float(v[i]) for n, v in pts.items()},
                     "early_exit": Behavior(int(ee[i])).name,
                     "full_run": Behavior(int(full[i])).name,
                     **{f"{name}.{f}": float(res[name][f][i]) for name in res for f in SHOWN
                        if f in res[name]}})
    return {"store": panel.store_name, "cells": int(spec.size), "sampled": int(k),
            "changed": int(changed.size), "seconds": times, "changes": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fraction", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", action="append", help="figure name (repeatable)")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    results = []
    seen: set[str] = set()
    for name, fig in FIGURES.items():
        if a.only and name not in a.only:
            continue
        for panel in fig.panels:
            if not isinstance(panel, MapPanel) or panel.store_name in seen:
                continue   # Fig. 7(a, b) share one store: sampled once
            seen.add(panel.store_name)
            r = sample_panel(panel, a.fraction, a.seed)
            results.append(r)
            s = r["seconds"]
            print(f"{r['store']}: {r['sampled']} of {r['cells']} cells; changed without the "
                  f"early exit {r['changed']}; {s['early_exit']:.1f} s with, "
                  f"{s['full_run']:.1f} s without", flush=True)
            for c in r["changes"]:
                print("   ", json.dumps(c), flush=True)
    done = results
    n = sum(r["sampled"] for r in done)
    ch = sum(r["changed"] for r in done)
    t_ee = sum(r["seconds"]["early_exit"] for r in done)
    t_full = sum(r["seconds"]["full_run"] for r in done)
    print(f"total: {n} cells sampled, {ch} class changes ({100 * ch / max(n, 1):.3f} %); "
          f"{t_ee:.1f} s with the early exit, {t_full:.1f} s without (ratio {t_full / max(t_ee, 1e-9):.2f})")
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
