"""Where the factor of two between bench_sweep.py and ``pilotwave sweep --json`` goes (issue 17,
items 5-6), measured in one process, interleaved so that a loaded machine affects all alike.

    python benchmarks/bench_sweep_gap.py [--repeat 2]

Two 16 x 16 (A, B) grids at sigma = r = 10 from rest, t = 2000, samples every 0.1:
"bench" is bench_sweep.py's (A in [0.01, 2], B in [0.05, 10]); "issue" is the issue's
``--vary A=0.25:2:16 --vary B=0.5:5:16`` (a sweep of ``linspace``, like bench's grid). Each is
computed (a) by ``evaluate_points`` as bench_sweep.py calls it and (b) by ``run_sweep_report``
as ``pilotwave sweep --json`` does (chunks, executor, warm-up, store in memory), whose
``trajectories_per_s`` is the figure the CLI prints; at the paper preset (rtol 1e-3, h <= t/10),
with the default preset's linear step cap at the same tolerances, and at rtol 1e-8, with the
Lyapunov exponent everywhere ("all") and only where needed. Prints traj/s, steps per trajectory
and the share of rejected steps. ``--large`` instead times the issue's 64 x 64 grid (paper preset,
Lyapunov everywhere) in one ``evaluate_points`` call, through ``run_sweep_report`` (chunks of
1024) and in calls of 256.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pilotwave.analysis import RunConfig, evaluate_points
from pilotwave.solvers.presets import SolverSettings
from pilotwave.sweep import make_spec, run_sweep_report

GRIDS = {"bench": ((0.01, 2.0), (0.05, 10.0)), "issue": ((0.25, 2.0), (0.5, 5.0))}
SETTINGS = {
    "paper 1e-3": ("paper", 1e-3, 1e-6, False),
    "capped 1e-3": ("default", 1e-3, 1e-6, True),
    "paper 1e-8": ("paper", 1e-8, 1e-10, False),
}


def points(grid: str, n: int = 16) -> dict[str, np.ndarray]:
    (a0, a1), (b0, b1) = GRIDS[grid]
    A, B = np.meshgrid(np.linspace(a0, a1, n), np.linspace(b0, b1, n), indexing="ij")
    return {"sigma": 10.0, "r": 10.0, "A": A.ravel(), "B": B.ravel()}


def config(setting: str, lyapunov: bool) -> RunConfig:
    preset, rtol, atol, cap = SETTINGS[setting]
    return RunConfig(settings=SolverSettings(preset=preset, rtol=rtol, atol=atol,
                                             linear_step_cap=cap), lyapunov=lyapunov)


def via_evaluate(grid: str, setting: str, lyapunov: bool) -> tuple[float, float, float]:
    pts = points(grid)
    t0 = time.perf_counter()
    out = evaluate_points(pts, config(setting, lyapunov))
    el = time.perf_counter() - t0
    acc, rej = out["steps_accepted"].mean(), out["steps_rejected"].mean()
    return len(pts["A"]) / el, acc + rej, rej / (acc + rej)


def via_sweep(grid: str, setting: str, lyapunov: bool) -> float:
    (a0, a1), (b0, b1) = GRIDS[grid]
    preset, rtol, atol, _ = SETTINGS[setting]
    spec = make_spec([f"A={a0}:{a1}:16", f"B={b0}:{b1}:16"], sigma=10.0, r=10.0,
                     preset=preset, rtol=rtol, atol=atol, lyapunov=lyapunov)
    assert spec.config.settings == config(setting, lyapunov).settings
    report = run_sweep_report(spec, None, progress=False)
    return report.to_json()["trajectories_per_s"]


def large() -> None:
    A, B = np.meshgrid(np.linspace(0.25, 2, 64), np.linspace(0.5, 5, 64), indexing="ij")
    pts = {"sigma": 10.0, "r": 10.0, "A": A.ravel(), "B": B.ravel()}
    cfg = config("paper 1e-3", True)
    spec = make_spec(["A=0.25:2:64", "B=0.5:5:64"], sigma=10.0, r=10.0, preset="paper",
                     lyapunov=True)
    t0 = time.perf_counter()
    out = evaluate_points(pts, cfg)
    el = time.perf_counter() - t0
    steps = out["steps_accepted"].mean() + out["steps_rejected"].mean()
    print(f"evaluate_points, one call of 4096: {4096 / el:.0f} traj/s ({el:.1f} s), "
          f"steps/traj {steps:.0f}", flush=True)
    r = run_sweep_report(spec, None, progress=False).to_json()
    print(f"run_sweep_report (sweep --json): {r['trajectories_per_s']:.0f} traj/s, "
          f"{r['chunks']} chunks", flush=True)
    t0 = time.perf_counter()
    for i in range(0, 4096, 256):
        evaluate_points({k: (v[i:i + 256] if np.ndim(v) else v) for k, v in pts.items()}, cfg)
    el = time.perf_counter() - t0
    print(f"evaluate_points in calls of 256: {4096 / el:.0f} traj/s ({el:.1f} s)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--settings", default=",".join(SETTINGS))
    ap.add_argument("--large", action="store_true", help="the 64 x 64 comparison instead")
    args = ap.parse_args()
    if args.large:
        large()
        return
    for grid in GRIDS:                                   # compile / load the kernels
        evaluate_points({k: (v[:16] if np.ndim(v) else v) for k, v in points(grid).items()},
                        RunConfig(t_end=10.0, lyapunov=True))
    print("| grid | settings | Lyapunov | evaluate_points traj/s | sweep --json traj/s | "
          "steps/traj | rejected |")
    print("|---|---|---|---|---|---|---|")
    for setting in args.settings.split(","):
        for lyapunov in (True, False):
            for grid in GRIDS:
                ev, sw = [], []
                for _ in range(args.repeat):         # interleaved
                    rate, steps, rej = via_evaluate(grid, setting, lyapunov)
                    ev.append(rate)
                    sw.append(via_sweep(grid, setting, lyapunov))
                print(f"| {grid} | {setting} | {'all' if lyapunov else 'needed'} | "
                      f"{max(ev):.0f} ({', '.join(f'{r:.0f}' for r in ev)}) | "
                      f"{max(sw):.0f} ({', '.join(f'{r:.0f}' for r in sw)}) | {steps:.0f} | "
                      f"{100 * rej:.1f} % |", flush=True)


if __name__ == "__main__":
    main()
