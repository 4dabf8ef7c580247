"""``pilotwave sweep --json`` in two checkouts, interleaved: traj/s as a user gets them (issue 17,
item 6), best and median of ``--repeat`` runs per side, so that a VM whose speed drifts from
minute to minute (seen here: the same command 445 and 640 traj/s ten minutes apart) affects both
sides alike.

    python benchmarks/ab_sweep.py BEFORE_DIR AFTER_DIR [--repeat 5]

Each DIR is a checkout (``git worktree add DIR COMMIT``) with its own numba cache
(``/tmp/nbc-ab-<name of DIR>``), compiled by an untimed first run. The grids are the issue's:
``--vary A=0.25:2:G --vary B=0.5:5:G --sigma 10 --r 10 --ic stationary`` at the paper preset
(G = 64) and at rtol 1e-3 / 1e-8 (G = 16), the default early exit and ``--lyapunov needed``.
Prints a markdown table and ``uptime`` before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

GRIDS = (("64 x 64, --preset paper", 64, ["--preset", "paper"]),
         ("16 x 16, --rtol 1e-3 --atol 1e-6", 16, ["--rtol", "1e-3", "--atol", "1e-6"]),
         ("16 x 16, --rtol 1e-8 --atol 1e-10", 16, ["--rtol", "1e-8", "--atol", "1e-10"]))


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def sweep(tree: Path, n: int, extra: list[str]) -> dict:
    store = Path(tempfile.mkdtemp(prefix="ab-sweep-")) / "s.zarr"
    env = dict(os.environ, PYTHONPATH=str(tree / "src"),
               NUMBA_CACHE_DIR=f"/tmp/nbc-ab-{tree.name}")
    cmd = [sys.executable, "-m", "pilotwave", "sweep", "--vary", f"A=0.25:2:{n}", "--vary",
           f"B=0.5:5:{n}", "--sigma", "10", "--r", "10", "--ic", "stationary", *extra,
           "--store", str(store), "--json"]
    try:
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
    finally:
        shutil.rmtree(store.parent, ignore_errors=True)
    return json.loads(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    trees = (args.before.resolve(), args.after.resolve())
    print(uptime())
    for tree in trees:                       # compile (untimed)
        sweep(tree, 16, ["--rtol", "1e-3", "--atol", "1e-6"])
    rates: dict[tuple[str, int], list[float]] = {}
    counts: dict[tuple[str, int], dict] = {}
    for _ in range(args.repeat):
        for label, n, extra in GRIDS:
            for side, tree in enumerate(trees):
                d = sweep(tree, n, extra)
                rates.setdefault((label, side), []).append(d["trajectories_per_s"])
                counts[(label, side)] = d["counts"]
    print(f"| grid | {trees[0].name}: best / median traj/s | {trees[1].name}: best / median "
          f"| ratio of the medians | same classes |")
    print("|---|---|---|---|---|")
    for label, _, _ in GRIDS:
        a, b = rates[(label, 0)], rates[(label, 1)]
        same = counts[(label, 0)] == counts[(label, 1)]
        print(f"| {label} | {max(a):.0f} / {statistics.median(a):.0f} | {max(b):.0f} / "
              f"{statistics.median(b):.0f} | {statistics.median(b) / statistics.median(a):.2f} "
              f"| {'yes' if same else 'NO'} |")
    print(uptime())


if __name__ == "__main__":
    main()
