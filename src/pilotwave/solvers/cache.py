"""Clear pilotwave's compiled kernels when their sources change.

numba's on-disk cache (``cache=True``) checks only the source file of the function it cached,
but a kernel has code from several files compiled into it: ``lanes`` inlines ``dopri5``,
``features``, ``sincos`` and ``explog``, the models' equations inline ``sincos``, and every
kernel freezes ``layout``'s constants. An edit to one of those would leave stale machine code in
the cache. So, once per process before anything is compiled, the sources of ``solvers`` and
``model`` are hashed; when the hash differs from the one stamped beside the cache, the cached
kernels of both packages are deleted (numba recompiles them) and the new hash is stamped.

Only the in-tree ``__pycache__`` directories are handled (not a ``NUMBA_CACHE_DIR``); a
directory that cannot be written is left alone.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGES = ("solvers", "model")
STAMP = "pilotwave-kernels.stamp"


def sources_digest(root: Path) -> str:
    """SHA-256 over the names and contents of the .py files of ``PACKAGES`` under ``root``."""
    h = hashlib.sha256()
    for pkg in PACKAGES:
        for path in sorted((root / pkg).glob("*.py")):
            h.update(f"{pkg}/{path.name}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def clear_stale_kernels(root: Path | None = None) -> bool:
    """Delete the cached kernels if the sources changed since they were stamped; returns True
    when it deleted (or found nothing to keep)."""
    root = Path(__file__).resolve().parent.parent if root is None else root
    try:
        digest = sources_digest(root)
        stamp = root / "solvers" / "__pycache__" / STAMP
        if stamp.is_file() and stamp.read_text() == digest:
            return False
        for pkg in PACKAGES:
            cache = root / pkg / "__pycache__"
            if cache.is_dir():
                for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                    f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
        return True
    except OSError:
        return False
