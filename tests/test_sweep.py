"""Sweeps: specification and ``--vary`` parsing, chunk planning, the Zarr store, resume after
SIGKILL/SIGINT, refusal of another sweep's store, dask.distributed, progress, memory bounds.

Test-only hooks (tests/sweep_hooks.py, wrapped around the package's functions): ``PILOTWAVE_SWEEP_TEST_DELAY`` makes the writer sleep
after each chunk (to kill a sweep after a chosen number of chunks), ``PILOTWAVE_SWEEP_TEST_DIE``
kills a dask worker mid-chunk once, ``PILOTWAVE_SWEEP_TEST_LOG`` logs every chunk computation.
"""

from __future__ import annotations

import datetime as dt
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import pilotwave
from pilotwave.analysis import OUTPUTS, Behavior, RunConfig, cf_attrs, classify_point, evaluate_points
from pilotwave.cli import main
from pilotwave.errors import ParameterError
from pilotwave.model import Params
from pilotwave.sweep import (CREATED_ATTR, ChunkPlan, SpecMismatchError, StoreError, make_spec,
                             open_store, parse_vary, run_sweep, run_sweep_report)
import sweep_hooks as hooks
from pilotwave.sweep.progress import BarProgress, NoProgress, make_progress
from pilotwave.sweep.store import STORED, stored_dtype
from storecheck import assert_same_store, snapshot

# 6 x 4 = 24 points in 6 chunks of one row (4 points) each; t_end small: classes do not matter
# --no-early-exit: the same sweep as the API's make_spec default (the ``reference`` store); the
# CLI's default, early exit, is checked in test_cli_sweep_early_exit_is_the_default
GRID = ["--vary", "A=0.5:2:6", "--vary", "B=1:3:4", "--sigma", "10", "--r", "10",
        "--t-end", "200", "--chunk-size", "4", "--no-early-exit"]
N_POINTS, N_CHUNKS, CHUNK = 24, 6, 4


def grid_spec(**kw):
    args = dict(sigma=10, r=10, t_end=200.0) | kw
    return make_spec(["A=0.5:2:6", "B=1:3:4"], **args)


def cli(args, capsys):
    """Run ``pilotwave ARGS`` in this process; returns (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def default_sigint() -> None:
    """A child started from a shell's background job inherits SIGINT ignored; give it back the
    default, so that Python installs its KeyboardInterrupt handler as it does for a user."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_subprocess(args, env=None, **kw):
    code = hooks.cli_code(args)
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint, **kw)


