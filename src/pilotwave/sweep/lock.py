"""One writer per store: an OS lock (``fcntl.flock``) on a file beside the store.

The lock file ``.NAME.lock`` sits in the store's parent directory (so that it also covers the
creation of a store that does not exist yet) and holds ``pid host`` of the holder. The lock is
taken before a store is created, resumed, repaired or replaced and held until the run ends; the
operating system releases it when the process exits in any way (``kill -9`` included), so a
stale lock file never blocks anyone. A second writer is refused at once with the holder named,
or, with ``wait``, waits for it.

``flock`` locks are advisory and local to one machine on most network file systems: the single
writer of a cluster run is the process running ``pilotwave sweep`` (the workers never write).
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

from ..errors import ParameterError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no advisory locks, one writer by convention
    fcntl = None  # type: ignore[assignment]


class StoreBusyError(ParameterError):
    """Another process holds the store's lock (the CLI exits with code 2)."""

    def __init__(self, store: Path, holder: str) -> None:
        ValueError.__init__(self, f"store {store} is in use by another writer ({holder}); wait "
                                  "for it to finish, or pass --wait to queue behind it")
        self.name, self.value, self.allowed, self.holder = "store", store, str(self), holder


def lock_path(store: Path) -> Path:
    store = Path(os.path.abspath(store))
    return store.parent / f".{store.name}.lock"


class StoreLock:
    """The exclusive lock of ``store`` (taken in the constructor; ``release`` is idempotent)."""

    POLL_S = 0.1

    def __init__(self, store: Path, wait: bool = False) -> None:
        self.path = lock_path(store)
        self._fd: int | None = None
        if fcntl is None:  # pragma: no cover
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise ParameterError("store", str(store), f"cannot create its lock file "
                                 f"{self.path}: {exc.strerror or exc}") from None
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if not wait:
                    holder = read_holder(self.path)
                    os.close(fd)
                    raise StoreBusyError(store, holder) from None
                time.sleep(self.POLL_S)
            except OSError as exc:  # a file system without locks
                os.close(fd)
                raise ParameterError("store", str(store), f"cannot lock {self.path} "
                                     f"({exc.strerror or exc}): the file system does not support "
                                     "locks; put the store on a local disk") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} host {socket.gethostname()}\n".encode())
        os.fsync(fd)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            try:
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)

    def __enter__(self) -> "StoreLock":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def read_holder(path: Path) -> str:
    """``pid N host H`` of the lock's holder (it writes it right after locking: retried briefly)."""
    for _ in range(20):
        try:
            text = path.read_text().strip()
        except OSError:
            text = ""
        if text:
            return text
        time.sleep(0.01)
    return "holder unknown"
