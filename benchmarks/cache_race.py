"""numba's cache index across processes (solvers/cache.py): two processes save 150 different
keys each into one ``IndexDataCacheFile`` at the same moment; count the keys kept and those whose
data file holds another key's data. ``--no-lock``: numba's own save, without pilotwave's lock.

    PYTHONPATH=src python benchmarks/cache_race.py [--no-lock] [--trials 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_kernel_cache import RACER  # noqa: E402  (the writer script the test runs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-lock", action="store_true")
    ap.add_argument("--trials", type=int, default=3)
    args = ap.parse_args()
    from numba.core.caching import IndexDataCacheFile

    mode = "none" if args.no_lock else "lock"
    for trial in range(args.trials):
        d = tempfile.mkdtemp(prefix="nb-race-")
        start = str(time.time() + 2.0)
        procs = [subprocess.Popen([sys.executable, "-c", RACER, d, who, start, mode])
                 for who in "ab"]
        for p in procs:
            p.wait()
        f = IndexDataCacheFile(d, "f", "stamp")
        keys = f._load_index()
        wrong = sum(1 for k in keys if f.load(k) != k)
        print(f"lock={mode} trial {trial}: {len(keys)} of 300 keys kept, {wrong} with another "
              "key's data")


if __name__ == "__main__":
    main()
