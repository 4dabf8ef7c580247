"""The sweep store: a Zarr (v3) group written and read through xarray, and its in-memory twin.

What the store holds (names, dtypes, attributes, flags) is ``schema.py``; its creation from a
lazy template ``template.py``. The Zarr chunks of every variable are the plan's chunks
(``plan.py``), so a chunk's results are one object per variable.

Writes: the store is created once with ``to_zarr(compute=False)``, which writes metadata and
coordinates only; each chunk is then written into its region (the bytes of
``to_zarr(region=...)``, see ``ZarrStore.write``) and only afterwards its ``chunk_done`` flag.
Zarr's local store writes every object atomically (temporary file + rename), so a killed writer
leaves complete objects plus, at worst, stray ``*.partial`` files, which a resume deletes. One
process writes a store at a time (``lock.py``: the lock is taken before the store is created,
resumed, repaired or replaced, and held until ``close``). A resume verifies the store and
repairs what is damaged (``integrity.verify``). Metadata, including ``created``, is written
once at creation and never again: a resumed store is byte-for-byte the store an uninterrupted
run of the same command would have written at the same creation time.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import shutil
import uuid
from pathlib import Path
from collections.abc import Iterator
from typing import Any

import numpy as np
import xarray as xr
import zarr

from .. import __version__
from ._zarr import async_array, sync
from .integrity import REPAIR_HINT, Damage, verify
from .lock import StoreLock
from .plan import Chunk, ChunkPlan
from .schema import (CHUNK_DIM, CREATED_ATTR, DIGEST_VAR, DONE_SLAB, DONE_VAR, HASH_ATTR,
                     MAXIMA_VAR, NAME_ATTR, STORE_FORMAT, STORED, SpecMismatchError, StoreError,
                     attrs_hash, chunk_digest, coordinate, digest_attrs, dims_of, disk_names,
                     done_attrs, fill_value, group_attrs, read_attrs, root_attrs, shape_of,
                     stored_dtype, variable_attrs)
from .spec import SPEC_FORMAT, SweepSpec
from .template import create, utc_now


class MemoryStore:
    """The store without a file: numpy arrays of the full grid (``run_sweep(store=None)``)."""

    path = None

    def __init__(self, spec: SweepSpec, plan: ChunkPlan, chunk_size: int) -> None:
        self.spec, self.plan = spec, plan
        self.attrs = root_attrs(spec, plan, chunk_size, utc_now())
        self.arrays = {n: np.full(shape_of(spec, n), fill_value(stored_dtype(n)), stored_dtype(n))
                       for n in STORED}
        self.flags = np.zeros(plan.n_chunks, dtype=np.int8)
        self.digests = np.zeros(plan.n_chunks, dtype=np.int64)
        self.resumed = False
        self.damage = None

    def close(self) -> None:
        pass

    def done(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        return self.flags[start:stop].astype(bool)

    def write(self, chunk: Chunk, arrays: dict[str, np.ndarray]) -> None:
        for n in STORED:
            a = self.arrays[n]
            a[chunk.region] = arrays[n].reshape(chunk.shape + a.shape[len(chunk.shape):])
        self.digests[chunk.index] = digest_of(chunk, arrays)
        self.flags[chunk.index] = 1

    def dataset(self) -> xr.Dataset:
        t_end = self.spec.config.t_end
        data = {n: xr.Variable(dims_of(self.spec, n), self.arrays[n], variable_attrs(n, t_end))
                for n in STORED}
        data[DONE_VAR] = xr.Variable((CHUNK_DIM,), self.flags, done_attrs())
        data[DIGEST_VAR] = xr.Variable((CHUNK_DIM,), self.digests, digest_attrs())
        coords = {d: coordinate(self.spec, d) for d in self.spec.dims}
        return xr.Dataset(data, coords=coords, attrs=dict(self.attrs))

    def counts(self) -> np.ndarray:
        return bincount(self.arrays["behavior"])


def done_slabs(store: "MemoryStore | ZarrStore") -> Iterator[tuple[int, np.ndarray]]:
    """(first chunk index, done flags) of consecutive slabs of at most ``DONE_SLAB`` chunks."""
    n = store.plan.n_chunks
    for start in range(0, n, DONE_SLAB):
        yield start, store.done(start, min(n, start + DONE_SLAB))


def done_summary(store: "MemoryStore | ZarrStore") -> tuple[int, int]:
    """(chunks done, points in them), read slab by slab."""
    chunks = points = 0
    for start, flags in done_slabs(store):
        idx = start + np.flatnonzero(flags)
        chunks += idx.size
        points += store.plan.chunk_sizes(idx)
    return chunks, points


def todo_chunks(store: "MemoryStore | ZarrStore") -> Iterator[Chunk]:
    """The chunks not done, in plan order, found lazily slab by slab."""
    for start, flags in done_slabs(store):
        for i in np.flatnonzero(~flags):
            yield store.plan[start + int(i)]


def digest_of(chunk: Chunk, arrays: dict[str, np.ndarray]) -> np.int64:
    """The digest of one chunk's results as ``compute_chunk`` returns them (flat per point)."""
    data = {n: arrays[n].reshape(chunk.shape + arrays[n].shape[1:]) for n in STORED}
    return chunk_digest(chunk.index, data, STORED, {n: stored_dtype(n) for n in STORED})


