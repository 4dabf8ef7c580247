"""``run_sweep``: plan, (re)open the store, compute the missing chunks, write each, report.

The loop is the only writer: for every chunk result (from whichever executor), the chunk's
arrays are written, then its done flag. Interrupting (Ctrl-C, SIGKILL, a lost allocation)
therefore never leaves a flagged chunk without its data, and rerunning the same sweep computes
exactly the chunks without a flag. Memory is bounded by the chunk size: the grid exists only as
its coordinate axes, every chunk builds its own points, and the returned Dataset is opened
lazily from the store.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import xarray as xr

from ..analysis import Behavior
from ..errors import ParameterError
from .executors import ClusterOptions, NoWorkersError, make_executor, parse_scheduler
from .plan import DEFAULT_CHUNK_SIZE, ChunkPlan, check_chunk_size, check_size
from .progress import make_progress
from .spec import SweepSpec
from .store import MemoryStore, ZarrStore, done_summary, todo_chunks


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; the store is consistent and the same sweep resumes it."""

    def __init__(self, store: str | None, chunks_done: int, n_chunks: int) -> None:
        super().__init__(f"{chunks_done} of {n_chunks} chunks done")
        self.store, self.chunks_done, self.n_chunks = store, chunks_done, n_chunks


class SweepStopped(RuntimeError):
    """The sweep stopped before its end for a reason outside it (no live dask worker for
    ``--worker-timeout`` seconds, a full disk); the store is consistent: the same command
    resumes it. The CLI prints the message and exits with code 3."""

    def __init__(self, message: str, store: str | None, chunks_done: int, n_chunks: int) -> None:
        where = "" if store is None else (f"; {chunks_done} of {n_chunks} chunks are in {store}: "
                                          "rerun the same command to resume")
        super().__init__(message + where)
        self.store, self.chunks_done, self.n_chunks = store, chunks_done, n_chunks


@dataclass
class SweepReport:
    """What ``run_sweep_report`` did. ``elapsed_s`` is compute time only: for the local executor
    the time spent in the kernel (integration + features) summed over the chunks computed now;
    for dask the wall time from the first submission to the last result. Compilation (a warm-up
    before timing) and store set-up are excluded; ``wall_s`` is everything."""

    dataset: xr.Dataset
    store: str | None
    trajectories: int
    computed: int
    chunks: int
    chunks_computed: int
    chunks_resumed: int
    elapsed_s: float
    wall_s: float
    write_s: float
    warmup_s: float
    scheduler: str
    counts: dict[str, int] = field(default_factory=dict)
    damage: Any = None       # integrity.Damage: what a resume found damaged (and recomputed)

    def to_json(self) -> dict[str, Any]:
        """The ``pilotwave sweep --json`` object (docs/cli.md, "JSON output")."""
        rate = self.computed / self.elapsed_s if self.elapsed_s > 0 else None
        return {
            "store": self.store, "trajectories": self.trajectories, "computed": self.computed,
            "elapsed_s": self.elapsed_s, "trajectories_per_s": rate, "counts": self.counts,
            "dims": list(self.dataset.attrs["swept"].split()),
            "shape": [int(self.dataset.sizes[d]) for d in self.dataset.attrs["swept"].split()],
            "chunks": self.chunks, "chunks_computed": self.chunks_computed,
            "chunks_resumed": self.chunks_resumed, "chunk_size": self.dataset.attrs["chunk_size"],
            "scheduler": self.scheduler, "wall_s": self.wall_s, "write_s": self.write_s,
            "warmup_s": self.warmup_s,
            "repaired": [] if self.damage is None else self.damage.lines(),
            "done_fraction": (self.chunks_resumed + self.chunks_computed) / self.chunks
            if self.chunks else 1.0,
        }


def run_sweep(spec: SweepSpec, store: str | os.PathLike | None = None, chunk_size: int | None = None,
              scheduler: object = None, progress: bool = True, overwrite: bool = False,
              wait: bool = False, max_points: int | None = None,
              cluster: ClusterOptions | None = None) -> xr.Dataset:
    """Run (or resume) a sweep and return it as an xarray Dataset.

    ``store``: path of a Zarr v3 store (created, or resumed when it holds the same sweep;
    another sweep's store is refused with ``SpecMismatchError`` unless ``overwrite``); ``None``
    computes in memory. ``chunk_size``: points per unit of work (default 1024; when resuming,
    the store's). ``scheduler``: None (this machine), ``"local:N"``, a dask address or a
    ``distributed.Client``. ``progress``: show a bar on stderr if it is a terminal. The returned
    Dataset is opened lazily from the store. One process writes a store at a time: another
    writer raises ``StoreBusyError`` at once, or with ``wait`` waits for the lock. A grid above
    ``plan.MAX_POINTS`` points (or whose plan needs more than ~1 GB) is refused unless
    ``max_points`` allows it. ``cluster``: TLS certificates and the worker timeout of a dask
    cluster (``executors.ClusterOptions``).
    """
    return run_sweep_report(spec, store, chunk_size=chunk_size, scheduler=scheduler,
                            progress=progress, overwrite=overwrite, wait=wait,
                            max_points=max_points, cluster=cluster).dataset


