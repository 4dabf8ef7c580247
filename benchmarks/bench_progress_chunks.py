"""Does `reproduce`'s smaller chunk of a quick store (128 points, so the bar moves) slow the
sweep against one 1024-point chunk? (issue 15, item 2)

Work: the quick Fig. 5(f) map (32 x 32 (A, B) at sigma = r = 10, stationary IC) to ``--t-end``,
in memory (no store), local executor, chunk sizes 1024 and 128 alternated ``--repeats`` times
back to back after one warm-up, so load changes hit both alike. Prints the compute time
(``SweepReport.elapsed_s``) and wall time of each run and the ratio of the medians.

    python benchmarks/bench_progress_chunks.py [--t-end 2000] [--repeats 3]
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
    args = ap.parse_args()
    panel = next(p for p in FIGURES["fig5"].panels if p.label == "f")
    vary = {a.name: (a.start, a.stop, a.n_quick) for a in panel.axes}
    spec = make_spec(vary, t_end=args.t_end, **panel.fixed)
    run_sweep_report(make_spec(vary, t_end=10.0, **panel.fixed), progress=False)   # compile
    times: dict[int, list[float]] = {1024: [], 128: []}
    for _ in range(args.repeats):
        for chunk in (1024, 128):
            rep = run_sweep_report(spec, chunk_size=chunk, progress=False)
            times[chunk].append(rep.wall_s)
            print(f"chunk {chunk:5d}: {rep.chunks} chunks, compute {rep.elapsed_s:.2f} s, "
                  f"wall {rep.wall_s:.2f} s", flush=True)
    a, b = statistics.median(times[1024]), statistics.median(times[128])
    print(f"median wall: 1024 -> {a:.2f} s, 128 -> {b:.2f} s, ratio 128/1024 = {b / a:.3f}")
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
