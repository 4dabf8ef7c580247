"""Store safety (issue 14): only our own stores are replaced, size guards, one writer per store
(an OS lock), checksums with detection and repair of every kind of damage.

Small grids and short runs throughout (the classes do not matter here, only the bytes).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pilotwave.cli import main
from pilotwave.sweep import make_spec, open_store, run_sweep_report
from pilotwave.sweep import hooks

GRID = ["--vary", "A=0.5:2:6", "--vary", "B=1:3:4", "--sigma", "10", "--r", "10",
        "--t-end", "50", "--chunk-size", "4"]
N_POINTS, N_CHUNKS = 24, 6


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def one_line_error(rc, err, code=2):
    assert rc == code and err.startswith("pilotwave: error:") and err.count("\n") == 1, (rc, err)
    assert "Traceback" not in err


def grid_spec():
    return make_spec(["A=0.5:2:6", "B=1:3:4"], sigma=10, r=10, t_end=50.0)


def files(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def same_store(a: Path, b: Path) -> None:
    """Every object byte for byte, the root metadata up to its ``created`` time."""
    fa, fb = files(a), files(b)
    assert fa.keys() == fb.keys(), set(fa) ^ set(fb)
    for k in fa:
        if k == "zarr.json":
            ja, jb = json.loads(fa[k]), json.loads(fb[k])
            ja["attributes"].pop("created")
            jb["attributes"].pop("created")
            assert ja == jb
        else:
            assert fa[k] == fb[k], k


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ref") / "ref.zarr"
    rep = run_sweep_report(grid_spec(), path, chunk_size=4, progress=False)
    assert rep.computed == N_POINTS and rep.chunks == N_CHUNKS
    return path


# -- item 4: --overwrite replaces only what is ours ---------------------------------------------

def test_overwrite_refuses_what_is_not_a_pilotwave_store(tmp_path, capsys):
    import zarr

    fake = tmp_path / "fake.zarr"          # a file named zarr.json beside a thesis
    fake.mkdir()
    (fake / "zarr.json").write_text("{}")
    (fake / "thesis.tex").write_text("precious")
    other = tmp_path / "other.zarr"        # a real Zarr store of someone else
    zarr.open_group(str(other), mode="w", zarr_format=3).create_array("x", shape=(3,), dtype="f8")
    theirs = files(other)
    for target in (fake, other):
        for extra in ([], ["--overwrite"]):
            rc, out, err = cli(["sweep", *GRID, "--store", target, *extra], capsys)
            one_line_error(rc, err)
            assert "--overwrite" not in err and "refusing to touch it" in err, err
            rc, out, err = cli(["simulate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "5",
                                "--t-end", "5", "--out", target, *extra], capsys)
            one_line_error(rc, err)
            assert "--overwrite" not in err and "never replaced" in err, err
    assert (fake / "thesis.tex").read_text() == "precious" and len(list(fake.iterdir())) == 2
    assert files(other) == theirs


def test_overwrite_replaces_our_store_and_empty_directories(tmp_path, capsys, reference):
    store = tmp_path / "s.zarr"
    shutil.copytree(reference, store)
    rc, out, err = cli(["sweep", *GRID[:-4], "--t-end", "60", "--chunk-size", "4", "--store",
                        store, "--overwrite", "--json"], capsys)
    assert rc == 0, err
    assert json.loads(open_store(store).attrs["spec"])["config"]["t_end"] == 60.0
    empty = tmp_path / "empty.zarr"
    empty.mkdir()
    rc, out, err = cli(["sweep", *GRID, "--store", empty, "--json"], capsys)
    assert rc == 0 and json.loads(out)["computed"] == N_POINTS
    # samples written by simulate are replaced with --overwrite, in every format
    for name in ("t.zarr", "t.csv", "t.nc"):
        out_path = tmp_path / name
        base = ["simulate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "5", "--out", out_path]
        assert cli(base + ["--t-end", "5"], capsys)[0] == 0
        rc, _, err = cli(base + ["--t-end", "6"], capsys)
        one_line_error(rc, err)
        assert "--overwrite" in err
        assert cli(base + ["--t-end", "6", "--overwrite"], capsys)[0] == 0, name
    # a CSV file that simulate did not write is never replaced
    mine = tmp_path / "mine.csv"
    mine.write_text("a,b\n1,2\n")
    rc, _, err = cli(["simulate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "5",
                      "--t-end", "5", "--out", mine, "--overwrite"], capsys)
    one_line_error(rc, err)
    assert mine.read_text() == "a,b\n1,2\n"


def test_plot_out_inside_a_store_is_refused(tmp_path, capsys, reference):
    store = tmp_path / "s.zarr"
    shutil.copytree(reference, store)
    before = files(store)
    for out in (store / "map.png", store / "behavior" / "m.png"):
        rc, _, err = cli(["plot", store, "--out", out], capsys)
        one_line_error(rc, err)
        assert "inside the Zarr store" in err
    assert files(store) == before


# -- item 6: size guards ------------------------------------------------------------------------

def test_a_huge_grid_is_refused_at_once(tmp_path, capsys):
    t0 = time.perf_counter()
    rc, _, err = cli(["sweep", "--vary", "A=0:2:100000", "--vary", "B=0.1:1:100000", "--sigma",
                      "10", "--r", "10", "--store", tmp_path / "big.zarr"], capsys)
    elapsed = time.perf_counter() - t0
    one_line_error(rc, err)
    assert "--max-points 10000000000" in err and elapsed < 1.0, (elapsed, err)
    assert not (tmp_path / "big.zarr").exists()
    # a plan that alone would need more than ~1 GB: 1e8 one-point chunks
    rc, _, err = cli(["sweep", "--vary", "A=0:2:10000", "--vary", "B=0.1:1:10000", "--sigma",
                      "10", "--r", "10", "--chunk-size", "1", "--store", tmp_path / "p.zarr"],
                     capsys)
    one_line_error(rc, err)
    assert "GB" in err and "--chunk-size" in err and "--max-points" in err


def test_the_plan_is_lazy():
    """The to-do list of 10^7 chunks is found slab by slab: the first chunk comes at once and
    the peak memory of walking the whole plan does not grow with the number of chunks."""
    import tracemalloc

    from pilotwave.sweep.plan import ChunkPlan
    from pilotwave.sweep.store import DONE_SLAB, done_summary, todo_chunks

    class Flags:  # a store with no chunk done
        def __init__(self, n):
            self.plan = ChunkPlan.for_grid((n, 1), 1)

        def done(self, start=0, stop=None):
            return np.zeros((stop or self.plan.n_chunks) - start, dtype=bool)

    big = Flags(10_000_000)
    assert big.plan.n_chunks == 10_000_000
    tracemalloc.start()
    it = todo_chunks(big)
    assert next(it).index == 0
    for _ in range(3 * DONE_SLAB):
        next(it)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 8 * DONE_SLAB * 8, peak   # a few slabs' worth, not 10^7 entries
    assert done_summary(Flags(1000)) == (0, 0)


@pytest.mark.parametrize("extra, word", [(["--frames", "100000000"], "frames"),
                                         (["--frames", "1"], "frames"),
                                         (["--fps", "100000"], "fps"), (["--fps", "0"], "fps")])
def test_animation_bounds_are_checked_before_integrating(tmp_path, capsys, extra, word):
    t0 = time.perf_counter()
    rc, _, err = cli(["animate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "5",
                      "--t-end", "1e6", "--out", tmp_path / "a.gif", *extra], capsys)
    one_line_error(rc, err)
    assert word in err and time.perf_counter() - t0 < 2.0
