"""Where pilotwave's compiled kernels are cached, and when they are stale.

numba's on-disk cache (``cache=True``) stamps a cached function with a hash of its own source
file, but a kernel has code from several files compiled into it: ``lanes`` inlines ``dopri5``,
``features``, ``sincos`` and ``explog``, the models' equations inline ``sincos``, and every
kernel freezes ``layout``'s constants. An edit to one of those would leave stale machine code in
the cache. So ``install`` puts three locators of its own in front of numba's (for pilotwave's
files only; numba's own order and places otherwise): the same directories as numba's
user-provided (``NUMBA_CACHE_DIR``), in-tree (``__pycache__`` beside the source, when it is
writable) and user-wide (``~/.cache/numba``, used when the package directory is not writable,
e.g. a read-only install) locators, with a stamp that adds a hash of every source of
``numerics``, ``solvers`` and ``model`` (``sources_digest``). A changed source makes every
kernel's index stale, wherever it lives, and numba recompiles; identical sources (a reinstall
of the same version, which rewrites the files with new times) keep the cache.

Across processes: numba's ``IndexDataCacheFile.save`` reads the index, picks the first free
data-file number and writes the index, then the data, with no lock. Two processes saving two
different overloads of one function at once (the low-memory and the full model's lane kernel,
compiled by ``reproduce``'s two warm-up workers, ``pilotwave/warmup.py``) can both pick
``.1.nbc``: the index then names one key and the file holds the other's machine code, which a
later process would load for the wrong signature. ``install`` also wraps ``save`` and ``load``
in a lock on a file beside the index (``fcntl.flock``: exclusive to save, shared to load;
where there is no ``fcntl``, or the lock file cannot be made, numba's own behaviour).

When: ``install`` only registers the locators, at import (numba fixes a function's locator when
its decorator runs, so this must precede the first ``cache=True`` decorator); it reads and
deletes nothing. The sources are hashed when a kernel is first looked up in the cache.

This module is the adapter for numba's caching internals (checked on numba 0.68.1): the
``numba.core.caching`` locator classes (with a numba that lacks them, ``install`` does nothing
and numba's own stamps apply: kernels are then only refreshed when their own file changes,
delete ``__pycache__`` after editing an inlined file), and a dispatcher's ``_set_uuid``
(``stabilise_cache_identity``: the kernels take ``rhs``/``jvp`` as arguments, and numba keys
their cache entries on those functions' identities, random per process unless set).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import os
import sys
import time
from pathlib import Path
from typing import Iterator

PACKAGES = ("numerics", "solvers", "model")
ROOT = Path(__file__).resolve().parent.parent


def sources_digest(root: Path = ROOT) -> str:
    """SHA-256 over the names and contents of the .py files of ``PACKAGES`` under ``root``."""
    h = hashlib.sha256()
    for pkg in PACKAGES:
        for path in sorted((root / pkg).glob("*.py")):
            h.update(f"{pkg}/{path.name}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def _digest() -> str:
    return sources_digest(ROOT)


def _ours(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(ROOT)
    except (OSError, ValueError):
        return False


def _stamped(base):
    """A subclass of numba's locator ``base`` for pilotwave's files, stamped with the digest."""

    class Stamped(base):
        def get_source_stamp(self):
            return ("pilotwave-kernels", super().get_source_stamp(), _digest())

        @classmethod
        def from_function(cls, py_func, py_file):
            return super().from_function(py_func, py_file) if _ours(py_file) else None

    Stamped.__name__ = Stamped.__qualname__ = f"Pilotwave{base.__name__}"
    return Stamped


@contextlib.contextmanager
def _index_lock(index_path: str, exclusive: bool) -> Iterator[None]:
    """Hold an ``flock`` on ``index_path + ".lock"`` (nothing where that is impossible)."""
    try:
        import fcntl
        fd = os.open(index_path + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    except (ImportError, OSError):
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield
    finally:
        os.close(fd)        # releases the lock


def _locked(method, exclusive: bool):
    @functools.wraps(method)
    def under_lock(self, *args):
        with _index_lock(self._index_path, exclusive):
            return method(self, *args)

    under_lock.pilotwave_locked = True
    return under_lock


def lock_index_files(cls) -> None:
    """Make ``cls`` (numba's ``IndexDataCacheFile``) save under an exclusive lock and load under
    a shared one (once)."""
    if not getattr(cls.save, "pilotwave_locked", False):
        cls.save = _locked(cls.save, exclusive=True)
        cls.load = _locked(cls.load, exclusive=False)


def install() -> bool:
    """Put the stamped locators first in numba's list, and the index lock on numba's cache
    files (once); True when they are in place."""
    try:
        from numba.core import caching as C
        impl = C.CacheImpl if hasattr(C, "CacheImpl") else C._CacheImpl   # numba >= / < 0.61
        bases = tuple(getattr(C, name) if hasattr(C, name) else getattr(C, "_" + name)
                      for name in ("UserProvidedCacheLocator", "InTreeCacheLocator",
                                   "UserWideCacheLocator"))
    except (ImportError, AttributeError):  # pragma: no cover - another numba
        return False
    if hasattr(C, "IndexDataCacheFile"):
        lock_index_files(C.IndexDataCacheFile)
    if any(getattr(c, "__name__", "").startswith("Pilotwave") for c in impl._locator_classes):
        return True
    impl._locator_classes = [_stamped(b) for b in bases] + list(impl._locator_classes)
    return True


def cache_dir_of(dispatcher) -> str | None:
    """The directory in which numba caches ``dispatcher`` (None: not cached)."""
    cache = getattr(dispatcher, "_cache", None)
    impl = getattr(cache, "_impl", None)
    loc = getattr(impl, "locator", None)
    return loc.get_cache_path() if loc is not None else None


class _CompileNotice:
    """A numba event listener that says on stderr when one of pilotwave's kernels is being
    compiled (it is not when it loads from the cache) and how long that took."""

    def __init__(self) -> None:
        self.depth = 0
        self.t0 = 0.0
        self.name = ""

    def on_start(self, ev) -> None:
        if self.depth == 0:
            py = getattr(ev.data.get("dispatcher"), "py_func", None)
            self.name = getattr(py, "__qualname__", "") if getattr(
                py, "__module__", "").startswith("pilotwave") else ""
            self.t0 = time.perf_counter()
            if self.name:
                self.write(f"pilotwave: compiling kernels (once; cached on disk for later "
                           f"runs): {self.name} ...")
        self.depth += 1

    def on_end(self, ev) -> None:
        self.depth -= 1
        if self.depth == 0 and self.name:
            self.write(f"pilotwave: compiled {self.name} in {time.perf_counter() - self.t0:.0f} s")

    @staticmethod
    def write(line: str) -> None:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()


_notice: list = []


def announce_compilation() -> None:
    """From now on, print a line on stderr when a pilotwave kernel starts and ends compiling
    (the CLI turns this on: a first run compiles for a minute or more)."""
    if _notice:
        return
    try:
        from numba.core import event
    except ImportError:  # pragma: no cover
        return
    listener = type("CompileNotice", (_CompileNotice, event.Listener), {})()
    event.register("numba:compile", listener)
    _notice.append(listener)


def stabilise_cache_identity(fn):
    """Give the jitted function ``fn`` a deterministic numba identity, so that kernels compiled
    for it are found in numba's on-disk cache by later processes (numba keys a kernel's cache entry on the identity of every function it takes; by default a
    random one per process).

    Left alone (the kernel still works, it is only recompiled per process): functions that
    already have an identity, closures and local functions (two of them can share a name),
    functions without a source file, and any numba version without this internal hook.
    """
    try:
        if getattr(fn, "_MemoMixin__uuid", "") is not None:
            return
        py = fn.py_func
        if py.__closure__ is not None or "<locals>" in py.__qualname__:
            return
        path = inspect.getsourcefile(py)
        if path is None:
            return
        code = py.__code__
        digest = hashlib.sha256(code.co_code + repr(code.co_consts).encode()
                                + repr(code.co_names).encode()).hexdigest()[:20]
        fn._set_uuid(f"pilotwave-stable:{py.__module__}.{py.__qualname__}:"
                     f"{_file_digest(path)}:{digest}")
    except Exception:  # pragma: no cover - a numba without the hook: recompile per process
        return


@functools.lru_cache(maxsize=None)
def _file_digest(path: str) -> str:
    """SHA-256 (20 hex digits) of a source file's contents (read once per process)."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:20]
