"""Checksums of a sweep store, its verification and its repair (docs/sweeps.md, "Integrity").

Three layers, each catching what the others cannot:

* every Zarr object of the store carries a CRC-32C (Zarr v3's ``crc32c`` codec, last in each
  array's pipeline): a truncated, bit-flipped or garbage object fails to decode wherever it is
  read (``open_store``, ``plot``, xarray);
* every chunk's results carry a digest, written before its done flag into ``chunk_digest``:
  BLAKE2b-64 over the chunk index and the bytes of every stored variable. A deleted object
  (which Zarr would read as the fill value), or one moved or swapped from another chunk (whose
  own CRC is fine), no longer matches it;
* the root attributes carry ``spec_sha256``, the SHA-256 of all of them but ``created``, and every
  metadata object and coordinate is compared with the template the recorded specification
  rebuilds (an edited attribute or dtype).

``verify`` reports the damage; ``repair`` (the caller holds the store's lock) restores the
metadata from the template and clears the done flag of every damaged chunk, so that the sweep
loop recomputes exactly those: the repaired store is bitwise the uninterrupted one.
"""

from __future__ import annotations

import asyncio
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from ._zarr import async_array, sync
from .plan import ChunkPlan
from .schema import (CREATED_ATTR, DIGEST_VAR, DONE_SLAB, DONE_VAR, HASH_ATTR, STORED,  # noqa: F401
                     StoreError, attrs_hash, chunk_digest, disk_names, read_attrs, stored_dtype)
from .spec import spec_from_json
from .template import create

REPAIR_HINT = "pilotwave verify --repair"


@dataclass
class Damage:
    """What ``verify`` found: metadata objects that differ from the template, and damaged
    chunks (index -> reason). Empty: the store is intact."""

    metadata: list[str] = field(default_factory=list)
    chunks: dict[int, str] = field(default_factory=dict)
    coordinates: bool = False      # a coordinate differs: every chunk is recomputed on repair
    data_checked: bool = True      # False when the metadata was too damaged to read the data

    def __bool__(self) -> bool:
        return bool(self.metadata or self.chunks)

    def describe(self, limit: int = 3) -> str:
        """One line (for errors): the first few problems."""
        parts = [f"{m}" for m in self.metadata[:limit]]
        parts += [f"chunk {i} ({why})" for i, why in list(self.chunks.items())[:limit]]
        more = len(self.metadata) + len(self.chunks) - len(parts)
        return "; ".join(parts) + (f"; and {more} more" if more > 0 else "")

    def lines(self) -> list[str]:
        return [f"metadata: {m}" for m in self.metadata] + \
            [f"chunk {i}: {why}" for i, why in self.chunks.items()]


def compare_with_template(path: Path, template: Path) -> tuple[list[str], bool]:
    """Metadata objects and coordinate chunks of ``path`` that differ from ``template``'s
    (whose root ``created`` attribute is the store's); returns (problems, coordinates differ)."""
    problems: list[str] = []
    coords = False
    for t in sorted(template.rglob("*")):
        if not t.is_file():
            continue
        rel = t.relative_to(template)
        mine = path / rel
        try:
            same = mine.read_bytes() == t.read_bytes()
        except OSError:
            problems.append(f"{rel} is missing")
            same = None
        if same is False:
            problems.append(f"{rel} differs from what the specification gives"
                            + (" (edited attributes, dtype or chunks)" if rel.name == "zarr.json"
                               else ""))
        if same is not True and rel.name != "zarr.json":
            coords = True
    return problems, coords


def restore_metadata(path: Path, template: Path) -> None:
    """Copy every metadata object and coordinate of ``template`` over ``path``'s."""
    for t in sorted(template.rglob("*")):
        rel = t.relative_to(template)
        if t.is_dir():
            (path / rel).mkdir(parents=True, exist_ok=True)
        else:
            tmp = path / rel.parent / f".{rel.name}.restoring"
            shutil.copyfile(t, tmp)
            tmp.replace(path / rel)


def read_done(done_array: Any, n_chunks: int, damage: Damage) -> np.ndarray:
    """The done flags as booleans; an unreadable or invalid flag is damage (not done)."""
    out = np.zeros(n_chunks, dtype=bool)
    for start in range(0, n_chunks, DONE_SLAB):
        stop = min(n_chunks, start + DONE_SLAB)
        try:
            flags = np.asarray(done_array[start:stop])
        except Exception:  # noqa: BLE001 - a garbage flag object: read one by one
            flags = np.zeros(stop - start, dtype=np.int16)
            for i in range(start, stop):
                try:
                    flags[i - start] = int(done_array[i])
                except Exception:  # noqa: BLE001
                    flags[i - start] = -1
        bad = np.flatnonzero((flags != 0) & (flags != 1))
        for i in bad:
            damage.chunks[start + int(i)] = "its done flag is unreadable"
        out[start:stop] = flags == 1
    return out


