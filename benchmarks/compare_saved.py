"""Compare two `bench_lanes.py --save` files run by run (NaN-aware bitwise equality).

    python benchmarks/compare_saved.py A.npz B.npz
"""

import sys

import numpy as np

a, b = np.load(sys.argv[1]), np.load(sys.argv[2])
keys = sorted(set(a) & set(b))
bad = [k for k in keys if not np.array_equal(a[k], b[k], equal_nan=True)]
print(f"{len(keys)} runs compared ({', '.join(keys)}); differ: {bad or 'none'}")
sys.exit(1 if bad else 0)
