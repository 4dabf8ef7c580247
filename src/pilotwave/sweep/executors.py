"""Executors: where chunks are computed. Both yield results; the caller (one writer) stores them.

``local`` (default)
    in this process, through the batch kernel with all numba threads: one chunk per kernel call
    (or a few consecutive ones on machines with many cores, so every call has at least 64
    trajectories per thread); results are written chunk by chunk.
``local:N``
    a dask ``LocalCluster`` of N worker processes with one thread each (numba limited to one
    thread per worker: ``NUMBA_NUM_THREADS=1``), started and stopped by the sweep.
``tcp://HOST:PORT`` (any dask address)
    a running dask.distributed cluster. Each chunk is a task; its result (the chunk's arrays) is
    returned to this process, which writes it as the futures complete (``as_completed``). At
    most ``2 x (total worker threads)`` chunks are in flight, so memory stays bounded by the chunk
    size on both sides. A task that raises is retried (``retries``); a task whose worker dies is
    rescheduled by the dask scheduler on another worker, so a lost worker costs only the chunks
    it was computing. Inside a task numba uses ``PILOTWAVE_NUMBA_THREADS`` threads (environment
    of the worker; default 1: dask's worker threads/processes are the parallelism).

Running on a multi-machine cluster (SLURM or PBS through dask-jobqueue), from a login node or a
small batch job that stays alive for the whole sweep::

    from dask_jobqueue import SLURMCluster          # or PBSCluster
    cluster = SLURMCluster(cores=32, processes=32, memory="64GB", walltime="04:00:00",
                           job_script_prologue=["source /path/to/venv/bin/activate",
                                                "export PILOTWAVE_NUMBA_THREADS=1"])
    cluster.scale(jobs=8)                           # or cluster.adapt(maximum_jobs=8)
    print(cluster.scheduler_address)                # tcp://10.0.0.5:8786

then ``pilotwave sweep ... --store /shared/fig5b.zarr --scheduler tcp://10.0.0.5:8786`` (or
``run_sweep(spec, store, scheduler=Client(cluster))``). Only the process that runs the sweep
writes the store; workers need pilotwave (same version) but no access to the store. If the
allocation ends or the sweep is stopped, the same command resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import sys
import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import numba
import numpy as np

from .. import __version__
from ..analysis import RunConfig, evaluate_points
from ..errors import ParameterError
from ..solvers.batch import SMALL_BATCH
from .plan import Chunk
from .spec import SweepSpec
from .store import STORED, stored_dtype

DEFAULT_RETRIES = 3
NO_WORKER_WARN_S = 30.0  # say so when no worker has been alive for this long
LOOPBACK = ("localhost", "127.", "[::1]", "::1")
POINTS_PER_THREAD = 64   # local executor: least trajectories per numba thread in one kernel call
WORKER_THREADS_ENV = "PILOTWAVE_NUMBA_THREADS"


def compute_chunk(points: dict[str, np.ndarray], config: RunConfig) -> dict[str, np.ndarray]:
    """The stored arrays of one chunk of points (``evaluate_points``, cast to the store's dtypes)."""
    out = evaluate_points(points, config)
    return {n: np.ascontiguousarray(out[n], dtype=stored_dtype(n)) for n in STORED}


def warm_up(config: RunConfig, points: dict[str, np.ndarray], rows: int = SMALL_BATCH) -> None:
    """Compile the kernels for ``config``'s model on a short run of ``rows`` copies of the first
    point (numba JIT): as many as the batches of the sweep have (up to SMALL_BATCH), so that it
    compiles the kernel those batches run (``solvers.batch.kernel_for``), and only that one."""
    one = {k: np.repeat(v[:1], rows) for k, v in points.items()}
    t_end = min(config.t_end, 1.0)
    compute_chunk(one, replace(config, t_end=t_end, dt_out=min(config.dt_out, t_end / 100)))


def first_point(spec: SweepSpec) -> dict[str, np.ndarray]:
    return spec.points(tuple(slice(0, 1) for _ in spec.dims))


@dataclass(frozen=True)
class ChunkResult:
    chunk: Chunk
    arrays: dict[str, np.ndarray]
    compute_s: float     # time in the kernel + features for this chunk (no compilation)


def parse_scheduler(scheduler: object) -> tuple[str, Any]:
    """Validate ``--scheduler`` without connecting: ('local', None) | ('cluster', N) |
    ('address', str) | ('client', Client)."""
    if scheduler is None or scheduler == "":
        return "local", None
    if isinstance(scheduler, str):
        m = re.fullmatch(r"local:(\d+)", scheduler.strip())
        if m:
            n = int(m.group(1))
            if not 1 <= n <= 4096:
                raise ParameterError("scheduler", scheduler, "local:N needs 1 <= N <= 4096 workers")
            return "cluster", n
        if re.fullmatch(r"[A-Za-z][A-Za-z0-9+.-]*://\S+", scheduler.strip()):
            return "address", scheduler.strip()
        raise ParameterError("scheduler", scheduler, "must be local:N (start a LocalCluster of N "
                             "worker processes) or a dask scheduler address like tcp://HOST:PORT")
    try:
        # imported here: dask.distributed is optional (pilotwave[distributed])
        from distributed import Client
    except ImportError:  # pragma: no cover
        Client = ()  # type: ignore[assignment]
    if Client and isinstance(scheduler, Client):
        return "client", scheduler
    raise ParameterError("scheduler", scheduler, "must be None, 'local:N', an address or a "
                         "distributed.Client")


class NoWorkersError(RuntimeError):
    """No live dask worker for ``--worker-timeout`` seconds (the sweep stops; it resumes)."""


@dataclass(frozen=True)
class ClusterOptions:
    """How to reach a dask cluster: TLS certificates (``tls://`` addresses) and how long to
    wait with no live worker before stopping (None: wait for ever, saying so every 30 s)."""

    tls_ca_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None
    worker_timeout: float | None = None

    def security(self):
        """A ``distributed.security.Security`` for the certificates given, else None."""
        if not (self.tls_ca_file or self.tls_cert or self.tls_key):
            return None
        for name in ("tls_ca_file", "tls_cert", "tls_key"):
            value = getattr(self, name)
            if value is None or not os.path.isfile(value):
                raise ParameterError(name.replace("_", "-"), value, "must name a readable PEM "
                                     "file (give --tls-ca-file, --tls-cert and --tls-key)")
        # imported here: dask.distributed is optional (pilotwave[distributed])
        from distributed.security import Security

        return Security(tls_ca_file=self.tls_ca_file, tls_client_cert=self.tls_cert,
                        tls_client_key=self.tls_key, require_encryption=True)


def insecure_address(address: str) -> bool:
    """True for a plain ``tcp://`` address that is not this machine's loopback."""
    if not address.startswith("tcp://"):
        return False
    host = address[len("tcp://"):]
    return not host.startswith(LOOPBACK)


def make_executor(scheduler: object, cluster: ClusterOptions | None = None):
    kind, arg = parse_scheduler(scheduler)
    if kind == "local":
        return LocalExecutor()
    return DaskExecutor(kind, arg, cluster=cluster or ClusterOptions())


class LocalExecutor:
    """All cores of this machine through the batch kernel's numba threads, one chunk at a time."""

    def __init__(self) -> None:
        self.threads = numba.get_num_threads()
        self.name = "local"

    def describe(self) -> str:
        return f"local ({self.threads} numba threads)"

    def warm_up(self, spec: SweepSpec) -> None:
        warm_up(spec.config, first_point(spec), min(spec.size, SMALL_BATCH))

    def map(self, chunks: Iterable[Chunk], spec: SweepSpec) -> Iterator[ChunkResult]:
        """Consecutive chunks are computed together in one kernel call until the batch has
        ``POINTS_PER_THREAD`` trajectories per thread, so that the idle tail at the end of a
        kernel call (threads waiting for the last trajectories) stays a small fraction on many
        cores; results are then yielded (and written) chunk by chunk. Memory: one batch."""
        target = POINTS_PER_THREAD * self.threads
        batch: list[Chunk] = []
        for chunk in chunks:
            batch.append(chunk)
            if sum(c.size for c in batch) >= target:
                yield from self._run(batch, spec)
                batch = []
        if batch:
            yield from self._run(batch, spec)

    def _run(self, batch: list[Chunk], spec: SweepSpec) -> Iterator[ChunkResult]:
        parts = [spec.points(c.region) for c in batch]
        points = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        t0 = time.perf_counter()
        arrays = compute_chunk(points, spec.config)
        elapsed = time.perf_counter() - t0
        total = sum(c.size for c in batch)
        start = 0
        for c in batch:
            part = {k: v[start:start + c.size] for k, v in arrays.items()}
            start += c.size
            yield ChunkResult(c, part, elapsed * c.size / total)

    def close(self) -> None:
        pass


class DaskExecutor:
    """Chunks as dask.distributed tasks; results come back to the single writer."""

    def __init__(self, kind: str, arg: Any, retries: int = DEFAULT_RETRIES,
                 cluster: ClusterOptions | None = None) -> None:
        try:
            # imported here: dask.distributed is optional (pilotwave[distributed])
            from distributed import Client, LocalCluster
        except ImportError:
            raise ParameterError("scheduler", arg, "needs dask.distributed: "
                                 "pip install 'pilotwave[distributed]'") from None
        self.retries = retries
        self.options = cluster or ClusterOptions()
        self.cluster = None
        self._own_client = True
        self.token = uuid.uuid4().hex[:8]
        if kind == "cluster":
            self.cluster = LocalCluster(
                n_workers=arg, threads_per_worker=1, processes=True, dashboard_address=None,
                silence_logs=logging.ERROR,
                env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", WORKER_THREADS_ENV: "1"})
            self.client = Client(self.cluster)
            self.name = f"local:{arg}"
        elif kind == "address":
            if insecure_address(arg):
                sys.stderr.write(f"pilotwave: warning: {arg} is plain TCP to another machine: a "
                                 "dask scheduler runs any code its clients send, and anyone who "
                                 "can reach it can send some; use tls:// with --tls-ca-file/"
                                 "--tls-cert/--tls-key or an SSH tunnel (docs/sweeps.md)\n")
            try:
                self.client = Client(arg, timeout="30s", security=self.options.security())
            except (OSError, TimeoutError) as exc:
                raise ParameterError("scheduler", arg, f"cannot connect to the dask scheduler "
                                     f"({exc})") from None
            self.name = arg
        else:
            self.client = arg
            self._own_client = False
            self.name = str(getattr(arg, "scheduler", None) and arg.scheduler.address)

    def describe(self) -> str:
        return f"dask {self.name} ({self.total_threads()} worker threads)"

    def total_threads(self) -> int:
        try:
            return int(sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - scheduler briefly unreachable: keep going
            return 1

    def window(self) -> int:
        return max(4, 2 * self.total_threads())

    def warm_up(self, spec: SweepSpec) -> None:
        """Compile on every current worker before timing (workers joining later compile in
        their first task, outside its timed part)."""
        # imported here: dask.distributed is optional (pilotwave[distributed])
        from distributed import wait

        pts = first_point(spec)
        futures = [self.client.submit(_worker_warm_up, spec.config, pts, workers=[w],
                                      allow_other_workers=False, pure=False,
                                      key=f"pilotwave-warmup-{self.token}-{i}")
                   for i, w in enumerate(self.client.scheduler_info()["workers"])]
        wait(futures)
        for f in futures:
            version = f.result()
            if version != __version__:
                raise ParameterError("scheduler", self.name, f"a worker runs pilotwave {version}, "
                                     f"this process {__version__}: results would not match")

    def map(self, chunks: Iterable[Chunk], spec: SweepSpec) -> Iterator[ChunkResult]:
        # imported here: dask.distributed is optional (pilotwave[distributed])
        from distributed import as_completed

        it = iter(chunks)
        pending: dict[str, tuple[Chunk, Any]] = {}
        # with_results: each result is fetched as soon as its task finishes, so a worker that dies
        # afterwards does not take finished chunks with it
        done_queue = as_completed(with_results=True)

        def submit_one() -> bool:
            chunk = next(it, None)
            if chunk is None:
                return False
            points = spec.points(chunk.region)
            fut = self.client.submit(_worker_task, points, spec.config, chunk.index,
                                     key=f"pilotwave-chunk-{self.token}-{chunk.index}",
                                     retries=self.retries, pure=False)
            pending[fut.key] = (chunk, fut)
            done_queue.add(fut)
            return True

        window = self.window()
        while len(pending) < window and submit_one():
            pass
        watch = WorkerWatch(self, self.options.worker_timeout)
        try:
            while pending:
                batch = done_queue.next_batch(block=False)
                if not batch:
                    watch.check()
                    time.sleep(0.05)
                    continue
                for fut, (arrays, compute_s) in batch:
                    chunk, _ = pending.pop(fut.key)
                    fut.release()
                    yield ChunkResult(chunk, arrays, compute_s)
                window = self.window()
                while len(pending) < window and submit_one():
                    pass
        finally:
            for _, fut in pending.values():
                fut.cancel()

    def live_threads(self) -> int:
        """Worker threads the scheduler knows now (0 when it is unreachable)."""
        try:
            return int(sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001
            return 0

    def close(self) -> None:
        with contextlib.suppress(Exception):
            if self._own_client:
                self.client.close()
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close()


class WorkerWatch:
    """While results are awaited: say so on stderr after ``NO_WORKER_WARN_S`` s with no live
    worker (and every such period after), and raise ``NoWorkersError`` after ``timeout`` s."""

    POLL_S = 1.0

    def __init__(self, executor: DaskExecutor, timeout: float | None) -> None:
        self.executor, self.timeout = executor, timeout
        self.last_alive = self.last_poll = time.monotonic()
        self.warned_at = 0.0

    def check(self) -> None:
        now = time.monotonic()
        if now - self.last_poll < self.POLL_S:
            return
        self.last_poll = now
        if self.executor.live_threads() > 0:
            self.last_alive, self.warned_at = now, 0.0
            return
        idle = now - self.last_alive
        if self.timeout is not None and idle >= self.timeout:
            raise NoWorkersError(f"no live dask worker at {self.executor.name} for {idle:.0f} s "
                                 f"(--worker-timeout {self.timeout:g})")
        if idle >= NO_WORKER_WARN_S and idle - self.warned_at >= NO_WORKER_WARN_S:
            self.warned_at = idle
            sys.stderr.write(f"pilotwave: warning: no live dask worker at {self.executor.name} "
                             f"for {idle:.0f} s; waiting (start workers, or stop with Ctrl-C and "
                             "resume later; --worker-timeout stops by itself)\n")


# -- worker side ---------------------------------------------------------------------------

_WARM: set[str] = set()
_KERNEL_LOCK = threading.Lock()


def _configure_threads() -> None:
    n = int(os.environ.get(WORKER_THREADS_ENV, "1"))
    numba.set_num_threads(max(1, min(n, numba.config.NUMBA_NUM_THREADS)))


def _kernel_guard():
    """numba's ``workqueue`` threading layer must not be entered by two threads at once (a
    worker with several threads); ``omp`` and ``tbb`` may."""
    try:
        layer = numba.threading_layer()
    except ValueError:  # not initialised yet
        layer = None
    return contextlib.nullcontext() if layer in ("omp", "tbb") else _KERNEL_LOCK


def _worker_warm_up(config: RunConfig, points: dict[str, np.ndarray]) -> str:
    _configure_threads()
    with _kernel_guard():
        warm_up(config, points)
    _WARM.add(config.model)
    return __version__


def _worker_task(points: dict[str, np.ndarray], config: RunConfig,
                 index: int) -> tuple[dict[str, np.ndarray], float]:
    _configure_threads()
    with _kernel_guard():
        if config.model not in _WARM:
            warm_up(config, points)
            _WARM.add(config.model)
        t0 = time.perf_counter()
        arrays = compute_chunk(points, config)
        return arrays, time.perf_counter() - t0