def bincount(behavior: np.ndarray) -> np.ndarray:
    b = np.asarray(behavior).reshape(-1).astype(np.int64)
    return np.bincount(b[b >= 0], minlength=8)


class ZarrStore:
    """A sweep store on the local file system (a directory holding a Zarr v3 group)."""

    def __init__(self, path: str | os.PathLike, spec: SweepSpec, plan: ChunkPlan,
                 attrs: dict[str, Any], resumed: bool) -> None:
        self.path = Path(path)
        self.spec, self.plan, self.attrs, self.resumed = spec, plan, attrs, resumed
        self._group = zarr.open_group(str(self.path), mode="r+", zarr_format=3)
        self._disk = disk_names(spec)
        self._done = self._group[DONE_VAR]
        self._digest = self._group[DIGEST_VAR]
        self.damage: Damage | None = None   # what a resume found damaged and repaired
        self._arrays = {n: self._group[self._disk[n]] for n in STORED}
        handles = {n: async_array(a) for n, a in self._arrays.items()}
        self._async = (handles if sync is not None and all(h is not None for h in handles.values())
                       else None)
        self._dims = {n: dims_of(spec, n) for n in STORED}

    # -- opening -------------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, spec: SweepSpec, chunk_size: int | None,
             default_chunk_size: int, overwrite: bool = False, wait: bool = False) -> "ZarrStore":
        """Create the store, or reopen it for resuming after checking that it holds ``spec``.

        The store's lock (``lock.StoreLock``) is taken first and held until ``close``: a second
        writer is refused (or, with ``wait``, waits), so the checks below and the creation or
        replacement run in one process at a time."""
        path = Path(os.fspath(path))
        refuse_foreign(path)  # before taking a lock beside something that is not ours
        lock = StoreLock(path, wait=wait)
        try:
            state = store_kind(path)
            refuse_foreign(path, state)
            if state == "sweep" and overwrite:
                replace_store(path)
                state = "absent"
            if state == "sweep":
                attrs = read_attrs(path)
                size = check_same_sweep(path, attrs, spec, chunk_size)
                plan = ChunkPlan.for_grid(spec.shape, size)
                remove_partials(path)
                damage = verify(path, spec, repair=True)
                store = cls(path, spec, plan, read_attrs(path), resumed=True)
                store.damage = damage
            else:
                size = default_chunk_size if chunk_size is None else chunk_size
                plan = ChunkPlan.for_grid(spec.shape, size)
                attrs = create(path, spec, plan, size)
                store = cls(path, spec, plan, attrs, resumed=False)
        except BaseException:
            lock.release()
            raise
        store._lock = lock
        return store

    def close(self) -> None:
        """Release the store's lock (also released by the OS if the process dies)."""
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock.release()
            self._lock = None

    # -- the store protocol ----------------------------------------------------------------
    def done(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """The done flags of chunks ``start:stop`` (read in slabs by ``done_slabs``)."""
        return np.asarray(self._done[start:stop]) == 1

    def write(self, chunk: Chunk, arrays: dict[str, np.ndarray]) -> None:
        """Write one chunk's results, then its done flag.

        The region goes straight into the Zarr arrays that xarray created, all variables
        concurrently. Every variable's xarray encoding is the identity (no scale, offset or
        dtype change; the float fill value is NaN), so the objects written are byte for byte
        those of ``write_with_xarray`` (``to_zarr(region=...)``; tests/test_sweep.py checks
        this), at a quarter of the cost: 26 region writes through xarray take ~60-100 ms per
        chunk, which was most of the store overhead of a 64 x 64 sweep at the paper preset.
        """
        data = {n: arrays[n].reshape(chunk.shape + arrays[n].shape[1:]) for n in STORED}
        if self._async is not None:
            sync(_write_all(self._async, chunk.region, data))
        else:  # pragma: no cover - another zarr: the public API, one variable at a time
            for n in STORED:
                self._arrays[n][chunk.region] = data[n]
        self._digest[chunk.index] = digest_of(chunk, arrays)
        self._done[chunk.index] = 1

    def write_with_xarray(self, chunk: Chunk, arrays: dict[str, np.ndarray]) -> None:
        """``write`` as an xarray region write (the reference the fast path is checked against)."""
        data = {n: (self._dims[n], arrays[n].reshape(chunk.shape + arrays[n].shape[1:]))
                for n in STORED}
        region = {self._disk[d]: r for d, r in zip(self.spec.dims, chunk.region)}
        renamed = {n: d for n, d in self._disk.items() if d != n}
        xr.Dataset(data).rename(renamed).to_zarr(str(self.path), region=region, mode="r+",
                                                    zarr_format=3, consolidated=False)
        self._digest[chunk.index] = digest_of(chunk, arrays)
        self._done[chunk.index] = 1

    def dataset(self) -> xr.Dataset:
        return open_store(self.path)

    def counts(self) -> np.ndarray:
        """Behaviour counts over the whole store, read in slabs (memory bounded)."""
        beh = self._group["behavior"]
        total = np.zeros(8, dtype=np.int64)
        rows = max(1, (1 << 22) // max(1, math.prod(beh.shape[1:])))
        for i in range(0, beh.shape[0], rows):
            total += bincount(beh[i:i + rows])
        return total


async def _write_all(arrays: dict[str, Any], region: tuple[slice, ...],
                     data: dict[str, np.ndarray]) -> None:
    await asyncio.gather(*(arrays[n].setitem(region, data[n]) for n in data))


def open_store(path: str | os.PathLike) -> xr.Dataset:
    """Open a sweep store lazily (nothing is read until a variable's values are used; every
    object read is checked against its CRC-32C). Raises ``StoreError`` when the root attributes
    no longer match their recorded hash (``spec_sha256``)."""
    check_attrs_hash(Path(os.fspath(path)))
    ds = xr.open_dataset(os.fspath(path), engine="zarr", consolidated=False, chunks=None,
                         zarr_format=3)
    real = {k: v.attrs[NAME_ATTR] for k, v in ds.variables.items() if NAME_ATTR in v.attrs}
    if real:
        ds = ds.rename(real)
        for n in real.values():
            del ds[n].attrs[NAME_ATTR]
    order = [n for n in STORED + (DONE_VAR, DIGEST_VAR) if n in ds.data_vars]
    ds = ds[order + [n for n in ds.data_vars if n not in order]]
    for n in ("behavior", DONE_VAR):  # JSON attributes come back as lists; CF wants the dtype
        if n in ds and "flag_values" in ds[n].attrs:
            ds[n].attrs["flag_values"] = np.asarray(ds[n].attrs["flag_values"], dtype=ds[n].dtype)
    return ds


def check_attrs_hash(path: Path) -> None:
    """Raise ``StoreError`` if a sweep store's root attributes were edited (a store of an
    earlier format, without ``spec_sha256``, is not checked)."""
    try:
        attrs = group_attrs(path)
    except (OSError, ValueError):
        return   # not a readable group: xarray says why
    if HASH_ATTR in attrs and attrs_hash(attrs, (CREATED_ATTR,)) != attrs[HASH_ATTR]:
        raise StoreError(path, f"store {path} is damaged: its attributes were edited "
                               f"({HASH_ATTR} does not match); repair it with: {REPAIR_HINT} "
                               f"{path}")


def store_kind(path: Path) -> str:
    """What is at ``path``: "absent", "empty" (an empty directory), "sweep" (a pilotwave sweep
    store: its attributes say so), "zarr" (another Zarr store) or "other"."""
    if not path.exists() and not path.is_symlink():
        return "absent"
    if path.is_dir() and not path.is_symlink():
        if (path / "zarr.json").is_file():
            return "sweep" if is_sweep_store(path) else "zarr"
        if not any(path.iterdir()):
            return "empty"
    return "other"


def refuse_foreign(path: Path, state: str | None = None) -> None:
    """Raise ``StoreError`` unless ``path`` is absent, an empty directory or a sweep store:
    nothing else is ever written into, replaced or deleted (whatever ``--overwrite`` says)."""
    state = store_kind(path) if state is None else state
    if state == "other":
        raise StoreError(path, f"store {path} exists and is not a Zarr store; refusing to "
                               "touch it (choose another --store)")
    if state == "zarr":
        raise StoreError(path, f"store {path} is a Zarr store but not a pilotwave sweep store; "
                               "refusing to touch it (choose another --store)")


def replace_store(path: Path) -> None:
    """Delete the sweep store at ``path`` (``--overwrite``; the caller holds its lock): renamed
    aside first, so that ``path`` is never half deleted."""
    trash = path.absolute().parent / f".{path.name}.replaced-{uuid.uuid4().hex[:12]}"
    os.rename(path, trash)
    shutil.rmtree(trash, ignore_errors=True)


def is_sweep_store(path: Path) -> bool:
    """True for a pilotwave sweep store of any format version (never to be replaced by
    anything but a sweep): a Zarr group whose attributes say so, holding only Zarr nodes
    (directories) beside its ``zarr.json``."""
    try:
        if "pilotwave_format" not in group_attrs(path):
            return False
        return all(p.is_dir() or p.name == "zarr.json" for p in path.iterdir())
    except (OSError, ValueError, AttributeError):
        return False


def check_same_sweep(path: Path, attrs: dict[str, Any], spec: SweepSpec,
                     chunk_size: int | None) -> int:
    """Raise ``SpecMismatchError`` unless the store holds ``spec``; returns its chunk size."""
    if attrs.get("pilotwave_version") != __version__:
        raise SpecMismatchError(path, "pilotwave_version", attrs.get("pilotwave_version"), __version__)
    try:
        stored = json.loads(attrs["spec"])
    except ValueError:
        raise StoreError(path, f"store {path} has an unreadable 'spec' attribute; use --overwrite "
                               "to replace it") from None
    here = json.loads(json.dumps(spec.canonical()))  # keys in definition order, for messages
    diff = spec_difference(stored, here)
    if diff is not None:
        raise SpecMismatchError(path, *diff)
    size = int(attrs.get("chunk_size", -1))
    if chunk_size is not None and chunk_size != size:
        raise SpecMismatchError(path, "chunk_size (--chunk-size)", size, chunk_size)
    return size


def spec_difference(stored: dict[str, Any], here: dict[str, Any]) -> tuple[str, str, str] | None:
    """The first difference between two canonical specifications, as (field, in store, here)."""
    if stored == here:
        return None
    s_axes, h_axes = stored.get("axes", []), here.get("axes", [])
    s_dims = [a.get("name") for a in s_axes]
    h_dims = [a.get("name") for a in h_axes]
    if s_dims != h_dims:
        return "the swept quantities", "(" + ", ".join(map(str, s_dims)) + ")", \
            "(" + ", ".join(map(str, h_dims)) + ")"
    for a, b in zip(s_axes, h_axes):
        if a != b:
            return f"--vary {a['name']}", _describe_axis(a), _describe_axis(b)
    sf, hf = stored.get("fixed", {}), here.get("fixed", {})
    for k in sorted(set(sf) | set(hf)):
        if sf.get(k) != hf.get(k):
            return f"--{k}", _show(sf.get(k, "not given")), _show(hf.get(k, "not given"))
    for path, a, b in _walk(stored, here, ()):
        if path and path[0] in ("axes", "fixed"):
            continue
        name = path[-1] if path else "format"
        if len(path) >= 2 and path[-2] == "thresholds":
            name = f"threshold {name}"
        elif name in ("t_end", "dt_out"):
            name = f"{name} (--{name.replace('_', '-')})"
        return name, _show(a), _show(b)
    return "the specification", "different", "different"


def _walk(a: Any, b: Any, path: tuple[str, ...]):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(b) + [k for k in a if k not in b]:
            yield from _walk(a.get(k, "absent"), b.get(k, "absent"), path + (k,))
    elif a != b:
        yield path, a, b


def _show(v: Any) -> str:
    return repr(v) if isinstance(v, str) else json.dumps(v)


def _describe_axis(a: dict[str, Any]) -> str:
    if "n" in a:
        return f"{a['name']}={a['start']!r}:{a['stop']!r}:{a['n']}"
    vals = a.get("values", [])
    shown = ",".join(repr(v) for v in vals[:6])
    return f"{a['name']}={shown}" + (f",... ({len(vals)} values)" if len(vals) > 6 else "")


def remove_partials(path: Path) -> int:
    """Delete temporary files that a killed writer can leave (``*.partial``; the caller holds
    the store's lock, so no live writer owns one)."""
    n = 0
    for root, _dirs, files in os.walk(path):
        for f in files:
            if f.endswith(".partial"):
                os.unlink(os.path.join(root, f))
                n += 1
    return n


__all__ = ["CREATED_ATTR", "DONE_VAR", "MAXIMA_VAR", "MemoryStore", "STORED", "STORE_FORMAT", "SPEC_FORMAT",
           "SpecMismatchError", "StoreError", "ZarrStore", "open_store", "stored_dtype"]