def run_sweep_report(spec: SweepSpec, store: str | os.PathLike | None = None,
                     chunk_size: int | None = None, scheduler: object = None,
                     progress: bool = True, overwrite: bool = False, wait: bool = False,
                     max_points: int | None = None,
                     cluster: ClusterOptions | None = None) -> SweepReport:
    """``run_sweep`` returning the dataset plus what was done (``SweepReport``)."""
    t_start = time.perf_counter()
    if not isinstance(spec, SweepSpec):
        raise ParameterError("spec", spec, "must be a SweepSpec (pilotwave.sweep.make_spec)")
    if chunk_size is not None:
        chunk_size = check_chunk_size(chunk_size)
    size = DEFAULT_CHUNK_SIZE if chunk_size is None else chunk_size
    check_size(spec.size, ChunkPlan.for_grid(spec.shape, size).n_chunks, max_points)
    parse_scheduler(scheduler)  # validate before anything is created or overwritten
    if store is None:
        target: MemoryStore | ZarrStore = MemoryStore(spec, ChunkPlan.for_grid(spec.shape, size), size)
    else:
        target = ZarrStore.open(store, spec, chunk_size, DEFAULT_CHUNK_SIZE, overwrite=overwrite,
                                wait=wait)
    try:
        return _run(spec, store, target, scheduler, progress, t_start, cluster)
    finally:
        target.close()


def _run(spec: SweepSpec, store: str | os.PathLike | None, target: MemoryStore | ZarrStore,
         scheduler: object, progress: bool, t_start: float,
         cluster: ClusterOptions | None = None) -> SweepReport:
    """Compute the chunks of ``target`` that are not done, writing each (the one writer)."""
    plan = target.plan
    where = None if store is None else os.fspath(store)
    if target.damage:
        for line in target.damage.lines():
            sys.stderr.write(f"pilotwave: {store}: {line}; recomputing\n")
    n_resumed, already = done_summary(target)
    computed = chunks_computed = 0
    compute_s = write_s = warmup_s = 0.0
    phase_s = 0.0
    name = "local"
    executor = None
    try:
        with make_progress(progress, spec.size, already) as bar:
            if n_resumed < plan.n_chunks:
                executor = make_executor(scheduler, cluster)
                name = executor.name
                t0 = time.perf_counter()
                executor.warm_up(spec)
                warmup_s = time.perf_counter() - t0
                t_phase = time.perf_counter()
                for res in executor.map(todo_chunks(target), spec):
                    t1 = time.perf_counter()
                    try:
                        target.write(res.chunk, res.arrays)
                    except OSError as exc:
                        raise SweepStopped(f"cannot write chunk {res.chunk.index} to the store: "
                                           f"{exc.strerror or exc}", where,
                                           done_summary(target)[0], plan.n_chunks) from None
                    write_s += time.perf_counter() - t1
                    compute_s += res.compute_s
                    computed += res.chunk.size
                    chunks_computed += 1
                    bar.advance(res.chunk.size)
                phase_s = time.perf_counter() - t_phase
    except NoWorkersError as exc:
        raise SweepStopped(str(exc), where, done_summary(target)[0], plan.n_chunks) from None
    except KeyboardInterrupt:
        n_done = done_summary(target)[0]
        raise SweepInterrupted(None if store is None else os.fspath(store), n_done,
                               plan.n_chunks) from None
    finally:
        if executor is not None:
            executor.close()
    elapsed = compute_s if name == "local" else phase_s
    counts = target.counts()
    return SweepReport(
        dataset=target.dataset(), store=None if store is None else os.fspath(store),
        trajectories=spec.size, computed=computed, chunks=plan.n_chunks,
        chunks_computed=chunks_computed, chunks_resumed=n_resumed,
        elapsed_s=elapsed, wall_s=time.perf_counter() - t_start, write_s=write_s,
        warmup_s=warmup_s, scheduler=name,
        counts={b.name: int(counts[b.value]) for b in Behavior}, damage=target.damage)
