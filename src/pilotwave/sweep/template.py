"""Creating a sweep store: its metadata and coordinates written from a lazy (dask) template
in one pass, atomically (written beside the target, then renamed into place)."""

from __future__ import annotations

import datetime as _dt
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from zarr.codecs import Crc32cCodec, ZstdCodec

from .plan import ChunkPlan
from .schema import (CHUNK_DIM, DIGEST_VAR, DONE_VAR, NAME_ATTR, STORED, StoreError, chunks_of,
                     coordinate, digest_attrs, dims_of, disk_names, done_attrs, fill_value,
                     root_attrs, shape_of, stored_dtype, variable_attrs)
from .spec import SweepSpec


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def codecs() -> dict[str, Any]:
    """Every array's bytes-to-bytes codecs: Zarr v3's default Zstandard, then a CRC-32C of the
    compressed object (checked on every read)."""
    return {"compressors": (ZstdCodec(level=0, checksum=False), Crc32cCodec())}


def create(path: Path, spec: SweepSpec, plan: ChunkPlan, chunk_size: int,
           created: str | None = None) -> dict[str, Any]:
    """Write the store's metadata and coordinates (no data) from a lazy dask template
    (``created``: the creation time to record, default now)."""
    try:
        import dask.array as da
    except ImportError:  # pragma: no cover - dask is installed with pilotwave[distributed]
        raise StoreError(path, "writing a sweep store needs dask: pip install 'dask[array]'") from None
    attrs = root_attrs(spec, plan, chunk_size, utc_now() if created is None else created)
    data: dict[str, xr.Variable] = {}
    encoding: dict[str, dict[str, Any]] = {}
    for n in STORED:
        dtype = stored_dtype(n)
        shape = shape_of(spec, n)
        # one dask chunk per variable: the template is never computed, only its metadata written
        lazy = da.full(shape, fill_value(dtype), dtype=dtype, chunks=shape)
        data[n] = xr.Variable(dims_of(spec, n), lazy, variable_attrs(n, spec.config.t_end))
        encoding[n] = {"chunks": chunks_of(plan, n), "fill_value": fill_value(dtype), **codecs()}
    data[DONE_VAR] = xr.Variable((CHUNK_DIM,), da.zeros(plan.n_chunks, dtype=np.int8,
                                                        chunks=plan.n_chunks), done_attrs())
    encoding[DONE_VAR] = {"chunks": (1,), "fill_value": 0, **codecs()}
    data[DIGEST_VAR] = xr.Variable((CHUNK_DIM,), da.zeros(plan.n_chunks, dtype=np.int64,
                                                          chunks=plan.n_chunks), digest_attrs())
    encoding[DIGEST_VAR] = {"chunks": (1,), "fill_value": 0, **codecs()}
    coords = {d: coordinate(spec, d) for d in spec.dims}
    for d in spec.dims:
        encoding[d] = dict(codecs())
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    disk = disk_names(spec)
    for n, d in disk.items():
        if d != n:
            ds[n].attrs[NAME_ATTR] = n
    ds = ds.rename({n: d for n, d in disk.items() if d != n})
    encoding = {disk[n]: e for n, e in encoding.items()}
    # Written beside the target and renamed into place, so that ``path`` is either absent or a
    # complete template, whenever the process is killed.
    parent = path.absolute().parent
    tmp = parent / f".{path.name}.creating-{uuid.uuid4().hex[:12]}"
    try:
        parent.mkdir(parents=True, exist_ok=True)
        # the caller holds the store's lock: a temporary directory left here is a dead
        # creator's (a live one would hold the lock)
        for stale in parent.glob(f".{path.name}.creating-*"):
            shutil.rmtree(stale, ignore_errors=True)
        ds.to_zarr(str(tmp), mode="w-", compute=False, zarr_format=3, consolidated=False,
                   encoding=encoding)
        if path.is_dir():
            path.rmdir()  # an empty directory (inspect_path checked)
        os.rename(tmp, path)
    except OSError as exc:
        raise StoreError(path, f"cannot create store {path}: {exc.strerror or exc}") from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return attrs
