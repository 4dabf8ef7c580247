"""Store comparisons and interruptions shared by the sweep-store tests."""

from __future__ import annotations

import json
from pathlib import Path

from pilotwave.sweep import CREATED_ATTR, open_store
import sweep_hooks as hooks


def snapshot(store: Path) -> dict[str, bytes]:
    """Every file of a store, by its path inside the store."""
    return {str(p.relative_to(store)): p.read_bytes() for p in sorted(store.rglob("*")) if p.is_file()}


def assert_same_bytes(a: Path, b: Path) -> None:
    """Every stored object byte for byte; the root metadata up to its creation time."""
    fa, fb = snapshot(a), snapshot(b)
    assert fa.keys() == fb.keys(), set(fa) ^ set(fb)
    for k in fa:
        if k == "zarr.json":
            ja, jb = json.loads(fa[k]), json.loads(fb[k])
            ja["attributes"].pop(CREATED_ATTR)
            jb["attributes"].pop(CREATED_ATTR)
            assert ja == jb
        else:
            assert fa[k] == fb[k], k


def assert_same_store(a: Path, b: Path) -> None:
    """All data variables and coordinates bitwise equal, all attributes equal except the
    creation time; and every stored object byte for byte (``assert_same_bytes``)."""
    da, db = open_store(a), open_store(b)
    assert set(da.variables) == set(db.variables)
    for v in da.variables:
        x, y = da[v].values, db[v].values
        assert x.dtype == y.dtype and x.shape == y.shape, v
        assert x.tobytes() == y.tobytes(), f"{v} differs"
        assert json.dumps(da[v].attrs, default=str) == json.dumps(db[v].attrs, default=str), v

    def strip(attrs):
        return {k: v for k, v in attrs.items() if k != CREATED_ATTR}

    assert strip(da.attrs) == strip(db.attrs)
    assert_same_bytes(a, b)


def interrupt_after_chunks(monkeypatch, n: int) -> None:
    """Make the sweep raise KeyboardInterrupt right after its n-th chunk is written."""
    written = []

    def stop() -> None:
        written.append(1)
        if len(written) == n:
            raise KeyboardInterrupt

    hooks.install(monkeypatch.setattr)
    monkeypatch.setattr(hooks, "after_chunk_written", stop)
