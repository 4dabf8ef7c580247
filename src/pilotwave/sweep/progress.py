"""Progress display: a rich bar on stderr with trajectories/s and ETA, only on a terminal."""

from __future__ import annotations

import sys
from typing import Any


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
    """``sweep  ━━━━━━━━━━  12345/40401 traj  310.2 traj/s  0:00:40  ETA 0:01:30``.

    The rate (and so the ETA) counts trajectories computed by this run only: chunks found
    done in the store count as completed at the start, not as speed.
    """

    enabled = True

    def __init__(self, total: int, completed: int, description: str, console: Any = None) -> None:
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn,
                                   TextColumn, TimeElapsedColumn, TimeRemainingColumn)
        from rich.text import Text

        class RateColumn(ProgressColumn):
            def render(self, task: Any) -> Text:
                speed = task.finished_speed or task.speed
                return Text("-- traj/s" if speed is None else f"{speed:,.1f} traj/s",
                            style="progress.data.speed")

        self._progress = Progress(
            TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("traj"), RateColumn(), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn(), console=console or Console(stderr=True),
            speed_estimate_period=120.0, transient=False)
        self._total, self._completed, self._description = total, completed, description
        self._task = None

    def __enter__(self) -> "BarProgress":
        self._progress.start()
        self._task = self._progress.add_task(self._description, total=self._total,
                                             completed=self._completed)
        return self

    def __exit__(self, *exc: Any) -> None:
        self._progress.stop()

    def advance(self, n: int) -> None:
        self._progress.advance(self._task, n)


def make_progress(enabled: bool, total: int, completed: int, description: str = "sweep"):
    """A bar when ``enabled`` and stderr is a terminal, else a silent stand-in."""
    if not enabled or not _stderr_is_terminal():
        return NoProgress()
    return BarProgress(total, completed, description)


def _stderr_is_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):
        return False
