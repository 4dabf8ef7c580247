"""Time a cold compile of the lane kernel: run with an empty NUMBA_CACHE_DIR (benchmarks/RESULTS.md,
"Lane kernel compile time")."""
import time, resource, numpy as np
from pilotwave.analysis import evaluate_points, RunConfig
pts = {"A": np.linspace(0.5, 2, 32), "B": np.full(32, 5.0), "sigma": np.full(32, 8.0), "r": np.full(32, 15.0)}
t = time.time()
evaluate_points(pts, RunConfig(t_end=50.0))
ru = resource.getrusage(resource.RUSAGE_SELF)
print(f"wall {time.time()-t:.1f} s, cpu user {ru.ru_utime:.1f} s")
