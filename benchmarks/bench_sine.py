"""ns per sine and per sincos: glibc, pilotwave.numerics.sincos and numpy (issue 5, item 2).

Every row runs over the same ``--n`` arguments, uniform in [-range, range], one thread, and
reports the best of ``--repeat`` passes. The loops are:

* ``math.sin`` (and ``math.cos``) in a numba loop. These are calls into glibc and stay scalar.
* the new ``sin``/``sincos`` in a plain numba loop, compiled twice:
  * with LLVM's loop and SLP vectorisers off (``NUMBA_LOOP_VECTORIZE=0
    NUMBA_SLP_VECTORIZE=0``, in a subprocess), which gives the scalar cost;
  * with them on (numba's default), where LLVM vectorises the loop itself.
* the new functions in a 16-lane loop over a flat array: ``for b: for l in range(16)``, the
  shape of the lane integrator's stage loops;
* ``numpy.sin`` (and ``numpy.cos``) on the whole array.

The "packed FMAs" column counts ``vfmadd*pd`` on ymm/zmm in the compiled loop. It shows
whether the loop was vectorised.

    NUMBA_NUM_THREADS=1 /work/venv/bin/python benchmarks/bench_sine.py [--n 10000000]
        [--repeat 5] [--range 1e4]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

import numba as nb
import numpy as np

from pilotwave.numerics.sincos import sin, sincos

LANES = 16


@nb.njit(error_model="numpy")
def libm_sin_loop(x, s, c):
    for i in range(x.shape[0]):
        s[i] = math.sin(x[i])


@nb.njit(error_model="numpy")
def libm_sincos_loop(x, s, c):
    for i in range(x.shape[0]):
        s[i] = math.sin(x[i])
        c[i] = math.cos(x[i])


@nb.njit(error_model="numpy")
def poly_sin_loop(x, s, c):
    for i in range(x.shape[0]):
        s[i] = sin(x[i])


@nb.njit(error_model="numpy")
def poly_sincos_loop(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])


@nb.njit(error_model="numpy")
def poly_sin_lanes(x, s, c):
    for b in range(x.shape[0] // LANES):
        for j in range(LANES):
            i = b * LANES + j
            s[i] = sin(x[i])


@nb.njit(error_model="numpy")
def poly_sincos_lanes(x, s, c):
    for b in range(x.shape[0] // LANES):
        for j in range(LANES):
            i = b * LANES + j
            s[i], c[i] = sincos(x[i])


def numpy_sin(x, s, c):
    np.sin(x, out=s)


def numpy_sincos(x, s, c):
    np.sin(x, out=s)
    np.cos(x, out=c)


# row label -> (sin loop, sincos loop)
ROWS = {
    "math.sin / math.cos, numba loop": (libm_sin_loop, libm_sincos_loop),
    "sincos.sin / sincos, numba loop": (poly_sin_loop, poly_sincos_loop),
    f"sincos.sin / sincos, {LANES}-lane loop over a flat array": (poly_sin_lanes,
                                                                  poly_sincos_lanes),
    "numpy.sin / numpy.sin + numpy.cos": (numpy_sin, numpy_sincos),
}


def packed_fmas(fn) -> int | None:
    if not hasattr(fn, "inspect_asm"):
        return None
    asm = fn.inspect_asm(fn.signatures[0])
    return len(re.findall(r"\bvfn?m(?:add|sub)\w*pd\s.*[yz]mm", asm))


def best_ns(fn, x, s, c, repeat) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(x, s, c)
        times.append(time.perf_counter() - t0)
    return min(times) / x.shape[0] * 1e9


def measure(rows, n, repeat, rng_range) -> dict[str, list]:
    x = np.random.default_rng(1).uniform(-rng_range, rng_range, n)
    s, c = np.empty(n), np.empty(n)
    out = {}
    for label in rows:
        fs, fc = ROWS[label]
        fs(x[:64], s[:64], c[:64])                     # compile
        fc(x[:64], s[:64], c[:64])
        out[label] = [best_ns(fs, x, s, c, repeat), best_ns(fc, x, s, c, repeat),
                      packed_fmas(fs), packed_fmas(fc)]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--range", type=float, default=1e4, help="arguments uniform in [-R, R]")
    ap.add_argument("--rows", help=argparse.SUPPRESS)          # subprocess: JSON out
    args = ap.parse_args()

    if args.rows:
        print(json.dumps(measure(args.rows.split("|"), args.n, args.repeat, args.range)))
        return

    print(f"# numba {nb.__version__}, numpy {np.__version__}, threads {nb.get_num_threads()}, "
          f"{time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}, load average "
          f"{' '.join(open('/proc/loadavg').read().split()[:3])}")
    print(f"# {args.n} arguments uniform in [-{args.range:g}, {args.range:g}], best of "
          f"{args.repeat}")
    env = dict(os.environ, NUMBA_LOOP_VECTORIZE="0", NUMBA_SLP_VECTORIZE="0")
    scalar_label = "sincos.sin / sincos, numba loop"
    proc = subprocess.run([sys.executable, __file__, "--n", str(args.n), "--repeat",
                           str(args.repeat), "--range", str(args.range), "--rows", scalar_label],
                          env=env, check=True, capture_output=True, text=True)
    scalar = json.loads(proc.stdout.strip().splitlines()[-1])[scalar_label]
    res = measure(list(ROWS), args.n, args.repeat, args.range)

    table = [(f"{scalar_label} (vectorisers off: scalar)", scalar)]
    table += [(label + (" (vectorisers on)" if label == scalar_label else ""), v)
              for label, v in res.items()]
    print("\n| loop | ns per sin | ns per sincos | packed FMAs (sin / sincos loop) |")
    print("|---|---|---|---|")
    for label, (ns_s, ns_c, f_s, f_c) in table:
        fm = "" if f_s is None else f"{f_s} / {f_c}"
        print(f"| {label} | {ns_s:.2f} | {ns_c:.2f} | {fm} |")
    base = res["math.sin / math.cos, numba loop"]
    lanes = res[f"sincos.sin / sincos, {LANES}-lane loop over a flat array"]
    print(f"\n{LANES}-lane loop against the math.sin loop: {base[0] / lanes[0]:.1f}x per sin, "
          f"{base[1] / lanes[1]:.1f}x per sincos; scalar against the math.sin loop: "
          f"{base[0] / scalar[0]:.1f}x per sin, {base[1] / scalar[1]:.1f}x per sincos")


if __name__ == "__main__":
    main()
