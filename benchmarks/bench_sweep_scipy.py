"""A 64 x 64 sweep through pilotwave against scipy's solve_ivp RK45 (issue 4, item 7).

The grid of ``bench_sweep_store.py`` (A in [0, 2], B in [0.1, 10], sigma = r = 10, stationary IC,
t = 2000). pilotwave runs the whole grid through ``run_sweep`` (in memory, 2 threads); scipy
RK45 runs a random subsample of ``--sample`` points with the same rtol/atol and the same step
cap (one process, as a user's loop would), and its time is extrapolated to the whole grid.

    /work/venv/bin/python benchmarks/bench_sweep_scipy.py [--n 64] [--sample 12]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from pilotwave.model import FULL, InitialCondition, Params
from pilotwave.solvers.presets import max_step_for, resolve_settings
from pilotwave.sweep import make_spec, run_sweep


def rhs(t, y, sigma, r, A, B):
    x, X, Y, Z = y
    return [X, sigma * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--sample", type=int, default=12)
    ap.add_argument("--t-end", type=float, default=2000.0)
    args = ap.parse_args()
    n, N = args.n, args.n * args.n
    A = np.linspace(0.0, 2.0, n)
    B = np.linspace(0.1, 10.0, n)
    rng = np.random.default_rng(0)
    picks = rng.choice(N, size=args.sample, replace=False)
    print(f"| preset | pilotwave sweep ({N} traj) | scipy RK45, {args.sample} traj | RK45 extrapolated | ratio |")
    print("|---|---|---|---|---|")
    for preset in ("paper", "default"):
        settings = resolve_settings(preset)
        spec = make_spec({"A": (0.0, 2.0, n), "B": (0.1, 10.0, n)}, sigma=10.0, r=10.0,
                         t_end=args.t_end, preset=preset)
        run_sweep(make_spec({"A": (0.5, 1.0, 2), "B": (1.0, 2.0, 1)}, sigma=10.0, r=10.0,
                            t_end=10.0, preset=preset), progress=False)  # warm-up
        t0 = time.perf_counter()
        run_sweep(spec, progress=False)
        t_pw = time.perf_counter() - t0
        t0 = time.perf_counter()
        for j in picks:
            p = Params(10.0, 10.0, float(A[j // n]), float(B[j % n]))
            y0 = FULL.initial_state(p, InitialCondition("stationary"))
            h = max_step_for(FULL, p, y0, args.t_end, settings)
            solve_ivp(rhs, (0.0, args.t_end), y0, method="RK45", rtol=settings.rtol,
                      atol=settings.atol, max_step=h, args=(p.sigma, p.r, p.A, p.B),
                      t_eval=np.arange(0.0, args.t_end + 1e-9, 0.1))
        t_sp = time.perf_counter() - t0
        extrap = t_sp / args.sample * N
        print(f"| {preset} | {t_pw:.1f} s ({N / t_pw:.0f} traj/s) | {t_sp:.1f} s | {extrap:.0f} s "
              f"({N / extrap:.2f} traj/s) | {extrap / t_pw:.0f}x |")


if __name__ == "__main__":
    main()
