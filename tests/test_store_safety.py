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
import sweep_hooks as hooks
from storecheck import assert_same_bytes, interrupt_after_chunks, snapshot as files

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
    """The sweep of GRID as `pilotwave sweep` runs it (early exit, the CLI's default)."""
    return make_spec(["A=0.5:2:6", "B=1:3:4"], sigma=10, r=10, t_end=50.0, early_exit=True)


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


# -- item 1: one writer per store ---------------------------------------------------------------

def test_a_second_writer_is_refused_naming_the_holder_or_waits(tmp_path, capsys, reference):
    import socket
    import threading

    from pilotwave.sweep.lock import StoreLock

    store = tmp_path / "s.zarr"
    lock = StoreLock(store)
    try:
        t0 = time.perf_counter()
        rc, _, err = cli(["sweep", *GRID, "--store", store], capsys)
        one_line_error(rc, err)
        assert f"pid {os.getpid()} host {socket.gethostname()}" in err and "--wait" in err
        assert time.perf_counter() - t0 < 5 and not store.exists()
        threading.Timer(1.0, lock.release).start()
        rc, out, err = cli(["sweep", *GRID, "--store", store, "--wait", "--json"], capsys)
        assert rc == 0 and json.loads(out)["computed"] == N_POINTS, err
    finally:
        lock.release()
    assert_same_bytes(store, reference)


def run_cli_process(args, env):
    code = hooks.cli_code(args)
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def done_flags(store: Path) -> int:
    d = store / "chunk_done" / "c"
    return sum(1 for p in d.iterdir() if not p.name.startswith(".")) if d.is_dir() else 0


def crowd(tmp_path, reference, n: int, delay: float) -> None:
    """n simultaneous creators (the lock holder killed with SIGKILL after 2 chunks), then n
    simultaneous resumers (half of them with --wait): one store, bitwise the uninterrupted
    one; every process either wrote, was refused in one line naming the holder, or waited; no
    chunk computed twice after the kill."""
    store = tmp_path / "crowd.zarr"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), **{hooks.DELAY: str(delay)})
    procs = [run_cli_process(["sweep", *GRID, "--store", store], env) for _ in range(n)]
    deadline = time.monotonic() + 600
    # the holder sleeps `delay` after each chunk: kill it once the others have all given up
    while (done_flags(store) < 1 or sum(p.poll() is None for p in procs) > 1) \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    holder = int((tmp_path / ".crowd.zarr.lock").read_text().split()[1])
    assert done_flags(store) < N_CHUNKS, "the holder finished before the others tried: raise delay"
    os.kill(holder, signal.SIGKILL)
    outcomes = [(p.pid, p.wait(timeout=300), *p.communicate()) for p in procs]
    for pid, rc, out, err in outcomes:
        assert "Traceback" not in err, err
        if pid == holder:
            assert rc == -signal.SIGKILL
        else:
            assert rc == 2 and "in use by another writer" in err and err.count("\n") == 1, err
    missing = N_CHUNKS - done_flags(store)
    assert 0 < missing < N_CHUNKS
    log = tmp_path / "log"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), **{hooks.LOG: str(log)})
    procs = [run_cli_process(["sweep", *GRID, "--store", store, "--json"]
                             + (["--wait"] if k % 2 else []), env) for k in range(n)]
    outcomes = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    computed = 0
    for k, (rc, out, err) in enumerate(outcomes):
        assert "Traceback" not in err, err
        if rc == 0:
            computed += json.loads(out)["computed"]
        else:
            assert k % 2 == 0 and rc == 2 and "in use by another writer" in err, (k, rc, err)
    assert computed == 4 * missing
    assert len(log.read_text().splitlines()) == missing   # each missing chunk computed once
    assert_same_bytes(store, reference)
    assert not list(tmp_path.glob(".crowd.zarr.creating-*"))


def test_creators_and_resumers_at_once(tmp_path, reference):
    crowd(tmp_path, reference, 4, delay=4.0)


@pytest.mark.slow
def test_twenty_creators_and_twenty_resumers(tmp_path, reference):
    crowd(tmp_path, reference, 20, delay=20.0)


# -- item 2: checksums, verification, repair ------------------------------------------------------

def flip_byte(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0x10
    p.write_bytes(bytes(b))


def truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])


def swap(a: Path, b: Path) -> None:
    x, y = a.read_bytes(), b.read_bytes()
    a.write_bytes(y)
    b.write_bytes(x)