async def _read_all(arrays: dict[str, Any], region: tuple[slice, ...]) -> list[Any]:
    return await asyncio.gather(*(a.getitem(region) for a in arrays.values()),
                                return_exceptions=True)


def check_chunks(stored: dict[str, Any], digests: Any, plan: ChunkPlan, done: np.ndarray,
                 damage: Damage) -> None:
    """Compare every done chunk's data with its digest (``stored``: the zarr arrays of the
    stored variables by name, ``digests``: the ``chunk_digest`` array)."""
    arrays = {n: async_array(stored[n]) for n in STORED}
    dtypes = {n: stored_dtype(n) for n in STORED}
    for i in np.flatnonzero(done):
        i = int(i)
        chunk = plan[i]
        values = sync(_read_all(arrays, chunk.region))
        bad = [n for n, v in zip(arrays, values) if isinstance(v, BaseException)]
        if bad:
            damage.chunks[i] = f"{', '.join(bad)} unreadable (checksum or format error)"
            continue
        try:
            recorded = np.int64(digests[i])
        except Exception:  # noqa: BLE001
            damage.chunks[i] = "its digest is unreadable"
            continue
        data = dict(zip(arrays, values))
        if chunk_digest(i, data, STORED, dtypes) != recorded:
            damage.chunks[i] = "its data do not match the digest (deleted, altered or moved)"


def with_template(spec: Any, plan: Any, chunk_size: int, created: str):
    """A context manager giving the path of a freshly built template of the store."""
    class _T:
        def __enter__(self) -> Path:
            self._dir = tempfile.mkdtemp(prefix="pilotwave-template-")
            p = Path(self._dir) / "t.zarr"
            create(p, spec, plan, chunk_size, created=created)
            return p

        def __exit__(self, *exc: object) -> None:
            shutil.rmtree(self._dir, ignore_errors=True)

    return _T()


def verify(path: Path, spec: Any = None, repair: bool = False) -> Damage:
    """Check everything of the sweep store at ``path`` against its recorded specification (or
    ``spec``, already checked to be the same sweep). With ``repair`` (the caller holds the
    store's lock) the metadata is restored from the template and every damaged chunk's done
    flag cleared, so that running the sweep recomputes those chunks. Raises ``StoreError`` when
    the store's attributes cannot even say which sweep it holds."""
    path = Path(path)
    attrs = read_attrs(path)
    if spec is None:
        try:
            spec = spec_from_json(attrs["spec"])
        except Exception as exc:  # noqa: BLE001 - ParameterError with the reason
            raise StoreError(path, f"store {path} is damaged beyond repair: its {exc}; replace "
                                   "it with --overwrite") from None
    try:
        size = int(attrs["chunk_size"])
        plan = ChunkPlan.for_grid(spec.shape, size)
        created = str(attrs[CREATED_ATTR])
    except (KeyError, TypeError, ValueError):
        raise StoreError(path, f"store {path} is damaged beyond repair (no chunk_size or "
                               "created attribute); replace it with --overwrite") from None
    damage = Damage()
    if attrs.get(HASH_ATTR) != attrs_hash(attrs, (CREATED_ATTR,)):
        damage.metadata.append(f"the root attributes were edited ({HASH_ATTR} does not match)")
    with with_template(spec, plan, size, created) as template:
        problems, damage.coordinates = compare_with_template(path, template)
        damage.metadata += problems
        if repair and damage.metadata:
            restore_metadata(path, template)
    try:
        group = zarr.open_group(str(path), mode="r+", zarr_format=3)
        disk = disk_names(spec)
        done_flags = group[disk[DONE_VAR]]
        done = read_done(done_flags, plan.n_chunks, damage)
        check_chunks({n: group[disk[n]] for n in STORED}, group[disk[DIGEST_VAR]], plan, done,
                     damage)
    except Exception as exc:  # noqa: BLE001 - metadata too damaged to read anything
        if repair:  # the metadata was restored: nothing should stop the reads
            raise StoreError(path, f"store {path} is damaged beyond repair ({exc}); replace "
                                   "it with --overwrite") from None
        damage.data_checked = False
        return damage
    if repair:
        clear = np.flatnonzero(done) if damage.coordinates else sorted(damage.chunks)
        for i in clear:
            done_flags[int(i)] = 0
    return damage
