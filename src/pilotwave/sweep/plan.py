"""Chunk planning: the one rule that cuts a grid into units of work.

The grid is traversed in C order (last swept quantity fastest). A chunk is a contiguous run of
that order that is also a box, so that it is exactly one Zarr chunk of every stored variable
(one write per variable per chunk, no read-modify-write, no two chunks sharing a stored object):

* if whole "rows" (the trailing dimensions ``j..``) fit in ``chunk_size`` points, a chunk is the
  largest number ``k`` of consecutive rows along dimension ``j - 1`` with ``k * row <= chunk_size``;
* otherwise (the last dimension alone is longer than ``chunk_size``) a chunk is a segment of
  ``chunk_size`` points of the last dimension.

Chunk ``i`` is the ``i``-th block of ``chunk_shape`` in C order over the chunk grid; the last
chunk along a dimension may be shorter. Nothing here allocates anything of the grid's size.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

DEFAULT_CHUNK_SIZE = 1024
MAX_CHUNK_SIZE = 10_000_000
MAX_POINTS = 100_000_000          # a larger sweep needs --max-points (days of computing)
PLAN_BYTES_PER_CHUNK = 16         # done flag, its test and the to-do index, per chunk
MAX_PLAN_BYTES = 1 << 30          # ~1 GB of bookkeeping before anything is computed


def check_chunk_size(chunk_size: object) -> int:
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)):
        raise ParameterError("chunk_size", chunk_size, "must be an integer >= 1")
    n = int(chunk_size)
    if not 1 <= n <= MAX_CHUNK_SIZE:
        raise ParameterError("chunk_size", chunk_size, f"must be between 1 and {MAX_CHUNK_SIZE}")
    return n


def check_size(points: int, n_chunks: int, max_points: int | None = None) -> None:
    """Refuse, before anything is allocated or created, a sweep of more than ``MAX_POINTS``
    points, or one whose plan alone would take more than ``MAX_PLAN_BYTES`` (one done flag per
    chunk), unless ``max_points`` (``--max-points``) allows that many points."""
    if max_points is not None:
        if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) \
                or max_points < 1:
            raise ParameterError("max_points", max_points, "must be an integer >= 1")
        if points <= max_points:
            return
    plan_bytes = n_chunks * PLAN_BYTES_PER_CHUNK
    if points > (MAX_POINTS if max_points is None else max_points):
        raise ParameterError("--vary", f"{points:.3g} points", f"the grid has more than "
                             f"{MAX_POINTS if max_points is None else max_points:.3g} points; pass "
                             f"--max-points {points} to run it anyway (or use fewer points)")
    if plan_bytes > MAX_PLAN_BYTES:
        raise ParameterError("--chunk-size", f"{n_chunks} chunks", f"the plan alone would need "
                             f"{plan_bytes / 1e9:.1f} GB (more than {MAX_PLAN_BYTES / 1e9:.1f} GB) "
                             f"for {points} points; use a larger --chunk-size, or pass --max-points "
                             f"{points} to run it anyway")


def chunk_shape_for(shape: tuple[int, ...], chunk_size: int) -> tuple[int, ...]:
    """The box shape of the chunks of a grid (see the module docstring)."""
    chunk_size = check_chunk_size(chunk_size)
    d = len(shape)
    for j in range(d):  # smallest j: the trailing block j.. fits
        block = math.prod(shape[j:])
        if block <= chunk_size:
            if j == 0:
                return tuple(shape)
            k = min(shape[j - 1], chunk_size // block)
            return (1,) * (j - 1) + (k,) + tuple(shape[j:])
    return (1,) * (d - 1) + (chunk_size,)


@dataclass(frozen=True)
class Chunk:
    """One unit of work: ``index`` in the plan and its box ``region`` (one slice per dim)."""

    index: int
    region: tuple[slice, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(s.stop - s.start for s in self.region)

    @property
    def size(self) -> int:
        return int(math.prod(self.shape))


@dataclass(frozen=True)
class ChunkPlan:
    shape: tuple[int, ...]
    chunk_shape: tuple[int, ...]

    @classmethod
    def for_grid(cls, shape: tuple[int, ...], chunk_size: int) -> "ChunkPlan":
        shape = tuple(int(n) for n in shape)
        return cls(shape, chunk_shape_for(shape, chunk_size))

    @property
    def grid(self) -> tuple[int, ...]:
        """Number of chunks along each dimension."""
        return tuple(-(-n // c) for n, c in zip(self.shape, self.chunk_shape))

    @property
    def n_chunks(self) -> int:
        return int(math.prod(self.grid))

    def __len__(self) -> int:
        return self.n_chunks

    def __getitem__(self, i: int) -> Chunk:
        if not 0 <= i < self.n_chunks:
            raise IndexError(i)
        pos = np.unravel_index(i, self.grid)
        region = tuple(slice(int(p) * c, min(int(p) * c + c, n))
                       for p, c, n in zip(pos, self.chunk_shape, self.shape))
        return Chunk(int(i), region)

    def __iter__(self) -> Iterator[Chunk]:
        return (self[i] for i in range(self.n_chunks))

    def chunk_sizes(self, indices: np.ndarray | list[int]) -> int:
        """Total number of points in the chunks ``indices`` (vectorised: no Chunk objects)."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        if idx.size == 0:
            return 0
        pos = np.unravel_index(idx, self.grid)
        sizes = np.ones(idx.size, dtype=np.int64)
        for p, c, n in zip(pos, self.chunk_shape, self.shape):
            sizes *= np.minimum(c, n - p.astype(np.int64) * c)
        return int(sizes.sum())
