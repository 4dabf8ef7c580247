"""Checks of command-line inputs that several commands share (figure paths, output files,
sweep stores)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError

if TYPE_CHECKING:       # xarray is imported where a store is opened (it takes ~1 s)
    import xarray as xr

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def check_figure_path(option: str, path: Path) -> Path:
    """``path`` if it names a figure file matplotlib writes, else the named error."""
    if path.suffix not in FIGURE_SUFFIXES:
        raise ParameterError(option, str(path), f"must end in one of {', '.join(FIGURE_SUFFIXES)}")
    return path


SAMPLE_SUFFIXES = (".nc", ".csv", ".zarr")
# names that say "a file of another kind": refused as a sweep store (always a Zarr directory)
NOT_A_STORE_SUFFIXES = (".nc", ".nc4", ".netcdf", ".h5", ".hdf5", ".csv", ".json", ".txt",
                        ".npy", ".npz") + FIGURE_SUFFIXES


def check_samples_path(option: str, path: Path, overwrite: bool) -> Path:
    """``path`` if trajectory samples may be written there: a known suffix, and nothing there
    yet unless ``overwrite`` (which still never replaces a sweep store or a plain directory)."""
    if path.suffix not in SAMPLE_SUFFIXES:
        raise ParameterError(option, str(path), f"must end in one of {', '.join(SAMPLE_SUFFIXES)}")
    from ..sweep.store import is_sweep_store

    if not path.exists() and not path.is_symlink():
        return path
    if is_sweep_store(path):
        raise ParameterError(option, str(path), "is a sweep store: never replaced by samples "
                             "(choose another path)")
    if path.is_dir() and not (path / "zarr.json").is_file():
        raise ParameterError(option, str(path), "is a directory that is not a Zarr store: "
                             "not replaced")
    if not overwrite:
        raise ParameterError(option, str(path), "exists (pass --overwrite to replace it)")
    return path


def check_store_path(path: Path) -> Path:
    """``path`` if it can name a sweep store (a Zarr directory, not a NetCDF/CSV/figure file)."""
    if path.suffix.lower() in NOT_A_STORE_SUFFIXES:
        raise ParameterError("store", str(path), "is a Zarr directory: name it *.zarr, not "
                             f"*{path.suffix}")
    return path


def open_sweep_store(store: Path) -> xr.Dataset:
    """The sweep Dataset of ``store`` (lazily), or the named error when it is missing or is not
    a readable pilotwave sweep store."""
    from ..plot import open_sweep

    if not store.exists():
        raise ParameterError("store", str(store), "does not exist")
    try:
        ds = open_sweep(store)
    except Exception as exc:  # not a Zarr store, or not a pilotwave sweep
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ParameterError("store", str(store), f"is not a readable sweep store ({why})") from None
    if "behavior" not in ds:
        raise ParameterError("store", str(store), "is not a sweep store (no 'behavior' variable: "
                             "samples of `pilotwave simulate --out`?)")
    return ds
