"""Store and scheduling overhead of a sweep relative to its compute (issue 4: must be < 5 %).

The same 64 x 64 (A, B) grid at sigma = r = 10 (stationary IC) is computed twice per preset:

* ``evaluate_points`` on the whole grid in one call: no chunks, no store, nothing written;
* ``run_sweep`` into a fresh Zarr store with the default chunking (planning, store creation,
  per-chunk region writes and done flags, reopening the store, behaviour counts).

Printed: both wall times and ``overhead = (t_sweep - t_eval) / t_eval``, plus the sweep's own
breakdown (time outside the kernel / time in the kernel), which is insensitive to other load on
the machine. Numba compilation is excluded from both (a warm-up runs first).

    /work/venv/bin/python benchmarks/bench_sweep_store.py [--n 64] [--presets paper,default]
        [--t-end 2000] [--chunk-size 1024] [--repeat 1] [--scheduler local:2]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import tempfile
import time

import numba
import numpy as np

from pilotwave.analysis import evaluate_points
from pilotwave.sweep import DEFAULT_CHUNK_SIZE, make_spec, run_sweep_report


def grid_points(spec) -> dict[str, np.ndarray]:
    A, B = np.meshgrid(spec.axes[0].values, spec.axes[1].values, indexing="ij")
    n = A.size
    return {"A": A.ravel(), "B": B.ravel(), "sigma": np.full(n, 10.0), "r": np.full(n, 10.0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--presets", default="paper,default")
    ap.add_argument("--t-end", type=float, default=2000.0)
    ap.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--scheduler", default=None)
    args = ap.parse_args()

    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, numba threads "
          f"{numba.get_num_threads()}, python {platform.python_version()}")
    print(f"grid {args.n} x {args.n} (A = 0..2, B = 0.1..10), sigma = r = 10, stationary IC, "
          f"t_end {args.t_end:g}, chunk size {args.chunk_size}, scheduler "
          f"{args.scheduler or 'local'}")
    tmp = tempfile.mkdtemp(prefix="bench-sweep-")
    try:
        for preset in args.presets.split(","):
            spec = make_spec([f"A=0:2:{args.n}", f"B=0.1:10:{args.n}"], sigma=10, r=10,
                             t_end=args.t_end, preset=preset)
            pts = grid_points(spec)
            evaluate_points({k: v[:2] for k, v in pts.items()}, spec.config)   # compile
            rows = []
            for rep in range(args.repeat):       # interleaved; the minimum of each is reported
                c0, t0 = time.process_time(), time.perf_counter()
                evaluate_points(pts, spec.config)
                t_eval, c_eval = time.perf_counter() - t0, time.process_time() - c0
                store = os.path.join(tmp, f"{preset}-{rep}.zarr")
                c0, t0 = time.process_time(), time.perf_counter()
                report = run_sweep_report(spec, store, chunk_size=args.chunk_size,
                                          scheduler=args.scheduler, progress=False)
                t_sweep, c_sweep = time.perf_counter() - t0, time.process_time() - c0
                rows.append((t_eval, c_eval, t_sweep, c_sweep, report))
                shutil.rmtree(store)
            te = min(r[0] for r in rows)
            ce = min(r[1] for r in rows)
            ts, cs, report = min((r[2], r[3], r[4]) for r in rows)
            outside = ts - report.elapsed_s
            cpu = (f" | CPU time {ce:7.2f} s vs {min(r[3] for r in rows):7.2f} s: "
                   f"{(min(r[3] for r in rows) - ce) / ce:+.2%}" if args.scheduler is None else "")
            print(f"[{preset}] wall: evaluate_points (no store) {te:7.2f} s, run_sweep (store) "
                  f"{ts:7.2f} s: {(ts - te) / te:+.2%}{cpu}")
            print(f"[{preset}] inside run_sweep: {report.chunks} chunks, kernel {report.elapsed_s:.2f} s,"
                  f" outside the kernel {outside:.2f} s (store writes {report.write_s:.2f} s) = "
                  f"{outside / report.elapsed_s:.2%} of compute; {spec.size / ts:.0f} trajectories/s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