def done_count(store: Path) -> int:
    """Chunks flagged done, read the way an outside observer can: the flag objects present."""
    d = store / "chunk_done" / "c"
    if not d.is_dir():
        return 0
    return sum(1 for p in d.iterdir() if not p.name.endswith(".partial"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The uninterrupted sweep of GRID, through the Python API."""
    path = tmp_path_factory.mktemp("ref") / "ref.zarr"
    report = run_sweep_report(grid_spec(), path, chunk_size=CHUNK, progress=False)
    assert report.computed == N_POINTS and report.chunks == N_CHUNKS
    return path


# -- specification -----------------------------------------------------------------------------

def test_parse_vary_linspace_and_values():
    a = parse_vary("A=0:2:5")
    assert a.name == "A" and a.values.dtype == np.float64
    assert np.array_equal(a.values, np.linspace(0, 2, 5)) and a.linspace == (0.0, 2.0, 5)
    assert np.array_equal(parse_vary("B=3:7:1").values, [3.0])   # N = 1 means START
    assert np.array_equal(parse_vary("X0 = 1.5, -2, 3e-1").values, [1.5, -2.0, 0.3])
    assert np.array_equal(parse_vary("sigma=35").values, [35.0])
    spec = make_spec({"A": (0, 1, 3), "B": [1, 2], "r": "1:2:2"}, sigma=10)
    assert spec.dims == ("A", "B", "r") and spec.shape == (3, 2, 2) and spec.size == 12


BAD_VARY = [
    ("A0:2:3", "no '='"), ("C=0:1:3", "unknown quantity 'C'"), ("a=0:1:3", "case-sensitive"),
    ("=0:1:3", "no NAME"), ("A=0:1", "START:STOP:N"), ("A=0:1:2:3", "START:STOP:N"),
    ("A=:1:3", "START is missing"), ("A=0:1:", "N is missing"), ("A=0:1:0", "N = 0 must be >= 1"),
    ("A=0:1:-2", "must be an integer >= 1"), ("A=0:1:2.5", "must be an integer >= 1"),
    ("A=0:1:x", "must be an integer >= 1"), ("A=zero:1:3", "START = 'zero' is not a number"),
    ("A=0:one:3", "STOP = 'one' is not a number"), ("A=nan:1:3", "finite"),
    ("A=0:inf:3", "finite"), ("A=1,,2", "value 2 is empty"), ("A=1,b", "'b' is not a number"),
    ("A=1,inf", "finite"), ("A=", "no values"), ("B=0:1:2", "B is swept more than once"),
]


@pytest.mark.parametrize("text,fragment", BAD_VARY)
def test_bad_vary_exits_2_with_one_line(text, fragment, capsys, tmp_path):
    store = tmp_path / "bad.zarr"
    rc, out, err = cli(["sweep", "--vary", text, "--vary", "B=1:2:2", "--sigma", "10", "--r", "10",
                        "--store", store], capsys)
    assert rc == 2 and out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("pilotwave: error: --vary") and fragment in err, err
    assert not store.exists()


def test_bad_vary_in_a_real_process(tmp_path):
    p = run_subprocess(["sweep", "--vary", "A=0:2", "--B", "1", "--sigma", "10", "--r", "10",
                        "--store", tmp_path / "x.zarr"])
    out, err = p.communicate(timeout=120)
    assert p.returncode == 2 and out == ""
    assert err.count("\n") == 1 and "START:STOP:N" in err and "Traceback" not in err


@pytest.mark.parametrize("kwargs,fragment", [
    (dict(vary=["A=0:1:2", "A=1:2:2"]), "swept more than once"),
    (dict(vary=["A=0:1:2", "B=1:2:2", "r=1:2:2", "sigma=1:2:2"]), "at most 3"),
    (dict(vary=[]), "at least one"),
    (dict(vary=["A=0:1:2"], sigma=None), "sigma"),
    (dict(vary=["A=0:1:2"], B=None), "B is required"),
    (dict(vary=["A=0:1:2"], A=0.5), "both swept"),
    (dict(vary=["x0=0:1:2"]), "custom"),
    (dict(vary=["A=0:1:2"], X0=1.0), "custom"),
    (dict(vary=["A=0:1:2"], ic="custom"), "X0"),
    (dict(vary=["B=0:1:3"]), "B = 0.0"),                       # pi/B needs B > 0
    (dict(vary=["r=0.5:3:3"], ic="walker"), "r = 0.5"),          # sqrt(r - 1)
    (dict(vary=["sigma=-1:3:3"]), "sigma = -1.0"),
    (dict(vary=["A=-1:3:3"]), "A = -1.0"),
    (dict(vary=["A=0:1:2"], t_end=-5.0), "t_end"),
    (dict(vary=["A=0:1:2"], preset="fast"), "preset"),
    (dict(vary=["A=0:1:2"], rtol=1.0), "rtol"),
    (dict(vary=["A=0:1:2"], model="lorenz"), "model"),
    (dict(vary=["A=0:1:2"], ic="resting"), "ic"),
])
def test_spec_validation(kwargs, fragment):
    swept = {v.partition("=")[0] for v in kwargs["vary"]}
    args = {k: v for k, v in dict(sigma=10.0, r=10.0, A=1.0, B=1.0).items() if k not in swept}
    args |= {k: v for k, v in kwargs.items() if k != "vary"}
    for k in [k for k, v in args.items() if v is None]:
        del args[k]
    with pytest.raises(ParameterError) as exc:
        make_spec(kwargs["vary"], **args)
    assert fragment in str(exc.value), str(exc.value)


@pytest.mark.parametrize("opt,fragment", [(["--scheduler", "fast"], "scheduler"),
                                          (["--scheduler", "local:0"], "scheduler"),
                                          (["--chunk-size", "0"], "chunk_size"),
                                          (["--ic", "custom"], "X0"),
                                          (["--X0", "1"], "custom")])
def test_bad_options_exit_2(opt, fragment, capsys, tmp_path):
    store = tmp_path / "s.zarr"
    rc, out, err = cli(["sweep", *GRID, "--store", store, *opt], capsys)
    assert rc == 2 and err.count("\n") == 1 and fragment in err, err
    assert not store.exists()


# -- planning ----------------------------------------------------------------------------------

@pytest.mark.parametrize("shape", [(7,), (5, 3), (4, 5, 6), (1, 1), (3, 1000), (2, 1, 9)])
@pytest.mark.parametrize("chunk_size", [1, 2, 5, 7, 64, 1000, 10**6])
def test_plan_is_a_c_order_partition_into_boxes(shape, chunk_size):
    plan = ChunkPlan.for_grid(shape, chunk_size)
    flat = np.arange(int(np.prod(shape))).reshape(shape)
    seen = []
    for i, chunk in enumerate(plan):
        assert chunk.index == i and 1 <= chunk.size <= chunk_size
        block = flat[chunk.region].reshape(-1)
        assert np.array_equal(block, np.arange(block[0], block[0] + block.size))  # contiguous
        seen.append(block)
    assert np.array_equal(np.concatenate(seen), flat.reshape(-1))  # every point once, in C order
    assert plan.chunk_sizes(range(len(plan))) == flat.size


# -- results -----------------------------------------------------------------------------------

def test_sweep_equals_per_point_results(reference):
    ds = open_store(reference).load()
    assert ds.behavior.dims == ("A", "B")
    A, B = np.meshgrid(ds.A.values, ds.B.values, indexing="ij")
    cfg = RunConfig(t_end=200.0)
    assert grid_spec().config == cfg
    n = A.size
    out = evaluate_points({"A": A.ravel(), "B": B.ravel(), "sigma": np.full(n, 10.0),
                           "r": np.full(n, 10.0)}, cfg)
    for name in STORED:
        got = ds[name].values.reshape((n,) + ds[name].shape[2:])
        want = np.asarray(out[name]).astype(stored_dtype(name))
        assert got.tobytes() == want.tobytes(), name
    for i, j in np.ndindex(A.shape):
        one = classify_point(Params(10.0, 10.0, float(A[i, j]), float(B[i, j])), "stationary", cfg)
        assert one["behavior"] == Behavior(int(ds.behavior[i, j])).name
        for key in ("mean_velocity", "sample_mean_velocity", "drift_velocity", "lyapunov",
                    "max_abs_X"):
            assert np.array_equal(one[key], ds[key].values[i, j], equal_nan=True), key
    assert (ds.chunk_done.values == 1).all()
    assert set(np.unique(ds.behavior.values)) <= {b.value for b in Behavior}


def test_memory_store_and_other_chunkings_equal_the_store(reference):
    ref = open_store(reference).load()
    for chunk_size in (CHUNK, 7, 1000):
        mem = run_sweep(grid_spec(), None, chunk_size=chunk_size, progress=False)
        for name in STORED:
            assert mem[name].values.tobytes() == ref[name].values.tobytes(), (chunk_size, name)
            assert mem[name].dims == ref[name].dims


def test_one_and_three_dimensional_sweeps():
    # the Bragg set-up: custom IC with X0 fixed, x0 = pi/B per point
    spec = make_spec(["B=1:3:5"], sigma=10, r=10, A=1.0, ic="custom", X0=3.0, t_end=100.0)
    ds = run_sweep(spec, None, chunk_size=2, progress=False)
    assert ds.behavior.dims == ("B",) and ds.maxima_X.dims == ("B", "maximum")
    out = evaluate_points({"B": ds.B.values, "A": np.full(5, 1.0), "sigma": np.full(5, 10.0),
                           "r": np.full(5, 10.0), "X0": np.full(5, 3.0)}, spec.config)
    assert ds.mean_velocity.values.tobytes() == out["mean_velocity"].tobytes()
    assert ds.attrs["X0"] == 3.0 and "x0 pi/B per point" in ds.attrs["initial_condition_rule"]

    spec = make_spec(["sigma=5,10", "r=2:10:3", "A=0.5,1"], B=1.0, t_end=100.0, lyapunov=False)
    ds = run_sweep(spec, None, chunk_size=4, progress=False)
    assert ds.behavior.dims == ("sigma", "r", "A") and ds.attrs["chunk_shape"] == [1, 2, 2]
    S, R, A = np.meshgrid(ds.sigma.values, ds.r.values, ds.A.values, indexing="ij")
    out = evaluate_points({"sigma": S.ravel(), "r": R.ravel(), "A": A.ravel(),
                           "B": np.full(S.size, 1.0)}, spec.config)
    assert ds.behavior.values.ravel().tobytes() == out["behavior"].tobytes()
    # no exponent where the class did not need one (periodic or at rest)
    lyap = ds.lyapunov.values.ravel()
    decided = (ds.maxima_per_period.values.ravel() > 0) | (ds.behavior.values.ravel() == 0)
    assert np.isnan(lyap[decided]).all() and decided.any()


def test_fast_region_write_is_byte_identical_to_xarray_region_write(tmp_path, reference):
    from pilotwave.sweep.executors import compute_chunk
    from pilotwave.sweep.store import ZarrStore

    spec = grid_spec()
    fast = ZarrStore.open(tmp_path / "fast.zarr", spec, CHUNK, CHUNK)
    slow = ZarrStore.open(tmp_path / "xarray.zarr", spec, CHUNK, CHUNK)
    for chunk in fast.plan:
        arrays = compute_chunk(spec.points(chunk.region), spec.config)
        fast.write(chunk, arrays)
        slow.write_with_xarray(chunk, arrays)
    assert_same_store(tmp_path / "fast.zarr", tmp_path / "xarray.zarr")
    assert_same_store(tmp_path / "fast.zarr", reference)


def test_store_attributes_and_layout_complete(reference):
    ds = open_store(reference)
    spec = grid_spec()
    at = ds.attrs
    assert at["sigma"] == 10.0 and at["r"] == 10.0 and "A" not in at and "B" not in at
    assert at["swept"] == "A B"
    assert json.loads(at["spec"]) == json.loads(spec.to_json())
    for k, v in spec.config.as_attrs().items():
        assert at[k] == v, k
    assert any(k.startswith("threshold_") for k in at)
    assert at["pilotwave_version"] == pilotwave.__version__
    created = dt.datetime.fromisoformat(at[CREATED_ATTR])
    assert created.utcoffset() == dt.timedelta(0)
    assert abs((dt.datetime.now(dt.timezone.utc) - created).total_seconds()) < 3600
    assert at["chunk_size"] == CHUNK and at["n_chunks"] == N_CHUNKS and at["chunk_shape"] == [1, 4]
    assert at["initial_condition_rule"].startswith("stationary")
    # dimensions, coordinates, variables
    assert tuple(ds.behavior.dims) == ("A", "B") and ds.sizes["maximum"] == 16
    assert ds.A.dtype == np.float64 and np.array_equal(ds.A.values, np.linspace(0.5, 2, 6))
    assert np.array_equal(ds.B.values, np.linspace(1, 3, 4))
    assert set(ds.data_vars) == set(OUTPUTS) | {"maxima_X", "displacement", "chunk_done", "chunk_digest"}
    assert ds.maxima_X.dims == ("A", "B", "maximum") and ds.chunk_done.dims == ("chunk",)
    assert ds.displacement.dims == ("A", "B", "checkpoint") and ds.sizes["checkpoint"] == 12
    assert ds.displacement.attrs["checkpoint_times"][-1] == at["t_end"]
    assert json.loads((reference / "displacement" / "zarr.json").read_text())["chunk_grid"][
        "configuration"]["chunk_shape"] == [1, 4, 12]
    ints = {"behavior": np.int8, "status": np.int8, "lyapunov_computed": np.int8,
            "flags": np.int16, "n_maxima": np.int64,
            "maxima_per_period": np.int64, "steps_accepted": np.int64, "steps_rejected": np.int64}
    for name in OUTPUTS:
        assert ds[name].dtype == ints.get(name, np.float64), name
        assert ds[name].attrs["long_name"]
    cf = cf_attrs()
    assert np.array_equal(ds.behavior.attrs["flag_values"], cf["flag_values"])
    assert ds.behavior.attrs["flag_values"].dtype == np.int8
    assert ds.behavior.attrs["flag_meanings"] == cf["flag_meanings"]
    assert "time" not in ds.dims and "final_state" not in ds
    meta = json.loads((reference / "zarr.json").read_text())
    assert meta["zarr_format"] == 3 and "consolidated_metadata" not in meta
    assert json.loads((reference / "behavior" / "zarr.json").read_text())["chunk_grid"][
        "configuration"]["chunk_shape"] == [1, 4]


def test_cli_json_summary_and_rerun(tmp_path, capsys, reference):
    store = tmp_path / "j.zarr"
    rc, out, err = cli(["sweep", *GRID, "--store", store, "--json"], capsys)
    assert rc == 0 and err == "" and out.count("\n") == 1
    js = json.loads(out)
    for key in ("store", "trajectories", "computed", "elapsed_s", "trajectories_per_s", "counts"):
        assert key in js
    assert js["store"] == str(store) and js["trajectories"] == N_POINTS and js["computed"] == N_POINTS
    assert js["elapsed_s"] > 0 and js["trajectories_per_s"] > 0
    assert set(js["counts"]) == {b.name for b in Behavior} and sum(js["counts"].values()) == N_POINTS
    assert_same_store(store, reference)   # CLI and API give the same store
    rc, out, _ = cli(["sweep", *GRID, "--store", store, "--json"], capsys)
    again = json.loads(out)
    assert rc == 0 and again["computed"] == 0 and again["chunks_resumed"] == N_CHUNKS
    assert again["counts"] == js["counts"]
    # the store made through the API resumes from the CLI too (identical specification)
    copy = tmp_path / "copy.zarr"
    shutil.copytree(reference, copy)
    rc, out, _ = cli(["sweep", *GRID, "--store", copy, "--json"], capsys)
    assert rc == 0 and json.loads(out)["computed"] == 0


def test_cli_fixed_values_and_custom_initial_condition(tmp_path, capsys):
    """Fixed --A/--B (case-sensitive option names), --ic custom with --x0 fixed and X0 swept."""
    store = tmp_path / "basin.zarr"
    rc, out, err = cli(["sweep", "--vary", "X0=-3:3:5", "--ic", "custom", "--x0", "0.5",
                        "--A", "1", "--B", "5", "--sigma", "10", "--r", "10", "--t-end", "100",
                        "--no-lyapunov", "--preset", "paper", "--no-early-exit", "--store", store,
                        "--json"], capsys)
    assert rc == 0, err
    ds = open_store(store)
    assert ds.attrs["A"] == 1.0 and ds.attrs["B"] == 5.0 and ds.attrs["x0"] == 0.5
    assert ds.attrs["swept"] == "X0" and ds.attrs["solver_preset"] == "paper"
    assert ds.attrs["lyapunov_computed"] == 0
    cfg = RunConfig(ic="custom", t_end=100.0, lyapunov=False,
                    settings=make_spec(["A=1"], sigma=1, r=1, B=1, preset="paper").config.settings)
    n = 5
    want = evaluate_points({"X0": np.linspace(-3, 3, n), "x0": np.full(n, 0.5), "A": np.ones(n),
                            "B": np.full(n, 5.0), "sigma": np.full(n, 10.0),
                            "r": np.full(n, 10.0)}, cfg)
    for name in ("behavior", "mean_velocity", "x_min", "maxima_X"):
        assert ds[name].values.tobytes() == want[name].astype(stored_dtype(name)).tobytes(), name


def test_text_summary_and_silent_progress_off_terminal(tmp_path, capsys):
    rc, out, err = cli(["sweep", *GRID, "--store", tmp_path / "t.zarr"], capsys)
    assert rc == 0 and err == ""     # stderr is not a terminal: no progress bar
    assert "24 trajectories" in out and "counts:" in out


def test_progress_bar_on_a_terminal():
    from rich.console import Console

    buf = io.StringIO()
    bar = BarProgress(24, 4, "sweep", console=Console(file=buf, force_terminal=True, width=120))
    with bar:
        for _ in range(3):
            time.sleep(0.05)
            bar.advance(4)
    text = buf.getvalue()
    assert "traj/s" in text and "ETA" in text and "16/24" in text
    assert isinstance(make_progress(False, 10, 0), NoProgress)


def test_progress_silent_when_stderr_is_not_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(make_progress(True, 10, 0), NoProgress)


# -- resume ------------------------------------------------------------------------------------

def test_killed_sweeps_resume_to_the_uninterrupted_store(tmp_path, reference, capsys):
    """SIGKILL after 1, 3 and 5 of 6 chunks (and Ctrl-C after 2), then the same command again:
    the stores end identical to the uninterrupted one."""
    env = dict(os.environ, **{hooks.DELAY: "0.8"})
    cases = {"kill1": (signal.SIGKILL, 1), "kill3": (signal.SIGKILL, 3),
             "kill5": (signal.SIGKILL, 5), "int2": (signal.SIGINT, 2)}
    stores = {name: tmp_path / f"{name}.zarr" for name in cases}
    procs = {name: run_subprocess(["sweep", *GRID, "--store", stores[name]], env=env)
             for name in cases}
    try:
        waiting = set(cases)
        deadline = time.monotonic() + 240
        while waiting and time.monotonic() < deadline:
            for name in sorted(waiting):
                sig, target = cases[name]
                assert procs[name].poll() is None, f"{name} ended before it was interrupted: " \
                                                   f"{procs[name].communicate()}"
                if done_count(stores[name]) >= target:
                    procs[name].send_signal(sig)
                    waiting.discard(name)
            time.sleep(0.02)
        assert not waiting, f"timed out waiting for {waiting}"
        results = {name: (p.wait(timeout=60), *p.communicate()) for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    for name, (sig, target) in cases.items():
        rc, out, err = results[name]
        if sig == signal.SIGKILL:
            assert rc == -signal.SIGKILL
        else:
            assert rc == 130 and "rerun the same command to resume" in err, err
        n_done = done_count(stores[name])
        assert target <= n_done < N_CHUNKS, (name, n_done)
        rc, out, err = cli(["sweep", *GRID, "--store", stores[name], "--json"], capsys)
        assert rc == 0, err
        js = json.loads(out)
        assert js["computed"] == N_POINTS - CHUNK * n_done and js["chunks_resumed"] == n_done
        assert_same_store(stores[name], reference)


def test_changed_specification_is_refused_and_store_left_intact(tmp_path, reference, capsys):
    store = tmp_path / "s.zarr"
    shutil.copytree(reference, store)
    before = snapshot(store)

    def variant(old, new):
        args = list(GRID)
        args[args.index(old)] = new
        return args

    cases = [
        (variant("200", "100"), "t_end"),
        (variant("A=0.5:2:6", "A=0.5:2:7"), "--vary A"),
        (variant("B=1:3:4", "B=1,2,3,4"), "--vary B"),
        (variant("10", "11"), "--sigma"),
        (variant("4", "8"), "chunk_size"),
        (GRID + ["--lyapunov", "all"], "lyapunov"),
        (GRID + ["--preset", "paper"], "preset"),
        (GRID + ["--rtol", "1e-7"], "rtol"),
        (GRID + ["--model", "lowmemory"], "model"),
        (GRID + ["--window", "0.25"], "window"),
        (["--vary", "B=1:3:4", "--vary", "A=0.5:2:6"] + GRID[4:], "swept quantities"),
    ]
    for args, field in cases:
        rc, out, err = cli(["sweep", *args, "--store", store], capsys)
        assert rc == 2 and out == "" and err.count("\n") == 1, (field, err)
        assert field in err and "--overwrite" in err, (field, err)
        assert snapshot(store) == before, field
    with pytest.raises(SpecMismatchError) as exc:
        run_sweep(grid_spec(t_end=100.0), store, progress=False)
    assert exc.value.field.startswith("t_end")
    assert snapshot(store) == before
    # --overwrite replaces it
    rc, out, err = cli(["sweep", *variant("200", "100"), "--store", store, "--overwrite", "--json"],
                       capsys)
    assert rc == 0 and json.loads(out)["computed"] == N_POINTS
    assert json.loads(open_store(store).attrs["spec"])["config"]["t_end"] == 100.0


def test_a_directory_that_is_not_a_store_is_never_touched(tmp_path, capsys):
    d = tmp_path / "data"
    d.mkdir()
    (d / "thesis.tex").write_text("precious")
    for extra in ([], ["--overwrite"]):
        rc, _, err = cli(["sweep", *GRID, "--store", d, *extra], capsys)
        assert rc == 2 and "not a Zarr store" in err
    assert (d / "thesis.tex").read_text() == "precious" and len(list(d.iterdir())) == 1
    with pytest.raises(StoreError):
        run_sweep(grid_spec(), d, progress=False)


# -- dask.distributed --------------------------------------------------------------------------

def test_local_cluster_with_two_workers_equals_local(tmp_path, reference):
    pytest.importorskip("distributed")
    store = tmp_path / "dask.zarr"
    report = run_sweep_report(grid_spec(), store, chunk_size=CHUNK, scheduler="local:2",
                              progress=False)
    assert report.scheduler == "local:2" and report.computed == N_POINTS
    assert_same_store(store, reference)


def test_a_dying_worker_costs_only_its_chunk(tmp_path, reference, monkeypatch):
    pytest.importorskip("distributed")
    log, marker = tmp_path / "log", tmp_path / "died"
    monkeypatch.setenv(hooks.DIE, f"2:{marker}")
    monkeypatch.setenv(hooks.LOG, str(log))
    store = tmp_path / "die.zarr"
    import dask

    with dask.config.set({"distributed.worker.preload": ["sweep_hooks"]}):   # in every worker
        run_sweep(grid_spec(), store, chunk_size=CHUNK, scheduler="local:2", progress=False)
    assert marker.exists()            # the worker computing chunk 2 did die
    dead = int(marker.read_text())
    runs = [tuple(int(v) for v in line.split()) for line in log.read_text().splitlines()]
    counts = {i: sum(1 for c, _ in runs if c == i) for i in range(6)}
    assert counts[2] == 2 and all(counts[i] >= 1 for i in range(6))
    # nothing else was recomputed, except a result the dead worker held and had not yet handed
    # to the client (dask recomputes it; seen once in a loaded full test run): each such
    # chunk's first run was the dead worker's
    for i in range(6):
        pids = [pid for c, pid in runs if c == i]
        assert len(pids) == 1 or (i == 2 or (len(pids) == 2 and pids[0] == dead)), (i, pids, dead)
    assert_same_store(store, reference)


# -- memory ------------------------------------------------------------------------------------

MEMORY_SCRIPT = textwrap.dedent("""
    import json, os, sys, tracemalloc
    from pilotwave.sweep import make_spec, run_sweep_report

    def spec(n):
        return make_spec([f"A=0:1:{n}", f"B=1:2:{n}"], sigma=10, r=10, t_end=1.0, dt_out=0.05,
                         lyapunov=False)

    def status(key):
        with open("/proc/self/status") as f:
            return next(int(l.split()[1]) * 1024 for l in f if l.startswith(key + ":"))

    # Linux: peak RSS (VmHWM) can be reset through clear_refs; elsewhere tracemalloc (slower)
    use_rss = os.access("/proc/self/clear_refs", os.W_OK)
    d = sys.argv[1]
    for n in (4, 20):  # compile and warm every code path first
        run_sweep_report(spec(n), f"{d}/warm{n}.zarr", chunk_size=400, progress=False)
    if not use_rss:
        tracemalloc.start()
    growth = {}
    for n in (20, 200):
        if use_rss:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            base = status("VmRSS")
        else:
            tracemalloc.reset_peak()
            base = tracemalloc.get_traced_memory()[0]
        rep = run_sweep_report(spec(n), f"{d}/m{n}.zarr", chunk_size=400, progress=False)
        growth[n] = (status("VmHWM") if use_rss else tracemalloc.get_traced_memory()[1]) - base
        assert rep.computed == n * n and rep.chunks == (1 if n == 20 else 100)
        del rep
    print(json.dumps({"growth": growth, "method": "VmHWM" if use_rss else "tracemalloc"}))
""")


def test_memory_is_bounded_by_the_chunk_not_the_grid(tmp_path):
    """A 200 x 200 sweep (100 chunks of 400 points) grows the peak memory about as much as a
    20 x 20 one (1 chunk of 400). Holding the grid's results alone would take 13 MB."""
    p = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, str(tmp_path)], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    growth = {int(k): v for k, v in res["growth"].items()}
    grid_bytes = 200 * 200 * (len(STORED) - 1 + 16) * 8
    assert growth[200] < growth[20] + 4_000_000, res
    assert growth[200] < grid_bytes / 2, res


def test_store_names_are_unique_ignoring_case(tmp_path):
    """x_min/X_min, x_max/X_max and a basin sweep's x0/X0 would share a directory on macOS or
    Windows; on disk they differ in more than case, and open_store gives the real names back."""
    from pilotwave.plot import open_sweep

    store = tmp_path / "basin.zarr"
    spec = make_spec(["x0=0:1.2:3", "X0=-2:2:2"], sigma=10, r=10, A=1, B=5, ic="custom",
                     t_end=50.0)
    ref = run_sweep(spec, progress=False).load()
    run_sweep(spec, store=store, progress=False, chunk_size=2)
    on_disk = [p.name for p in store.iterdir()]
    assert len({n.lower() for n in on_disk}) == len(on_disk), sorted(on_disk)
    for opened in (open_store(store), open_sweep(store)):
        ds = opened.load()
        assert ds.behavior.dims == ("x0", "X0") and "pilotwave_name" not in ds.X0.attrs
        assert np.array_equal(ds.x0.values, [0.0, 0.6, 1.2]) and np.array_equal(ds.X0.values, [-2, 2])
        for name in ("x_min", "X_min", "x_max", "X_max", "mean_velocity", "displacement"):
            assert np.array_equal(ds[name].values, ref[name].values, equal_nan=True), name
    # the X minimum is the velocity's, not the position's
    assert not np.allclose(ds.X_min.values, ds.x_min.values)
    # resume finds the renamed arrays: the same command computes nothing
    rep = run_sweep_report(spec, store=store, progress=False, chunk_size=2)
    assert rep.computed == 0


def test_unwritable_store_or_output_directory_is_one_line_exit_2(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    for args in (["sweep", "--vary", "A=0.5:1:2", "--B", "1", "--sigma", "10", "--r", "10",
                  "--t-end", "10", "--store", str(blocker / "x.zarr")],
                 ["reproduce", "--out", str(blocker / "figs"), "--only", "fig2"]):
        rc, out, err = cli(args, capsys)
        assert rc == 2 and err.startswith("pilotwave: error:") and err.count("\n") == 1, err
        assert "Traceback" not in err and str(blocker) in err


def test_cli_sweep_early_exit_is_the_default(tmp_path, capsys):
    grid = ["sweep", "--vary", "A=0.9,1.0", "--B", "5", "--sigma", "8", "--r", "15", "--json"]
    rc, out, err = cli([*grid, "--store", tmp_path / "exit.zarr"], capsys)
    assert rc == 0, err
    ds = open_store(tmp_path / "exit.zarr")
    assert ds.attrs["early_exit"] == 1 and json.loads(ds.attrs["spec"])["config"]["early_exit"]
    # the back-and-forth walkers of Fig. 3(d) stop early, flagged, with the full run's class
    assert np.all(ds.t_final.values < 2000.0) and np.all(ds.flags.values & 128)
    assert np.all(ds.behavior.values == Behavior.back_and_forth)
    # --no-early-exit, and --lyapunov all (every exponent measured), integrate to t_end
    for extra, name in ((["--no-early-exit"], "full.zarr"), (["--lyapunov", "all"], "lyap.zarr")):
        rc, out, err = cli([*grid, *extra, "--store", tmp_path / name], capsys)
        assert rc == 0, err
        full = open_store(tmp_path / name)
        assert full.attrs["early_exit"] == 0 and np.all(full.t_final.values == 2000.0)
        assert np.array_equal(full.behavior.values, ds.behavior.values)
    rc, out, err = cli([*grid, "--early-exit", "--lyapunov", "all", "--store",
                        tmp_path / "x.zarr"], capsys)
    assert rc == 2 and "contradicts --lyapunov all" in err and err.count("\n") == 1
