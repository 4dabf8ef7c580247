#!/usr/bin/env bash
# Interleaved A/B of bench_lanes.py between two checkouts, one numba thread (benchmarks/RESULTS.md,
# "Kernel, second pass"). Usage: benchmarks/ab_lanes.sh BEFORE_DIR AFTER_DIR [PYTHON]
# Each DIR is a checkout (e.g. `git worktree add DIR COMMIT`); each side gets its own numba cache.
# Compare the saved features with benchmarks/compare_saved.py /tmp/ab-before-1.npz /tmp/ab-after-1.npz
set -euo pipefail
before=$1; after=$2; py=${3:-python}
for rep in 1 2; do
  for side in before after; do
    dir=$before; [ "$side" = after ] && dir=$after
    echo "== $side rep $rep $(uptime)"
    (cd "$dir" && NUMBA_CACHE_DIR=/tmp/nbc-ab-$side NUMBA_NUM_THREADS=1 PYTHONPATH=src \
       "$py" benchmarks/bench_lanes.py --repeat 1 --kernels lanes,scalar --save /tmp/ab-$side-$rep.npz)
  done
done
echo "== end $(uptime)"
