"""Seconds to the first answer (issue 17, item 2): one CLI command in this process, split into
import, numba compilation (per kernel) and the rest (cache loads and compute).

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_first_answer.py classify   # cold
    python benchmarks/bench_first_answer.py classify                                # warm
    python benchmarks/bench_first_answer.py sweep                                   # 16 x 16

The commands are ``pilotwave classify --A 1 --B 5 --sigma 8 --r 15 --json`` and ``pilotwave
sweep --vary A=0.25:2:16 --vary B=0.5:5:16 --sigma 10 --r 10 --ic stationary --json`` (a new
store in a temporary directory). "compile" is the wall time of the outermost numba compilations
(numba's ``numba:compile`` events), listed per kernel; loading a kernel from the on-disk cache is
not a compilation and counts as compute. Timings of a loaded machine: print ``uptime`` beside;
the CPU seconds of this process are printed too (import and compilation run on one thread, so
on a loaded machine their CPU time is close to what they take on an idle one).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time

COMMANDS = {
    "classify": ["classify", "--A", "1", "--B", "5", "--sigma", "8", "--r", "15", "--json"],
    "sweep": ["sweep", "--vary", "A=0.25:2:16", "--vary", "B=0.5:5:16", "--sigma", "10",
              "--r", "10", "--ic", "stationary", "--json"],
}


def outermost_compiles(records) -> list[tuple[str, float]]:
    """(kernel, seconds) of the compilations not nested in another one."""
    out, stack = [], []
    for ts, ev in records:
        if ev.is_start:
            stack.append(ts)
        elif stack:
            t0 = stack.pop()
            if not stack:
                d = ev.data.get("dispatcher")
                name = getattr(getattr(d, "py_func", None), "__qualname__", str(d))
                out.append((name, ts - t0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=sorted(COMMANDS))
    args = ap.parse_args()
    argv = list(COMMANDS[args.command])
    tmp = tempfile.TemporaryDirectory()
    if args.command == "sweep":
        argv += ["--store", f"{tmp.name}/s.zarr"]
    t0 = time.perf_counter()
    c0 = time.process_time()
    import pilotwave.cli as cli
    from numba.core import event
    t_import = time.perf_counter() - t0
    c_import = time.process_time() - c0
    out = io.StringIO()
    with event.install_recorder("numba:compile") as rec:
        t1 = time.perf_counter()
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            cli.main(argv)
        t_run = time.perf_counter() - t1
    c_run = time.process_time() - c0 - c_import
    compiles = outermost_compiles(rec.buffer)
    t_compile = sum(s for _, s in compiles)
    print(f"pilotwave {' '.join(COMMANDS[args.command])}")
    print(f"total {t_import + t_run:.1f} s = import {t_import:.1f} s + compile {t_compile:.1f} s"
          f" + cache loads and compute {t_run - t_compile:.1f} s")
    print(f"CPU time: import {c_import:.1f} s, the rest {c_run:.1f} s (all threads)")
    for name, s in sorted(compiles, key=lambda c: -c[1]):
        if s >= 0.5:
            print(f"  compile {name}: {s:.1f} s")
    print("output:", out.getvalue().strip()[:300], file=sys.stderr)


if __name__ == "__main__":
    main()
