"""The hand-over of map snapshots from the worker thread to the page: latest only, throttled.

A map job publishes a snapshot after every chunk (``jobs.MapJob``); drawing one costs the
server's event loop and the browser CPU that the map's kernel, on the same cores, would rather
have (benchmarks/RESULTS.md: Chromium took 0.6-1.25 of the 2 cores while each snapshot was
drawn). So the event loop draws only the latest snapshot, at most once per REDRAW_S, except a
new job's first snapshot, the first one of each completed refinement level ("level") and a job's
last one (finished, cancelled or failed), drawn at once. Once a second (not twice) took ~0.7 s
of Chromium's CPU off a 64 x 64 map (benchmarks/RESULTS.md, "Another machine, and the
variational equations' second sine").
A mailbox made ``held`` keeps the latest snapshot undrawn until ``release``: the page's first
map is computed while the browser loads the page, and drawn once it has loaded.
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable

REDRAW_S = 1.0      # least time between two drawn snapshots of a map being computed


class LatestSnapshot:
    """A one-slot mailbox between a worker thread (``put``) and a Bokeh document's event loop,
    which calls ``draw(data)``; ``draw`` returns False when it did not draw (a superseded job)."""

    def __init__(self, doc, draw: Callable[[dict[str, Any]], bool],
                 redraw_s: float = REDRAW_S, held: bool = False) -> None:
        self.doc = doc
        self.held = held
        self.draw = draw
        self.redraw_s = redraw_s
        self._lock = threading.Lock()
        self._pending: dict[str, Any] | None = None
        self._last_draw = -redraw_s     # time.monotonic() of the last drawn snapshot
        self._drawn_job = -1            # the job of the last drawn snapshot
        self._drawn_level = -1          # and its finest complete level
        self._timer = False             # a timer will take the pending snapshot

    def put(self, data: dict[str, Any]) -> None:
        """Worker thread: ``data`` has "job", "level" (the finest complete level) and "last"
        (the job's final snapshot). A callback
        per snapshot (each takes the latest one, or nothing if it was taken), so that no
        snapshot waits on an earlier callback that was never run;
        ``Document.add_next_tick_callback`` is the one Document method safe from another
        thread."""
        with self._lock:
            self._pending = data
        self.doc.add_next_tick_callback(self._take)

    def release(self) -> None:
        """Event loop: end ``held``, drawing the snapshot that waited, if any."""
        self.held = False
        self._take()

    def _take(self) -> None:
        """Event loop: draw the pending snapshot if it is due, else set a timer for when it is."""
        if self.held:
            return
        wait = self._last_draw + self.redraw_s - time.monotonic()
        with self._lock:
            data = self._pending
            due = data is not None and (wait <= 0.0 or data["last"]
                                        or data["job"] != self._drawn_job
                                        or data["level"] != self._drawn_level)
            if due:
                self._pending = None
        if data is None:
            return
        if not due:
            if not self._timer:
                self._timer = True
                self.doc.add_timeout_callback(self._on_timer, int(1000 * wait) + 1)
            return
        if self.draw(data):
            self._last_draw = time.monotonic()
            self._drawn_job = data["job"]
            self._drawn_level = data["level"]

    def _on_timer(self) -> None:
        self._timer = False
        self._take()
