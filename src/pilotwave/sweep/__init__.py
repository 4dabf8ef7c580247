"""Parameter sweeps: a grid specification, chunk planning, executors and a resumable Zarr store.

    from pilotwave.sweep import make_spec, run_sweep
    spec = make_spec(["A=0:2:201", "B=0.1:10:201"], sigma=35, r=35, ic="stationary")
    ds = run_sweep(spec, "fig5b.zarr")                 # local; or scheduler="local:8"
    ds.behavior.plot()

Modules: ``spec`` (the specification, ``--vary`` parsing, validation), ``plan`` (the chunk
planner), ``store`` (the Zarr v3 store through xarray, spec checks, resume), ``executors``
(local, dask.distributed), ``progress`` (the progress bar), ``run`` (``run_sweep``); the store's
layout is ``schema``. (The sweep tests' fault-injection hooks live in tests/sweep_hooks.py.)
"""

from .executors import compute_chunk, parse_scheduler
from .plan import DEFAULT_CHUNK_SIZE, Chunk, ChunkPlan, chunk_shape_for
from .executors import ClusterOptions
from .lock import StoreBusyError
from .run import SweepInterrupted, SweepReport, SweepStopped, run_sweep, run_sweep_report
from .spec import Axis, SweepSpec, as_axis, linspace_axis, make_spec, parse_vary, values_axis
from .store import CREATED_ATTR, SpecMismatchError, StoreError, open_store

__all__ = ["Axis", "CREATED_ATTR", "ClusterOptions", "StoreBusyError", "SweepStopped", "Chunk", "ChunkPlan", "DEFAULT_CHUNK_SIZE", "SpecMismatchError",
           "StoreError", "SweepInterrupted", "SweepReport", "SweepSpec", "as_axis",
           "chunk_shape_for", "compute_chunk", "linspace_axis", "make_spec", "open_store",
           "parse_scheduler", "parse_vary", "run_sweep", "run_sweep_report", "values_axis"]
