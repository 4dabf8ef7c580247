"""Opening sweep stores for reading, with the named errors of a bad path or a damaged store
(docs/sweeps.md, "Integrity"): shared by the CLI, the plots, the paper's report and the
browser app."""

from __future__ import annotations

import os
from pathlib import Path

import xarray as xr

from ..errors import ParameterError
from .integrity import REPAIR_HINT, verify
from .store import STORE_FORMAT, StoreError, group_attrs, open_store, store_kind

# names that say "a file of another kind" (data, text, figures): refused as a sweep store
# (always a Zarr directory)
NOT_A_STORE_SUFFIXES = (".nc", ".nc4", ".netcdf", ".h5", ".hdf5", ".csv", ".json", ".txt",
                        ".npy", ".npz", ".png", ".pdf", ".svg")


def open_sweep(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a stored sweep (Zarr directory, or NetCDF file) (for reading)."""
    path = os.fspath(path)
    if os.path.isfile(path) and path.endswith((".nc", ".nc4", ".netcdf")):
        return xr.open_dataset(path)
    return open_store(path)


def check_store_path(path: Path) -> Path:
    """``path`` if it can name a sweep store (a Zarr directory, not a NetCDF/CSV/figure file)."""
    if path.suffix.lower() in NOT_A_STORE_SUFFIXES:
        raise ParameterError("store", str(path), "is a Zarr directory: name it *.zarr, not "
                             f"*{path.suffix}")
    return path


def check_intact(store: Path) -> None:
    """The named error, with the repair command, when a sweep store fails verification (a
    deleted, altered or moved chunk, or edited metadata: docs/sweeps.md, "Integrity")."""
    if store_kind(store) != "sweep" or group_attrs(store).get("pilotwave_format") != STORE_FORMAT:
        return   # a store of an earlier format has no digests: read as it is
    try:
        damage = verify(store)
    except StoreError as exc:
        raise ParameterError("store", str(store), str(exc)) from None
    if damage:
        raise ParameterError("store", str(store), f"is damaged: {damage.describe()}; repair it "
                             f"with: {REPAIR_HINT} {store}")


def open_sweep_store(store: Path) -> xr.Dataset:
    """The sweep Dataset of ``store`` (lazily), or the named error when it is missing or is not
    a readable pilotwave sweep store."""
    if not store.exists():
        raise ParameterError("store", str(store), "does not exist")
    check_intact(store)
    try:
        ds = open_sweep(store)
    except Exception as exc:  # not a Zarr store, or not a pilotwave sweep
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ParameterError("store", str(store), f"is not a readable sweep store ({why})") from None
    if "behavior" not in ds:
        raise ParameterError("store", str(store), "is not a sweep store (no 'behavior' variable: "
                             "samples of `pilotwave simulate --out`?)")
    return ds
