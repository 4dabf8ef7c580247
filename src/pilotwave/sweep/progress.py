"""Progress display: a rich bar on stderr with trajectories/s and ETA, only on a terminal;
the label it carries (``labelled``); and the notice of numba compiling kernels (``on_compile``),
which the bar shows as "compiling kernels (once)" while the first kernel call compiles."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from typing import Any

from numba.core import event
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn,
                           TextColumn, TimeElapsedColumn, TimeRemainingColumn)
from rich.text import Text

_LABEL: ContextVar[str | None] = ContextVar("pilotwave_progress_label", default=None)
COMPILING = "compiling kernels (once)"
_live_bars = 0     # bars on screen now: the line notices stay quiet while one is


@contextlib.contextmanager
def labelled(label: str) -> Iterator[None]:
    """Bars made inside (``run_sweep``'s) are labelled ``label`` instead of ``sweep``."""
    token = _LABEL.set(label)
    try:
        yield
    finally:
        _LABEL.reset(token)


def bar_is_live() -> bool:
    return _live_bars > 0


@contextlib.contextmanager
def on_compile(start: Callable[[], None], end: Callable[[float], None]) -> Iterator[None]:
    """Call ``start()`` when numba starts compiling (a cache miss: a kernel loaded from the
    on-disk cache is no compilation) and ``end(seconds)`` when the outermost compilation
    finishes, for every compilation inside the block (numba's ``numba:compile`` event)."""
    class Listener(event.Listener):
        depth = 0
        t0 = 0.0

        def on_start(self, ev: Any) -> None:
            if self.depth == 0:
                self.t0 = time.perf_counter()
                start()
            self.depth += 1

        def on_end(self, ev: Any) -> None:
            self.depth -= 1
            if self.depth == 0:
                end(time.perf_counter() - self.t0)

    with event.install_listener("numba:compile", Listener()):
        yield


class NoProgress:
    """Used when stderr is not a terminal, or with ``progress=False`` / ``--json``."""

    enabled = False

    def __enter__(self) -> "NoProgress":
        return self

    def __exit__(self, *exc: Any) -> None:
        pass

    def advance(self, n: int) -> None:
        pass


class BarProgress:
    """``fig5b  ━━━━━━━━━━  12345/40401 traj  310.2 traj/s  0:00:40  ETA 0:01:30``.

    The rate (and so the ETA) counts trajectories computed by this run only: chunks found
    done in the store count as completed at the start, not as speed. While numba compiles a
    kernel the label reads ``fig5b: compiling kernels (once)``.
    """

    enabled = True

    def __init__(self, total: int, completed: int, description: str, console: Any = None,
                 unit: str = "traj") -> None:
        class RateColumn(ProgressColumn):
            def render(self, task: Any) -> Text:
                speed = task.finished_speed or task.speed
                return Text(f"-- {unit}/s" if speed is None else f"{speed:,.1f} {unit}/s",
                            style="progress.data.speed")

        self._progress = Progress(
            TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn(unit), RateColumn(), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn(), console=console or Console(stderr=True),
            speed_estimate_period=120.0, transient=False)
        self._total, self._completed, self._description = total, completed, description
        self._task = None
        self._compiling = contextlib.ExitStack()

    def __enter__(self) -> "BarProgress":
        global _live_bars
        self._progress.start()
        self._task = self._progress.add_task(self._description, total=self._total,
                                             completed=self._completed)
        self._compiling.enter_context(on_compile(
            lambda: self._relabel(f"{self._description}: {COMPILING}"),
            lambda s: self._relabel(self._description)))
        _live_bars += 1
        return self

    def __exit__(self, *exc: Any) -> None:
        global _live_bars
        _live_bars -= 1
        self._compiling.close()
        self._progress.stop()

    def _relabel(self, text: str) -> None:
        self._progress.update(self._task, description=text)

    def advance(self, n: int) -> None:
        self._progress.advance(self._task, n)


def make_progress(enabled: bool, total: int, completed: int, description: str | None = None,
                  unit: str = "traj"):
    """A bar when ``enabled`` and stderr is a terminal, else a silent stand-in. The bar is
    labelled ``description``, else the ``labelled`` label around the call, else ``sweep``."""
    if not enabled or not _stderr_is_terminal():
        return NoProgress()
    return BarProgress(total, completed, description or _LABEL.get() or "sweep", unit=unit)


def _stderr_is_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):
        return False
