"""The sweep store's schema, in one place: the names of its dimensions, variables and
attributes, their dtypes and fill values, the meaning of every flag, the chunk digest and the
attribute hash, the initial-condition rule in words, and the root attributes of a sweep.

Layout (``zarr_format=3``, ``consolidated=False`` everywhere: consolidated metadata is not part
of the Zarr v3 specification, and region writes never touch metadata):

* one dimension per swept quantity, in the order given, with float64 coordinates;
* one variable per ``pilotwave.analysis.OUTPUTS`` key over those dimensions (``behavior`` int8
  with CF ``flag_values``/``flag_meanings``; ``flags`` int16; ``status`` int8; counts int64;
  the rest float64), ``maxima_X`` with an extra dimension ``maximum`` (16) and
  ``displacement`` with an extra dimension ``checkpoint``;
* ``chunk_done`` (int8, dimension ``chunk``): 1 once chunk ``i`` of the plan is written;
* ``chunk_digest`` (int64, dimension ``chunk``): chunk ``i``'s digest, written before its flag
  (every array's codecs end with a CRC-32C, and ``spec_sha256`` hashes the root attributes);
* attributes: the fixed parameters (``sigma``, ``r``, ``A``, ``B``, ``x0``/``X0`` when fixed),
  ``swept``, ``spec`` (canonical JSON), ``RunConfig.as_attrs()``, ``pilotwave_version``,
  ``created`` (UTC, ISO 8601) and the chunk layout.

Points not yet computed read as NaN (floats) or -1 (integers). Writing is ``template.py``
(creation) and ``store.py`` (chunks); checking is ``integrity.py``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import __version__
from ..analysis import OUTPUTS, cf_attrs
from ..config import N_MAXIMA_STORED
from ..errors import ParameterError
from ..model import get_model
from ..solvers import layout as L
from .plan import ChunkPlan
from .spec import LONG_NAMES, SweepSpec, canonical_json, x0_rule

# each initial-condition rule in words, per model (the ``initial_condition_rule`` attribute);
# the rules themselves are ``model.InitialCondition`` and ``config.point_ic``
IC_TEXT = {
    "full": {"stationary": "(pi/B, 0, 0, 0)", "walker": "(pi/B, sqrt(r-1), sqrt(r-1), r-1)",
             "custom": "(x0, X0, X0, X0**2)"},
    "lowmemory": {"stationary": "(pi/B, 0)", "walker": "(pi/B, v*), v* = (r/e) sin v*",
                  "custom": "(x0, X0)"},
}
IC_TEXT_GENERIC = {"stationary": "x = pi/B, every other component 0",
                   "walker": "the model's free steady walker at x = pi/B",
                   "custom": "x = x0, X = X0, the other components by the model's custom rule"}
DIGEST_VAR = "chunk_digest"
HASH_ATTR = "spec_sha256"


def chunk_digest(index: int, data: dict[str, np.ndarray], names: tuple[str, ...],
                 dtypes: dict[str, np.dtype]) -> np.int64:
    """BLAKE2b-64 of chunk ``index``'s results (NaNs hashed as one NaN: Zarr does not store a
    chunk of fill values only and reads it back as the canonical NaN)."""
    h = hashlib.blake2b(digest_size=8)
    h.update(int(index).to_bytes(8, "little"))
    for n in names:
        a = np.ascontiguousarray(data[n], dtype=dtypes[n])
        if a.dtype.kind == "f":
            a = np.where(np.isnan(a), np.nan, a)
        h.update(a.tobytes())
    return np.frombuffer(h.digest(), dtype="<i8")[0]


def attrs_hash(attrs: dict[str, Any], skip: tuple[str, ...]) -> str:
    body = {k: v for k, v in attrs.items() if k not in skip + (HASH_ATTR,)}
    return hashlib.sha256(canonical_json(body).encode()).hexdigest()


STORE_FORMAT = "pilotwave.sweep-store/3"   # 3: CRC-32C on every object, chunk digests, spec_sha256
MAXIMUM_DIM = "maximum"
CHECKPOINT_DIM = "checkpoint"
CHUNK_DIM = "chunk"
DONE_VAR = "chunk_done"
MAXIMA_VAR = "maxima_X"
DISPLACEMENT_VAR = "displacement"
# stored variables with a trailing dimension of their own: name -> (dimension, length)
TRAILING: dict[str, tuple[str, int]] = {MAXIMA_VAR: (MAXIMUM_DIM, N_MAXIMA_STORED),
                                        DISPLACEMENT_VAR: (CHECKPOINT_DIM, L.N_CHECKPOINTS)}
CREATED_ATTR = "created"   # the only attribute that differs between two runs of the same sweep
_INT8 = ("behavior", "status", "lyapunov_computed")
_INT16 = ("flags",)
_INT64 = ("maxima_per_period", "n_maxima", "steps_accepted", "steps_rejected")
STORED: tuple[str, ...] = tuple(OUTPUTS) + tuple(TRAILING)


def stored_dtype(name: str) -> np.dtype:
    if name in _INT8:
        return np.dtype(np.int8)
    if name in _INT16:
        return np.dtype(np.int16)
    if name in _INT64:
        return np.dtype(np.int64)
    return np.dtype(np.float64)


def fill_value(dtype: np.dtype) -> Any:
    """What a point not computed yet reads as."""
    return np.nan if np.dtype(dtype).kind == "f" else -1


def variable_attrs(name: str, t_end: float | None = None) -> dict[str, Any]:
    if name == MAXIMA_VAR:
        return {"long_name": f"the last {N_MAXIMA_STORED} local maxima of X on the window, oldest "
                             "first, NaN-padded at the start (bifurcation diagrams)"}
    if name == DISPLACEMENT_VAR:
        attrs = {"long_name": "x(t_k) - x(0) at the checkpoint times t_k = t_end 2**(k - "
                              f"{L.N_CHECKPOINTS - 1}), k = 0..{L.N_CHECKPOINTS - 1} (mean-square "
                              "displacement of ensembles; NaN where the run ended before t_k)"}
        if t_end is not None:
            attrs["checkpoint_times"] = L.checkpoint_times(t_end)
        return attrs
    attrs: dict[str, Any] = {"long_name": OUTPUTS[name]}
    if name == "behavior":
        cf = cf_attrs()
        cf["description"] = cf.pop("long_name")
        attrs.update(cf)
    if stored_dtype(name).kind == "i":
        attrs["not_computed"] = -1
    return attrs


def ic_rule(spec: SweepSpec) -> str:
    """The initial-condition rule in words, e.g. ``stationary: (x, X, Y, Z) = (pi/B, 0, 0, 0)``."""
    model = get_model(spec.config.model)
    ic = spec.config.ic
    x0 = {"pi/B": "pi/B per point", "swept": "swept", "fixed": "fixed"}[x0_rule(spec)]
    if ic == "walker":
        x0 = "pi/B per point"
    if model.name in IC_TEXT:
        text = "(" + ", ".join(model.variables) + ") = " + IC_TEXT[model.name][ic]
    else:
        text = IC_TEXT_GENERIC[ic]
    extra = f", X offset {spec.config.perturbation!r}" if spec.config.perturbation else ""
    return f"{ic}: {text}, x0 {x0}{extra}"


def root_attrs(spec: SweepSpec, plan: ChunkPlan, chunk_size: int, created: str) -> dict[str, Any]:
    attrs: dict[str, Any] = {
        "title": "pilotwave parameter sweep",
        "pilotwave_format": STORE_FORMAT,
        "pilotwave_version": __version__,
        CREATED_ATTR: created,
        "swept": " ".join(spec.dims),
    }
    attrs.update({k: float(v) for k, v in spec.fixed.items()})
    attrs.update(spec.config.as_attrs())
    attrs["model_description"] = get_model(spec.config.model).description
    attrs["initial_condition_rule"] = ic_rule(spec)
    attrs["chunk_size"] = int(chunk_size)
    attrs["chunk_shape"] = [int(c) for c in plan.chunk_shape]
    attrs["n_chunks"] = plan.n_chunks
    attrs["spec"] = spec.to_json()
    attrs[HASH_ATTR] = attrs_hash(attrs, (CREATED_ATTR,))
    return attrs


class StoreError(ParameterError):
    """A store that cannot be used for this sweep (the CLI exits with code 2)."""


    def __init__(self, store: object, message: str) -> None:
        ValueError.__init__(self, message)
        self.name, self.value, self.allowed = "store", store, message


class SpecMismatchError(StoreError):
    """The store holds another sweep; ``field`` names the first difference."""


    def __init__(self, store: object, field: str, in_store: object, here: object) -> None:
        self.field, self.in_store, self.here = field, in_store, here
        super().__init__(store, f"store {store} holds a different sweep: {field} is {in_store} in "
                                f"the store but {here} in this command; use --overwrite to replace "
                                "it (or choose another --store)")


NAME_ATTR = "pilotwave_name"   # the variable's name, on arrays stored under another name


def disk_names(spec: SweepSpec) -> dict[str, str]:
    """The Zarr array name of every variable and coordinate of ``spec``'s store.


    On a case-insensitive file system (macOS, Windows) arrays named ``x_min`` and ``X_min`` (or
    the coordinates ``x0`` and ``X0`` of a basin sweep) would be one directory and overwrite each
    other. A name that equals another ignoring case, and is not all lower case, is stored with
    trailing underscores (``X_min_``) and its real name in the array's ``pilotwave_name``
    attribute; ``open_store`` gives the real names back.
    """
    names = STORED + tuple(spec.dims) + (DONE_VAR, DIGEST_VAR)
    taken = {n.lower() for n in names if n == n.lower()}
    out: dict[str, str] = {}
    for n in names:
        d = n
        if n != n.lower():
            while d.lower() in taken:
                d += "_"
            taken.add(d.lower())
        out[n] = d
    return out


def dims_of(spec: SweepSpec, name: str) -> tuple[str, ...]:
    return spec.dims + ((TRAILING[name][0],) if name in TRAILING else ())


def shape_of(spec: SweepSpec, name: str) -> tuple[int, ...]:
    return spec.shape + ((TRAILING[name][1],) if name in TRAILING else ())


def chunks_of(plan: ChunkPlan, name: str) -> tuple[int, ...]:
    return plan.chunk_shape + ((TRAILING[name][1],) if name in TRAILING else ())


def coordinate(spec: SweepSpec, name: str) -> xr.Variable:
    values = np.asarray(spec.coords()[name], dtype=np.float64)
    return xr.Variable((name,), values, {"long_name": LONG_NAMES[name]})


DONE_SLAB = 1 << 16   # done flags read at a time: memory bounded whatever the number of chunks


def digest_attrs() -> dict[str, Any]:
    return {"long_name": "BLAKE2b-64 digest of chunk i's results (its index and the bytes of "
                         "every variable in storage order, NaNs as one NaN), written before its "
                         "done flag; checked by `pilotwave verify`"}


def done_attrs() -> dict[str, Any]:
    return {"long_name": "1 once the chunk's results are written (chunk i: the i-th block of "
                         "chunk_shape in C order over the grid), else 0",
            "flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "missing done"}


def group_attrs(path: Path) -> dict[str, Any]:
    """The attributes of the Zarr v3 group at ``path`` ({} for an array); raises OSError or
    ValueError when there is no readable ``zarr.json``."""
    meta = json.loads((path / "zarr.json").read_text())
    return (meta.get("attributes") or {}) if meta.get("node_type") == "group" else {}


def read_attrs(path: Path) -> dict[str, Any]:
    try:
        attrs = group_attrs(path)
    except (OSError, ValueError) as exc:
        raise StoreError(path, f"store {path} is unreadable ({exc}); use --overwrite to replace it"
                         ) from None
    if attrs.get("pilotwave_format") != STORE_FORMAT or "spec" not in attrs:
        raise StoreError(path, f"store {path} is a pilotwave store of another format "
                               f"({attrs.get('pilotwave_format')!r}, this version writes "
                               f"{STORE_FORMAT!r}); use --overwrite to replace it")
    return attrs
