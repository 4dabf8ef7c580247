"""Coarse-to-fine order of a map's cells, and what to draw while it is incomplete.

A map of n_x x n_y cells is computed level by level: level 0 takes every s-th cell along each
axis (s the largest power of two leaving about ``coarse`` cells per axis), each later level
halves s and takes the cells not computed yet, the last level has s = 1. Every cell is
computed exactly once and is a point of the final grid (no coarse grid of other points whose
work would be thrown away), so the finished map is the sweep of the full grid. While a level
is running, a cell not computed yet shows the value of the cell at the corner of its block of
the finest complete level (``fill``), so the picture sharpens in place.
"""

from __future__ import annotations

import numpy as np

COARSE = 8    # cells per axis of the first pass (a picture within ~1 s; 16 took 3-4 s)


def first_stride(shape: tuple[int, ...], coarse: int = COARSE) -> int:
    """The stride of level 0: the largest power of two with >= ``coarse`` cells on the longest
    axis (1 when the map is no larger than ``coarse``)."""
    longest = max(shape)
    s = 1
    while -(-longest // (2 * s)) >= coarse:
        s *= 2
    return s


def levels(shape: tuple[int, int], coarse: int = COARSE) -> list[tuple[int, np.ndarray]]:
    """[(stride, flat C-order indices of the cells first computed at that stride), ...]."""
    s = first_stride(shape, coarse)
    done = np.zeros(shape, dtype=bool)
    out: list[tuple[int, np.ndarray]] = []
    while s >= 1:
        mask = np.zeros(shape, dtype=bool)
        mask[::s, ::s] = True
        new = mask & ~done
        out.append((s, np.flatnonzero(new)))
        done |= mask
        s //= 2
    return out


def fill(values: np.ndarray, done: np.ndarray, stride: int) -> np.ndarray:
    """``values`` with each cell not ``done`` replaced by the corner cell of its stride block
    (a completed level of that stride guarantees the corner is done); NaN where none is."""
    out = np.array(values, dtype=float)
    if stride <= 1 and done.all():
        return out
    i = (np.arange(values.shape[0]) // stride) * stride
    j = (np.arange(values.shape[1]) // stride) * stride
    corner = out[np.ix_(i, j)]
    corner_done = done[np.ix_(i, j)]
    shown = np.where(done, out, np.where(corner_done, corner, np.nan))
    return shown
