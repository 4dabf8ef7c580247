"""Background computation of a map: chunks on a worker thread, cancellation between chunks.

The kernels release the GIL while they run (``nogil``: the web server's event loop draws the
last chunk while the next one is computed), but numba's default (workqueue) threading layer must
not be entered by two threads at once. So every kernel call of the app goes through one
``KernelGate``: one call at a time, a trajectory click first.
A map is cut into chunks sized to take about ``CHUNK_SECONDS`` each, so between two chunks the
web server's event loop runs (clicks, slider moves, a new request) and a cancelled job stops
within one chunk. Results do not depend on the chunking: every trajectory is integrated on its
own (``evaluate_points`` gives bitwise the same numbers whatever the batch).
"""

from __future__ import annotations

import contextlib
import threading
import time
import weakref
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from ..analysis import evaluate_points
from ..analysis.evaluate import lyapunov_pass_for
from ..sweep import SweepSpec
from . import refine

CHUNK_SECONDS = 0.25     # target duration of one kernel call on the worker thread
MIN_CHUNK = 32           # 2 cores x 16 SIMD lanes
MAX_CHUNK = 4096
# what the page colours, hovers or reports per cell
MAP_FIELDS = ("behavior", "flags", "sample_mean_velocity_run", "mean_velocity", "lyapunov",
              "period", "maxima_per_period", "wavelengths_per_period", "status")

Evaluate = Callable[..., dict[str, np.ndarray]]


class CancelToken:
    """Set once by whoever supersedes a job; the job checks it between chunks."""

    def __init__(self) -> None:
        self._event = threading.Event()

    def cancel(self) -> None:
        self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()


