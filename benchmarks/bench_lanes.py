"""Nanoseconds per step of the batch kernels, one thread (issue 5, item 4: "ns per step against
the floor").

Work: the 16 x 16 (A, B) grid of bench_sweep.py (A in [0.01, 2], B in [0.05, 10], sigma = r = 10,
from rest at pi/B), t = 2000, window [1000, 2000], features on (uniform samples every 0.1,
extrema, maxima ring), with and without the Lyapunov exponent, h <= 200 (ode45's rule), at
rtol/atol 1e-3/1e-6 and 1e-8/1e-11. "ns/step" is wall time over all attempted steps
(accepted + rejected) of all trajectories. Run with NUMBA_NUM_THREADS=1:

    NUMBA_NUM_THREADS=1 python benchmarks/bench_lanes.py [--repeat 3]

With an older pilotwave on PYTHONPATH (no ``kernel`` option), it times that version's batch
kernel as "previous". "CPU ns/step" is the process's CPU time over the steps (on a loaded
machine closer to the idle figure than the wall time); before the options record (``solvers.options``) it passes the settings
positionally. ``--kernels lanes`` times the lane kernel only.
"""

from __future__ import annotations

import argparse
import inspect
import time

import numpy as np

from pilotwave.model import get_model
from pilotwave.solvers import layout as L
from pilotwave.solvers.batch import integrate_batch

TOLS = ((1e-3, 1e-6), (1e-8, 1e-11))


def grid(n: int = 16):
    A, B = np.meshgrid(np.linspace(0.01, 2.0, n), np.linspace(0.05, 10.0, n), indexing="ij")
    A, B = A.ravel(), B.ravel()
    P = np.stack([np.full_like(A, 10.0), np.full_like(A, 10.0), A, B], 1)
    Y = np.zeros((A.size, 4))
    Y[:, 0] = np.pi / B
    return P, Y, B


def run(kernel: str | None, P, Y, B, rtol, atol, lyapunov) -> tuple[float, float, np.ndarray, float]:
    model = get_model("full")
    F = np.zeros((len(B), L.N_FEATURES))
    R = np.full((len(B), 64, 5), np.nan)
    Yk = Y.copy()
    kw = {} if kernel is None else {"kernel": kernel}
    H = np.full(len(B), 200.0)
    try:        # the options record (issue 17), else the positional convention before it
        from pilotwave.solvers.options import options
        args = (H, options(2000.0, 1000.0, rtol, atol, 0.1, 10**8, 0.0, lyapunov), F, R,
                2 * np.pi / B)
    except ImportError:
        args = (2000.0, 1000.0, rtol, atol, H, 0.1, 10**8, lyapunov, F, R, 0.0, 2 * np.pi / B)
    t0 = time.perf_counter()
    c0 = time.process_time()
    integrate_batch(model.rhs, model.jvp, Yk, P, *args, **kw)
    el = time.perf_counter() - t0
    cpu = time.process_time() - c0
    steps = F[:, L.STEPS_ACCEPTED].sum() + F[:, L.STEPS_REJECTED].sum()
    return el, steps, F, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--kernels", default="lanes,scalar")
    ap.add_argument("--save", help="write every run's features to this .npz (to compare two "
                    "versions bitwise)")
    args = ap.parse_args()
    saved = {}
    has_kernel = "kernel" in inspect.signature(integrate_batch).parameters
    kernels = args.kernels.split(",") if has_kernel else [None]
    P, Y, B = grid()
    print("| kernel | Lyapunov | rtol | best s (all) | traj/s | ns/step | CPU ns/step | steps |")
    print("|---|---|---|---|---|---|---|---|")
    for rtol, atol in TOLS:
        for lyap in (False, True):
            for k in kernels:
                run(k, P[:2], Y[:2], B[:2], rtol, atol, lyap)      # compile / load
                times, cpus = [], []
                for _ in range(args.repeat):
                    el, steps, F, cpu = run(k, P, Y, B, rtol, atol, lyap)
                    times.append(el)
                    cpus.append(cpu)
                    saved[f"{k}-{lyap}-{rtol:g}"] = F
                best = min(times)
                name = k if k else "previous (batch kernel of that version)"
                print(f"| {name} | {'yes' if lyap else 'no'} | {rtol:g} | {best:.3f} "
                      f"({', '.join(f'{t:.3f}' for t in times)}) | {len(B) / best:.1f} | "
                      f"{best / steps * 1e9:.1f} | {min(cpus) / steps * 1e9:.1f} | {steps:.0f} |",
                      flush=True)
    if args.save:
        np.savez(args.save, **saved)


if __name__ == "__main__":
    main()