def edit_json(p: Path, change) -> None:
    meta = json.loads(p.read_text())
    change(meta)
    p.write_text(json.dumps(meta, indent=2))


CORRUPTIONS = {
    # name: (damage, chunks that must be named (None: metadata))
    "truncated behavior chunk": (lambda s: truncate(s / "behavior/c/2/0"), [2]),
    "deleted behavior chunk": (lambda s: (s / "behavior/c/2/0").unlink(), [2]),
    "deleted velocity chunk": (lambda s: (s / "mean_velocity/c/1/0").unlink(), [1]),
    "bit flip in a velocity chunk": (lambda s: flip_byte(s / "mean_velocity/c/3/0"), [3]),
    "swapped chunk files": (lambda s: swap(s / "mean_velocity/c/1/0", s / "mean_velocity/c/4/0"),
                            [1, 4]),
    "garbage done flag": (lambda s: (s / "chunk_done/c/5").write_bytes(b"\x00garbage\xff"), [5]),
    "truncated digest": (lambda s: truncate(s / "chunk_digest/c/0"), [0]),
    "edited t_end attribute": (lambda s: edit_json(
        s / "zarr.json", lambda m: m["attributes"].__setitem__("t_end", 999.0)), None),
    "edited dtype": (lambda s: edit_json(
        s / "behavior/zarr.json", lambda m: m.__setitem__("data_type", "int16")), None),
    "edited variable attribute": (lambda s: edit_json(
        s / "behavior/zarr.json", lambda m: m["attributes"].__setitem__("flag_meanings", "x")),
        None),
    "deleted coordinate": (lambda s: (s / "A/c/0").unlink(), None),
}


@pytest.mark.parametrize("kind", list(CORRUPTIONS))
def test_every_corruption_is_detected_and_repaired(tmp_path, capsys, reference, kind):
    damage, chunks = CORRUPTIONS[kind]
    store = tmp_path / "s.zarr"
    shutil.copytree(reference, store)
    damage(store)
    # verify: exit 3, every damaged chunk (or the metadata) named
    rc, out, err = cli(["verify", store], capsys)
    assert rc == 3 and "verify --repair" in err, (kind, rc, out, err)
    if chunks is None:
        assert "metadata" in out, out
    else:
        for i in chunks:
            assert f"chunk {i}:" in out, (kind, out)
    # every other reader: one line naming the damage and the repair command
    for args in (["plot", store, "--out", tmp_path / "m.png"], ["ensemble", store, "--over", "A"]):
        rc, _, err = cli(args, capsys)
        one_line_error(rc, err)
        assert "damaged" in err and "verify --repair" in err, (kind, err)
        if chunks is not None:
            assert f"chunk {chunks[0]}" in err
    assert not (tmp_path / "m.png").exists()
    # the same sweep again recomputes what is damaged, says which, and ends bitwise equal
    rc, out, err = cli(["sweep", *GRID, "--store", store, "--json"], capsys)
    assert rc == 0, (kind, err)
    js = json.loads(out)
    if chunks is not None:
        assert js["computed"] == 4 * len(chunks), (kind, js)
        for i in chunks:
            assert f"chunk {i}:" in err and "recomputing" in err, (kind, err)
    assert js["repaired"], js
    assert_same_bytes(store, reference)
    rc, out, err = cli(["verify", store, "--json"], capsys)
    assert rc == 0 and json.loads(out)["intact"], (kind, out, err)


def test_verify_repair_needs_no_sweep_options(tmp_path, capsys, reference):
    store = tmp_path / "s.zarr"
    shutil.copytree(reference, store)
    (store / "flags/c/0/0").unlink()
    flip_byte(store / "maxima_X/c/3/0/0")
    rc, out, err = cli(["verify", store, "--repair"], capsys)
    assert rc == 0 and "chunk 0:" in out and "chunk 3:" in out and "8 trajectories recomputed" in out
    assert_same_bytes(store, reference)
    assert cli(["verify", store], capsys)[0] == 0


def test_every_object_carries_a_crc32c(reference):
    for meta in reference.rglob("zarr.json"):
        m = json.loads(meta.read_text())
        if m.get("node_type") == "array":
            assert m["codecs"][-1]["name"] == "crc32c", meta
    from pilotwave.sweep.integrity import HASH_ATTR
    assert len(json.loads((reference / "zarr.json").read_text())["attributes"][HASH_ATTR]) == 64


# -- item 3: an unfinished store says so ------------------------------------------------------

