"""Checks of command-line inputs that several commands share (figure paths, output files,
sweep stores)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError

if TYPE_CHECKING:       # xarray is imported where a store is opened (it takes ~1 s)
    import xarray as xr

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def check_figure_path(option: str, path: Path) -> Path:
    """``path`` if it names a figure file matplotlib writes outside any Zarr store, else the
    named error (a file written inside a store would make it a store of unknown contents)."""
    if path.suffix not in FIGURE_SUFFIXES:
        raise ParameterError(option, str(path), f"must end in one of {', '.join(FIGURE_SUFFIXES)}")
    store = enclosing_store(path)
    if store is not None:
        raise ParameterError(option, str(path), f"is inside the Zarr store {store}; write the "
                             "figure outside it")
    return path


def enclosing_store(path: Path) -> Path | None:
    """The Zarr store (a directory holding ``zarr.json``) that ``path`` would be written in."""
    for parent in Path(path).absolute().parents:
        if (parent / "zarr.json").is_file():
            return parent
    return None


SAMPLE_SUFFIXES = (".nc", ".csv", ".zarr")


def check_samples_path(option: str, path: Path, overwrite: bool) -> Path:
    """``path`` if trajectory samples may be written there: a known suffix, outside any Zarr
    store, and nothing there yet unless ``overwrite``, which replaces only samples written by
    pilotwave (their attributes say so) or an empty directory: never a sweep store, another
    Zarr store, a directory of other files or a file pilotwave did not write."""
    if path.suffix not in SAMPLE_SUFFIXES:
        raise ParameterError(option, str(path), f"must end in one of {', '.join(SAMPLE_SUFFIXES)}")
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..sweep.store import is_sweep_store, store_kind

    store = enclosing_store(path)
    if store is not None:
        raise ParameterError(option, str(path), f"is inside the Zarr store {store}; write the "
                             "samples outside it")
    kind = store_kind(path)
    if kind == "absent":
        return path
    if is_sweep_store(path):
        raise ParameterError(option, str(path), "is a sweep store: never replaced by samples "
                             "(choose another path)")
    if kind == "empty":
        return path
    if not is_pilotwave_samples(path):
        what = ("a Zarr store not written by pilotwave simulate" if kind == "zarr" else
                "a directory that is not a Zarr store" if path.is_dir() else
                "a file not written by pilotwave simulate")
        raise ParameterError(option, str(path), f"is {what}: never replaced (choose another "
                             "path)")
    if not overwrite:
        raise ParameterError(option, str(path), "exists (pass --overwrite to replace it)")
    return path


def is_pilotwave_samples(path: Path) -> bool:
    """True for trajectory samples that ``simulate --out`` wrote: a Zarr group or NetCDF file
    with a ``pilotwave_version`` attribute and no other files, or a CSV file of its columns."""
    # imported here, not at the top: `pilotwave --help` and the other commands do not load this work
    # (numpy/xarray/matplotlib)
    from ..sweep.store import group_attrs

    try:
        if path.is_dir():
            return ("pilotwave_version" in group_attrs(path)
                    and all(p.is_dir() or p.name == "zarr.json" for p in path.iterdir()))
        if path.suffix == ".csv":
            with open(path) as f:
                return f.readline().startswith("time,x,")
        if path.suffix == ".nc":
            import xarray  # heavy: imported only when a NetCDF file is in the way

            with xarray.open_dataset(path, engine="h5netcdf") as ds:
                return "pilotwave_version" in ds.attrs
    except (OSError, ValueError, KeyError, TypeError):  # unreadable or not ours (a narrower
        # catch than Exception: a NameError here once made every NetCDF file "not ours")
        return False
    return False


def done_fraction(ds: xr.Dataset) -> tuple[int, int, float]:
    """(chunks done, chunks, fraction of the grid's points computed) of a sweep Dataset."""
    if "chunk_done" not in ds:
        return 1, 1, 1.0
    flags = np.asarray(ds["chunk_done"].values)
    beh = np.asarray(ds["behavior"].values)
    points = float(np.count_nonzero(beh >= 0)) / beh.size if beh.size else 1.0
    return int(np.count_nonzero(flags == 1)), int(flags.size), points


def warn_unfinished(store: Path, ds: xr.Dataset) -> float:
    """Say on stderr how much of an unfinished store is computed; returns the point fraction."""
    done, total, points = done_fraction(ds)
    if done < total:
        sys.stderr.write(f"pilotwave: warning: store {store} is unfinished: {done} of {total} "
                         f"chunks ({100 * points:.1f}% of the points) computed; the rest is drawn "
                         "as 'not computed' (rerun its sweep command to finish it)\n")
    return points
