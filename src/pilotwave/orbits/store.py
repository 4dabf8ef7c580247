"""The branch store: a Zarr (v3) group that grows point by point (docs/continuation.md).

Layout: root attributes ``format`` (BRANCH_FORMAT), ``model``, the base parameters, ``vary``,
``range``, ``created``; one group ``branch_<i>`` per branch with attributes ``kind``
("equilibrium", "periodic", "fold-curve", "pd-curve"), ``origin``, ``n_shift`` and ``status``
("running" until the branch stops, then the reason it stopped), and 1-D arrays over its points:
``param`` (the varied parameter), ``period``, ``max_X``, ``min_X``, ``mean_velocity``,
``stable`` (int8), ``residual``, ``iterations``, ``mult_re``/``mult_im`` (points x dim, the
trivial multiplier first; for an equilibrium its eigenvalues), and ``param2`` for two-parameter
curves. The group ``special`` lists special points: ``kind`` (code, see SPECIAL_KINDS), ``branch``,
``param``, ``param2``, ``period``, ``max_X``, ``l1`` (Hopf only). Every point is appended (and so
on disk) as soon as it is computed: an interrupted run keeps all it found.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zarr
from ..errors import ParameterError

BRANCH_FORMAT = "pilotwave.branch-store/1"
SPECIAL_KINDS = ("hopf", "fold", "period-doubling", "neimark-sacker")
POINT_FIELDS = ("param", "param2", "period", "max_X", "min_X", "mean_velocity", "residual",
                "iterations", "stable")
SPECIAL_FIELDS = ("kind", "branch", "param", "param2", "period", "max_X", "l1")
CHUNK = 256


class BranchStore:
    def __init__(self, path: str | os.PathLike, attrs: dict[str, object], dim: int):
        self.path = Path(path)
        self.dim = dim
        self.root = zarr.open_group(str(self.path), mode="w", zarr_format=3)
        self.root.attrs.update({"format": BRANCH_FORMAT, "created": _dt.datetime.now(
            _dt.timezone.utc).isoformat(timespec="seconds"), **attrs})
        sp = self.root.require_group("special")
        for name in SPECIAL_FIELDS:
            sp.create_array(name, shape=(0,), chunks=(CHUNK,), dtype="f8", fill_value=np.nan)
        sp.attrs["kinds"] = list(SPECIAL_KINDS)
        self.n_branches = 0

    def new_branch(self, kind: str, origin: str, n_shift: int = 0, **attrs) -> "BranchWriter":
        g = self.root.require_group(f"branch_{self.n_branches}")
        g.attrs.update({"kind": kind, "origin": origin, "n_shift": int(n_shift),
                        "status": "running", **attrs})
        for name in POINT_FIELDS:
            g.create_array(name, shape=(0,), chunks=(CHUNK,), dtype="f8", fill_value=np.nan)
        for name in ("mult_re", "mult_im"):
            g.create_array(name, shape=(0, self.dim), chunks=(CHUNK, self.dim), dtype="f8",
                           fill_value=np.nan)
        self.n_branches += 1
        return BranchWriter(self, g, self.n_branches - 1)

    def special(self, kind: str, branch: int, param: float, period: float = math.nan,
                max_X: float = math.nan, l1: float = math.nan, param2: float = math.nan) -> None:
        sp = self.root["special"]
        row = {"kind": SPECIAL_KINDS.index(kind), "branch": branch, "param": param,
               "param2": param2, "period": period, "max_X": max_X, "l1": l1}
        for name in SPECIAL_FIELDS:
            sp[name].append(np.array([row[name]], dtype=float))


@dataclass
class BranchWriter:
    store: BranchStore
    group: zarr.Group
    index: int

    def append(self, multipliers: np.ndarray, **values: float) -> None:
        for name in POINT_FIELDS:
            self.group[name].append(np.array([values.get(name, math.nan)], dtype=float))
        mu = np.full(self.store.dim, np.nan, dtype=complex)
        mu[:len(multipliers)] = multipliers
        self.group["mult_re"].append(mu.real[None, :])
        self.group["mult_im"].append(mu.imag[None, :])

    def finish(self, reason: str) -> None:
        self.group.attrs["status"] = reason


@dataclass(frozen=True)
class Branch:
    kind: str
    origin: str
    status: str
    n_shift: int
    data: dict[str, np.ndarray]
    attrs: dict[str, object]

    @property
    def multipliers(self) -> np.ndarray:
        return self.data["mult_re"] + 1j * self.data["mult_im"]


def open_branches(path: str | os.PathLike) -> tuple[dict[str, object], list[Branch], dict[str, np.ndarray]]:
    """(root attributes, branches in order, special points as arrays with ``kind`` names)."""
    p = Path(path)
    if not p.exists():
        raise ParameterError("branch store", str(p), "does not exist")
    try:
        root = zarr.open_group(str(p), mode="r")
        attrs = dict(root.attrs)
    except Exception as exc:  # not a Zarr group
        raise ParameterError("branch store", str(p), f"is not readable ({type(exc).__name__})") from None
    if attrs.get("format") != BRANCH_FORMAT:
        raise ParameterError("branch store", str(p), "is not a branch store written by "
                             "`pilotwave continue`")
    branches = []
    i = 0
    while f"branch_{i}" in root:
        g = root[f"branch_{i}"]
        data = {name: np.asarray(g[name][:]) for name in POINT_FIELDS + ("mult_re", "mult_im")}
        n = min(len(v) for v in data.values())   # a writer killed mid-point: drop the partial row
        data = {name: v[:n] for name, v in data.items()}
        ga = dict(g.attrs)
        branches.append(Branch(ga["kind"], ga["origin"], ga["status"], int(ga["n_shift"]), data, ga))
        i += 1
    sp = root["special"]
    special = {name: np.asarray(sp[name][:]) for name in SPECIAL_FIELDS}
    special["name"] = np.array([SPECIAL_KINDS[int(k)] for k in special["kind"]], dtype=object)
    return attrs, branches, special