def test_an_unfinished_store_is_drawn_as_such(tmp_path, capsys, monkeypatch):
    from pilotwave.plot import map_figure
    from pilotwave.plot.style import NOT_COMPUTED_COLOR, NOT_COMPUTED_LABEL
    from pilotwave.sweep import SweepInterrupted

    store = tmp_path / "half.zarr"
    interrupt_after_chunks(monkeypatch, 2)
    with pytest.raises(SweepInterrupted):
        run_sweep_report(grid_spec(), store, chunk_size=4, progress=False)
    rc, out, err = cli(["plot", store, "--out", tmp_path / "half.png"], capsys)
    assert rc in (0, None) and (tmp_path / "half.png").stat().st_size > 0
    assert "unfinished: 2 of 6 chunks (33.3% of the points)" in err and "not computed" in err
    fig = map_figure(open_store(store))
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert NOT_COMPUTED_LABEL in labels
    mesh = next(c for c in ax.collections if c.get_gid() == "behavior")
    from matplotlib.colors import to_rgba
    assert mesh.get_cmap().get_bad().tolist() == list(to_rgba(NOT_COMPUTED_COLOR))
    assert np.ma.getmaskarray(mesh.get_array()).sum() == N_POINTS - 8
    rc, out, err = cli(["ensemble", store, "--over", "A", "--json"], capsys)
    assert "2 of 6 chunks" in err
    # a finished store draws no such entry and says nothing
    rc, out, err = cli(["sweep", *GRID, "--store", store, "--json"], capsys)
    assert rc == 0 and json.loads(out)["done_fraction"] == 1.0
    fig = map_figure(open_store(store))
    assert NOT_COMPUTED_LABEL not in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    rc, out, err = cli(["plot", store, "--out", tmp_path / "full.png"], capsys)
    assert rc in (0, None) and "unfinished" not in err


# -- item 7: the cluster, a full disk ------------------------------------------------------------

def test_plain_tcp_to_another_machine_is_flagged():
    from pilotwave.sweep.executors import insecure_address

    assert insecure_address("tcp://10.0.0.5:8786") and insecure_address("tcp://login1:8786")
    for safe in ("tcp://127.0.0.1:8786", "tcp://localhost:8786", "tls://10.0.0.5:8786",
                 "tcp://[::1]:8786"):
        assert not insecure_address(safe), safe


def test_tls_certificates_are_checked_up_front(tmp_path, capsys):
    rc, _, err = cli(["sweep", *GRID, "--store", tmp_path / "s.zarr", "--scheduler",
                      "tls://10.0.0.5:8786", "--tls-ca-file", tmp_path / "nope.pem"], capsys)
    one_line_error(rc, err)
    assert "tls-ca-file" in err and not (tmp_path / "s.zarr").exists()


def test_no_live_worker_is_said_and_stops_resumably(tmp_path, capsys, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from pilotwave.sweep import ClusterOptions, SweepStopped
    from pilotwave.sweep import executors

    monkeypatch.setattr(executors, "NO_WORKER_WARN_S", 0.5)
    store = tmp_path / "s.zarr"
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        t0 = time.perf_counter()
        with pytest.raises(SweepStopped) as exc:
            run_sweep_report(grid_spec(), store, chunk_size=4, scheduler=client, progress=False,
                             cluster=ClusterOptions(worker_timeout=2.0))
        assert time.perf_counter() - t0 < 30
    msg = str(exc.value)
    assert "no live dask worker" in msg and "--worker-timeout 2" in msg
    assert f"0 of {N_CHUNKS} chunks are in {store}: rerun the same command" in msg
    assert "no live dask worker" in capsys.readouterr().err     # said while waiting


def test_a_full_disk_names_the_store_and_how_to_resume(tmp_path, capsys, monkeypatch, reference):
    import errno

    from pilotwave.sweep.store import ZarrStore

    real = ZarrStore.write
    calls = []

    def full(self, chunk, arrays):
        calls.append(chunk.index)
        if len(calls) > 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, chunk, arrays)

    store = tmp_path / "s.zarr"
    monkeypatch.setattr(ZarrStore, "write", full)
    rc, _, err = cli(["sweep", *GRID, "--store", store], capsys)
    one_line_error(rc, err, code=3)
    assert "No space left on device" in err and str(store) in err
    assert "2 of 6 chunks" in err and "rerun the same command to resume" in err
    monkeypatch.setattr(ZarrStore, "write", real)
    rc, out, err = cli(["sweep", *GRID, "--store", store, "--json"], capsys)
    assert rc == 0 and json.loads(out)["computed"] == 16
    assert_same_bytes(store, reference)
