"""Batch throughput of the classification path (issue 3, item 7).

A 16 x 16 (A, B) grid (A in [0.05, 2], B in [0.2, 10]) at sigma = r = 10, stationary IC,
t = 2000, through

* ``evaluate_points`` (the batch kernel in a numba prange loop on all cores, dynamic schedule,
  plus the period test and the classifier), Lyapunov exponent on and off;
* the same kernel looped from Python one trajectory at a time (``simulation.trajectory``
  with no samples), on one thread: the "previous" way of running a map.

All in one process after a warm-up; prints trajectories per second and the ratios.

    /work/venv/bin/python benchmarks/bench_batch.py [--n 16] [--t-end 2000] [--presets paper,default]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numba
import numpy as np

from pilotwave.analysis import RunConfig, evaluate_points
from pilotwave.model import Params
from pilotwave.simulation import trajectory
from pilotwave.solvers import resolve_settings


def grid(n: int) -> dict[str, np.ndarray]:
    A, B = np.meshgrid(np.linspace(0.05, 2.0, n), np.linspace(0.2, 10.0, n), indexing="ij")
    return {"A": A.ravel(), "B": B.ravel(), "sigma": 10.0, "r": 10.0}


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--t-end", type=float, default=2000.0)
    ap.add_argument("--presets", default="paper,default")
    args = ap.parse_args()
    pts = grid(args.n)
    N = len(pts["A"])
    print(f"# {N} trajectories, t_end {args.t_end:g}, {os.cpu_count()} cores, numba threads "
          f"{numba.get_num_threads()}, {cpu_model()}")
    print("| preset | batch, Lyapunov on | batch, Lyapunov off | looped scalar, Lyapunov off | batch (off) / looped |")
    print("|---|---|---|---|---|")
    for preset in args.presets.split(","):
        settings = resolve_settings(preset)
        small = {k: (v[:2] if isinstance(v, np.ndarray) else v) for k, v in pts.items()}
        rates = {}
        for lyap in (True, False):
            cfg = RunConfig(t_end=args.t_end, settings=settings, lyapunov=lyap)
            evaluate_points(small, cfg)  # warm-up / compile
            t0 = time.perf_counter()
            out = evaluate_points(pts, cfg)
            rates[lyap] = N / (time.perf_counter() - t0)
        counts = np.bincount(out["behavior"], minlength=5)
        # the same kernel, one trajectory at a time from Python, one thread
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        trajectory(Params(10.0, 10.0, 1.0, 5.0), t_end=1.0, dt_out=None, preset=preset)
        t0 = time.perf_counter()
        for A, B in zip(pts["A"], pts["B"]):
            trajectory(Params(10.0, 10.0, float(A), float(B)), t_end=args.t_end, dt_out=None,
                       preset=preset)
        looped = N / (time.perf_counter() - t0)
        numba.set_num_threads(threads)
        print(f"| {preset} | {rates[True]:.1f} traj/s | {rates[False]:.1f} traj/s | "
              f"{looped:.1f} traj/s | {rates[False] / looped:.2f}x |  classes {counts.tolist()}")


if __name__ == "__main__":
    main()
