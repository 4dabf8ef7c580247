"""Checks of command-line inputs that several commands share (figure paths, sweep stores)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from ..errors import ParameterError

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def check_figure_path(option: str, path: Path) -> Path:
    """``path`` if it names a figure file matplotlib writes, else the named error."""
    if path.suffix not in FIGURE_SUFFIXES:
        raise ParameterError(option, str(path), f"must end in one of {', '.join(FIGURE_SUFFIXES)}")
    return path


def open_sweep_store(store: Path) -> xr.Dataset:
    """The sweep Dataset of ``store`` (lazily), or the named error when it is missing or is not
    a readable pilotwave sweep store."""
    from ..plot import open_sweep

    if not store.exists():
        raise ParameterError("store", str(store), "does not exist")
    try:
        return open_sweep(store)
    except Exception as exc:  # not a Zarr store, or not a pilotwave sweep
        raise ParameterError("store", str(store), f"is not a readable sweep store ({exc})") from None
