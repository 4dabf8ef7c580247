"""The private zarr API the sweep store uses, named in one place, with the reason.

Why: a chunk's ~30 variables are written (and, by ``verify``, read) in one call of zarr's
event loop, concurrently, instead of one blocking call per array; that made chunk writes
several times faster (docs/architecture.md, "Sweeps"), and zarr has no public API for it. Two
private names are used: ``zarr.core.sync.sync`` (zarr's runner of a coroutine on its event
loop) and ``Array._async_array`` (the ``AsyncArray`` behind an ``Array``).

Checked on: zarr 3.1.6 (the version in this venv, `pip show zarr`), the only one run here;
pyproject.toml allows zarr >= 3.0. On a zarr without them, ``sync`` is None and ``async_array``
returns None: the store falls back to the public per-array writes (the same bytes, slower).
"""

from __future__ import annotations

from typing import Any

try:  # zarr's own event-loop runner (zarr >= 3.0)
    from zarr.core.sync import sync
except ImportError:  # pragma: no cover - another zarr: the public per-array path is used
    sync = None


def async_array(array: Any) -> Any:
    """The ``AsyncArray`` behind a zarr ``Array``, or None where zarr has no such attribute."""
    return getattr(array, "_async_array", None)
