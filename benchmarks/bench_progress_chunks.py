"""Does `reproduce`'s smaller chunk of a quick store (128 points, so the bar moves) slow the
sweep against one 1024-point chunk? (issue 15, item 2)

Work: the quick Fig. 5(f) map (32 x 32 (A, B) at sigma = r = 10, stationary IC) to ``--t-end``,
in memory (no store), local executor, the chunk sizes ``--chunks`` (default 1024, 256, 128)
in turn ``--repeats`` times back to back after one warm-up, so load changes hit all alike.
Prints the compute time (``SweepReport.elapsed_s``) and wall time of each run and the ratio of
each median wall time to the 1024-point one.

    python benchmarks/bench_progress_chunks.py [--t-end 2000] [--repeats 3] [--chunks 1024,256]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess

from pilotwave.paper import FIGURES
from pilotwave.sweep import make_spec, run_sweep_report


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=2000.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--chunks", default="1024,256,128")
    args = ap.parse_args()
    panel = next(p for p in FIGURES["fig5"].panels if p.label == "f")
    vary = {a.name: (a.start, a.stop, a.n_quick) for a in panel.axes}
    spec = make_spec(vary, t_end=args.t_end, **panel.fixed)
    run_sweep_report(make_spec(vary, t_end=10.0, **panel.fixed), progress=False)   # compile
    sizes = [int(c) for c in args.chunks.split(",")]
    times: dict[int, list[float]] = {c: [] for c in sizes}
    for _ in range(args.repeats):
        for chunk in sizes:
            rep = run_sweep_report(spec, chunk_size=chunk, progress=False)
            times[chunk].append(rep.wall_s)
            print(f"chunk {chunk:5d}: {rep.chunks} chunks, compute {rep.elapsed_s:.2f} s, "
                  f"wall {rep.wall_s:.2f} s", flush=True)
    base = statistics.median(times[sizes[0]])
    for c in sizes:
        m = statistics.median(times[c])
        print(f"median wall: chunk {c} -> {m:.2f} s, ratio to {sizes[0]}: {m / base:.3f}")
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