class KernelGate:
    """One kernel call at a time; ``urgent`` callers (a click) go before ``background`` ones."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._busy = False
        self._urgent = 0

    @contextlib.contextmanager
    def _hold(self, urgent: bool) -> Iterator[None]:
        with self._cond:
            if urgent:
                self._urgent += 1
            try:
                while self._busy or (not urgent and self._urgent):
                    self._cond.wait()
            finally:
                if urgent:
                    self._urgent -= 1
            self._busy = True
        try:
            yield
        finally:
            with self._cond:
                self._busy = False
                self._cond.notify_all()

    def urgent(self) -> contextlib.AbstractContextManager[None]:
        return self._hold(True)

    def background(self) -> contextlib.AbstractContextManager[None]:
        return self._hold(False)


GATE = KernelGate()   # shared by every session of the server


@dataclass
class MapSnapshot:
    """The state of a map job as the page draws it (arrays of the grid's shape (n_x, n_y))."""

    job: int
    spec: SweepSpec
    values: dict[str, np.ndarray]
    done: np.ndarray
    stride: int             # finest complete level (the grid is final when 1 and all done)
    n_done: int
    elapsed_s: float
    finished: bool = False
    cancelled: bool = False
    error: str | None = None
    first_pass_s: float | None = None

    @property
    def n_total(self) -> int:
        return int(self.done.size)

    def shown(self, name: str) -> np.ndarray:
        """``name`` with the not-yet-computed cells filled from the coarse level."""
        return refine.fill(self.values[name], self.done, self.stride)


@dataclass
class MapJob:
    """Compute ``spec`` (a 2-D sweep) coarse to fine, publishing a snapshot after every chunk."""

    job: int
    spec: SweepSpec
    publish: Callable[[MapSnapshot], None]
    token: CancelToken = field(default_factory=CancelToken)
    evaluate: Evaluate = evaluate_points
    gate: KernelGate = GATE
    chunk_seconds: float = CHUNK_SECONDS

    def run(self) -> MapSnapshot:
        spec = self.spec
        shape = spec.shape
        points = spec.points(tuple(slice(None) for _ in shape))
        values = {n: np.full(shape, np.nan) for n in MAP_FIELDS}
        done = np.zeros(shape, dtype=bool)
        flat_done = done.reshape(-1)
        t0 = time.perf_counter()
        size = MIN_CHUNK
        lyapunov_pass = "auto"      # then as the last chunk says (``lyapunov_pass_for``)
        snap = MapSnapshot(self.job, spec, values, done, refine.first_stride(shape) * 2, 0, 0.0)
        for stride, cells in refine.levels(shape):
            lo = 0
            while lo < cells.size:
                if self.token.cancelled:
                    return self._end(snap, t0, cancelled=True)
                take = cells[lo:lo + size]
                t1 = time.perf_counter()
                try:
                    with self.gate.background():
                        if self.token.cancelled:
                            return self._end(snap, t0, cancelled=True)
                        out = self.evaluate({k: v[take] for k, v in points.items()},
                                            spec.config, kernel="auto",
                                            lyapunov_pass=lyapunov_pass)
                except Exception as exc:  # noqa: BLE001 - shown on the page, the server lives
                    snap.error = " ".join(str(exc).split())[:300] or type(exc).__name__
                    return self._end(snap, t0, cancelled=False)
                dt = time.perf_counter() - t1
                lyapunov_pass = lyapunov_pass_for(out)
                for n in MAP_FIELDS:
                    values[n].reshape(-1)[take] = out[n]
                flat_done[take] = True
                lo += take.size
                snap.n_done = int(np.count_nonzero(flat_done))
                if lo >= cells.size:
                    snap.stride = stride
                    if snap.first_pass_s is None:
                        snap.first_pass_s = time.perf_counter() - t0
                snap.elapsed_s = time.perf_counter() - t0
                size = next_chunk_size(size, take.size, dt, self.chunk_seconds)
                self.publish(snap)
        return self._end(snap, t0, cancelled=False, finished=True)

    def _end(self, snap: MapSnapshot, t0: float, *, cancelled: bool,
             finished: bool = False) -> MapSnapshot:
        snap.elapsed_s = time.perf_counter() - t0
        snap.cancelled, snap.finished = cancelled, finished
        self.publish(snap)
        return snap


def next_chunk_size(size: int, n: int, seconds: float, target: float) -> int:
    """The next chunk's size from the last one's rate, so that a kernel call takes ~``target``
    (a multiple of ``MIN_CHUNK``, in [MIN_CHUNK, MAX_CHUNK])."""
    if seconds <= 0 or n <= 0:
        return min(MAX_CHUNK, 2 * size)
    want = target * n / seconds
    want = min(want, 2 * size)        # grow gradually: a fast chunk may be a run of easy cells
    return int(min(MAX_CHUNK, max(MIN_CHUNK, MIN_CHUNK * round(want / MIN_CHUNK))))


_RUNNERS: "weakref.WeakSet[MapRunner]" = weakref.WeakSet()


def cancel_all() -> None:
    """Cancel every page's running map (the server is stopping)."""
    for r in list(_RUNNERS):
        r.cancel()


class MapRunner:
    """At most one map job per page: ``submit`` cancels the running one and starts the next
    (on a fresh thread, which first waits for the cancelled one to stop)."""

    def __init__(self, publish: Callable[[MapSnapshot], None], evaluate: Evaluate = evaluate_points,
                 gate: KernelGate = GATE) -> None:
        self._publish, self._evaluate, self._gate = publish, evaluate, gate
        self._lock = threading.Lock()
        self._job: MapJob | None = None
        self._thread: threading.Thread | None = None
        self._count = 0
        _RUNNERS.add(self)

    def submit(self, spec: SweepSpec) -> int:
        with self._lock:
            self.cancel_locked()
            self._count += 1
            job = MapJob(self._count, spec, self._publish, evaluate=self._evaluate, gate=self._gate)
            previous = self._thread

            def work() -> None:
                if previous is not None:
                    previous.join()
                job.run()

            self._job = job
            self._thread = threading.Thread(target=work, name=f"pilotwave-map-{job.job}",
                                            daemon=True)
            self._thread.start()
            return job.job

    def cancel_locked(self) -> None:
        if self._job is not None:
            self._job.token.cancel()

    def cancel(self) -> None:
        with self._lock:
            self.cancel_locked()

    def current(self) -> int:
        return self._count

    def cancelled(self) -> bool:
        """True when the latest job was cancelled (it may still be finishing its chunk)."""
        with self._lock:
            return self._job is not None and self._job.token.cancelled

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the latest job has ended (tests); True if it did."""
        t = self._thread
        if t is None:
            return True
        t.join(timeout)
        return not t.is_alive()
