"""The command-line contract (docs/cli.md) at its edges: bad paths and values are one-line
exit-2 errors, outputs are never replaced silently, --json is strict JSON, and switching the
Lyapunov exponent off never changes a class."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pilotwave.analysis import Flag, RunConfig, Thresholds, classify, evaluate_points
from pilotwave.cli import main
from pilotwave.errors import ParameterError
from pilotwave.model import Params
from pilotwave.paper.reproduce import Options

PARAMS = ["--sigma", "10", "--r", "10", "--A", "1", "--B", "5"]


def cli(args, capsys) -> tuple[int, str, str]:
    """Run ``pilotwave ARGS`` in this process; returns (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def refused(args, capsys, *words: str) -> str:
    """Assert ``args`` exits 2 with one stderr line containing ``words``; returns the line."""
    rc, out, err = cli(args, capsys)
    assert rc == 2, (rc, out, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)
    return err


def strict_loads(text: str) -> dict:
    """json.loads that refuses NaN/Infinity (what a non-Python client sees)."""
    def no_constant(c):
        raise ValueError(f"non-standard JSON constant {c}")
    return json.loads(text, parse_constant=no_constant)


def test_no_lyapunov_keeps_every_class_and_only_drops_unneeded_exponents() -> None:
    # periodic (3d, 4a), irregular (3f, 4b), stationary (below r_c) and a departing point
    pts = {"A": np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
           "B": np.array([5.0, 5.0, 5.0, 5.0, 5.0, 0.5]),
           "sigma": np.array([8.0, 10.0, 4.5, 10.0, 10.0, 10.0]),
           "r": np.array([15.0, 10.0, 19.5, 40.0, 3.0, 10.0])}
    on = evaluate_points(pts, RunConfig(t_end=400.0, lyapunov=True))
    off = evaluate_points(pts, RunConfig(t_end=400.0))      # the default: only where needed
    assert np.array_equal(on["behavior"], off["behavior"])
    assert np.array_equal(on["flags"], off["flags"] & ~np.int16(Flag.lyapunov_disagrees))
    rerun = np.isfinite(off["lyapunov"])
    assert rerun.any() and not rerun.all()        # some needed the exponent, some did not
    assert np.array_equal(off["lyapunov_computed"], rerun.astype(np.int8))   # and say so
    assert np.all(on["lyapunov_computed"] == 1)
    assert np.array_equal(on["lyapunov"][rerun], off["lyapunov"][rerun])
    # every point that got no exponent was decided without one: periodic or at rest
    assert np.all((off["maxima_per_period"][~rerun] > 0) | (off["behavior"][~rerun] == 0))
    for name in ("mean_velocity", "x_range", "steps_accepted", "n_maxima"):
        assert np.array_equal(on[name], off[name], equal_nan=True), name


def test_json_is_strict_with_null_for_missing_numbers(capsys) -> None:
    rc, out, _ = cli(["classify", "--sigma", "4.5", "--r", "19.5", "--A", "1", "--B", "5",
                      "--t-end", "200", "--json"], capsys)
    assert rc in (0, None)
    d = strict_loads(out)
    assert d["behavior"] == "irregular" and d["period"] is None
    assert d["wavelengths_per_period"] is None and d["lyapunov"] > 0.02
    assert d["lyapunov_computed"] is True       # an irregular class rests on the exponent
    periodic = ["classify", "--sigma", "8", "--r", "15", "--A", "1", "--B", "5", "--t-end", "200",
                "--json"]
    for extra, computed in (([], False), (["--lyapunov", "all"], True)):
        rc, out, _ = cli(periodic + extra, capsys)
        d = strict_loads(out)
        assert d["behavior"] == "back_and_forth" and d["lyapunov_computed"] is computed
        assert (d["lyapunov"] is not None) is computed
    refused(periodic + ["--lyapunov", "some"], capsys, "--lyapunov", "needed or all")


def test_simulate_out_never_replaces_silently(tmp_path, capsys) -> None:
    store = tmp_path / "s.zarr"
    rc, _, _ = cli(["sweep", "--vary", "A=0:1:2", "--B", "5", "--sigma", "10", "--r", "10",
                    "--t-end", "20", "--store", store, "--json"], capsys)
    assert rc in (0, None)
    before = sorted(p.name for p in store.iterdir())
    for extra in ([], ["--overwrite"]):
        refused(["simulate", *PARAMS, "--t-end", "20", "--out", store, *extra], capsys,
                "sweep store")
    assert sorted(p.name for p in store.iterdir()) == before
    plain = tmp_path / "d.zarr"
    plain.mkdir()
    (plain / "keep.txt").write_text("mine")
    refused(["simulate", *PARAMS, "--t-end", "20", "--out", plain, "--overwrite"], capsys,
            "not a Zarr store")
    assert (plain / "keep.txt").read_text() == "mine"

    nc = tmp_path / "t.nc"
    rc, _, _ = cli(["simulate", *PARAMS, "--t-end", "20", "--out", nc], capsys)
    assert rc in (0, None) and nc.stat().st_size > 0
    refused(["simulate", *PARAMS, "--t-end", "20", "--out", nc], capsys, "--overwrite")
    rc, _, _ = cli(["simulate", *PARAMS, "--t-end", "30", "--out", nc, "--overwrite"], capsys)
    assert rc in (0, None)
    import xarray as xr
    with xr.open_dataset(nc) as ds:
        assert float(ds.time[-1]) == pytest.approx(30.0)


@pytest.mark.parametrize("args, words", [
    (["simulate", *PARAMS, "--t-end", "20", "--plot", "a.txt"], ["plot", ".png"]),
    (["classify", *PARAMS, "--t-end", "20", "--plot", "noext"], ["plot", ".png"]),
    (["simulate", *PARAMS, "--t-end", "20", "--out", "a.h5"], ["out", ".nc"]),
    (["stability", *PARAMS, "--model", "multimode"], ["model", "full, lowmemory"]),
    (["classify", *PARAMS, "--t-end", "20", "--window", "0.999999"], ["window", "too short"]),
    (["animate", *PARAMS, "--t-end", "20", "--model", "lowmemory", "--out", "a.gif"], ["model"]),
    (["sweep", "--vary", "A=0:1:2", "--B", "5", "--sigma", "10", "--r", "10", "--store", "c.nc"],
     ["store", "*.zarr"]),
    (["sweep", "--vary", "A=1,1", "--B", "5", "--sigma", "10", "--r", "10", "--store", "d.zarr"],
     ["twice"]),
    (["sweep", "--vary", "A=1:1:3", "--B", "5", "--sigma", "10", "--r", "10", "--store", "d.zarr"],
     ["not all distinct"]),
])
def test_bad_input_is_one_line_exit_2(args, words, tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    refused(args, capsys, *words)
    assert not any(tmp_path.iterdir())      # nothing written


def test_plot_refuses_a_file_that_is_not_a_sweep(tmp_path, capsys) -> None:
    nc = tmp_path / "t.nc"
    rc, _, _ = cli(["simulate", *PARAMS, "--t-end", "20", "--out", nc], capsys)
    assert rc in (0, None)
    refused(["plot", nc, "--out", tmp_path / "p.png"], capsys, "not a sweep store")
    assert not (tmp_path / "p.png").exists()


def test_classify_takes_simulate_outputs_and_max_step(tmp_path, capsys) -> None:
    csv = tmp_path / "c.csv"
    png = tmp_path / "c.png"
    rc, out, _ = cli(["classify", *PARAMS, "--t-end", "40", "--max-step", "0.01", "--out", csv,
                      "--plot", png, "--json"], capsys)
    assert rc in (0, None)
    d = strict_loads(out)
    assert d["out"] == str(csv) and d["plot"] == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = csv.read_text().splitlines()
    assert len(rows) == 402 and rows[0].split(",")[0] == "time"    # header + t = 0..40 by 0.1
    # the step cap is honoured: 40 time units at h <= 0.01 take >= 4000 steps
    assert d["steps_accepted"] >= 4000


def test_numbers_only_for_parameters() -> None:
    for bad in (True, "10", b"10", np.bool_(True)):
        with pytest.raises(ParameterError, match="sigma"):
            Params(bad, 10.0, 1.0, 5.0)
    assert Params(np.float64(10), np.int64(10), 1, 5).r == 10.0


def features(**kw) -> dict:
    """A quasi-periodic (aperiodic, Lyapunov ~ 0) feature set over one window, B = 1."""
    base = dict(status=0, max_abs_X=3.0, max_abs_X_early=3.0, max_abs_X_late=3.0, X_min=2.0,
                X_max=3.0, mean_velocity=0.0, lyapunov=0.001, n_maxima=10,
                maxima_per_period=0, x_shift_per_period=np.nan, wavelength=2 * math.pi,
                x_window_start=0.0, x_final=0.0)
    return {k: np.array([v]) for k, v in (base | kw).items()}


def test_one_way_motion_is_runaway_even_on_a_short_window() -> None:
    wl = 2 * math.pi
    # 1.2 wavelengths in one direction at 90 % of the peak speed: a walker, not a trapped orbit
    beh, flags = classify(features(mean_velocity=2.7, x_final=1.2 * wl))
    assert beh[0] == 2 and flags[0] & Flag.quasi_periodic
    # the same excursion with no net drift over the window: back and forth
    beh, _ = classify(features(mean_velocity=0.05, x_final=1.2 * wl))
    assert beh[0] == 1
    # far travel decides as before, whatever the mean speed
    beh, _ = classify(features(mean_velocity=0.1, x_final=5 * wl))
    assert beh[0] == 2
    th = Thresholds(runaway_mean_speed=0.95)
    assert classify(features(mean_velocity=2.7, x_final=1.2 * wl), th)[0][0] == 1


def test_reproduce_resolution_names_a_capped_grid(tmp_path) -> None:
    assert Options(Path(tmp_path), grid=2).resolution == "grid2"
    assert Options(Path(tmp_path), quick=True).resolution == "quick"
    assert Options(Path(tmp_path)).resolution == "full"


def test_a_walker_in_a_nearly_flat_potential_is_runaway() -> None:
    # the shift per period is below the return tolerance of a wavelength 2 pi/B ~ 6e9: the
    # period test reports n = 0, the one-way motion decides
    out = evaluate_points({"sigma": 10.0, "r": 10.0, "A": 1e-8, "B": 1e-9},
                          RunConfig(ic="walker", t_end=200.0))
    assert out["behavior"][0] == 2 and out["mean_velocity"][0] == pytest.approx(3.0, rel=1e-6)


@pytest.mark.parametrize("points, name", [
    ({"B": 1e-15}, "B"),                                  # pi/B = 3e15: motion not resolved
    ({"B": 1e-320}, "B"),                                 # pi/B overflows
])
def test_positions_beyond_resolution_are_refused(points, name) -> None:
    with pytest.raises(ParameterError, match=name):
        evaluate_points({"sigma": 10.0, "r": 10.0, "A": 1.0} | points, RunConfig(t_end=20.0))


def test_custom_x0_beyond_resolution_is_refused() -> None:
    with pytest.raises(ParameterError, match="x0"):
        evaluate_points({"sigma": 10.0, "r": 10.0, "A": 0.0, "B": 1.0, "x0": 1e17, "X0": 3.0},
                        RunConfig(ic="custom", t_end=20.0))


def test_phase_beyond_the_sine_range_is_refused_and_reported() -> None:
    """B x0 >= 2^29 is refused up front (the kernels' sine is exact below 2^30, NaN beyond);
    a run that still gets there ends with status non-finite, never with a wrong number."""
    with pytest.raises(ParameterError, match="wavelength"):
        evaluate_points({"sigma": 10.0, "r": 10.0, "A": 1.0, "B": 2.0, "x0": 3e8, "X0": 0.0},
                        RunConfig(ic="custom", t_end=20.0))
    from pilotwave.simulation import trajectory
    from pilotwave.model import Params
    tr = trajectory(Params(A=1.0, B=1.0, sigma=10.0, r=10.0), "stationary", t_end=20.0,
                    y0=np.array([2.0**30, 0.0, 0.0, 0.0]))
    assert tr.feature("status") == 1     # non-finite


def test_booleans_and_strings_are_refused_in_arrays() -> None:
    from pilotwave.stability import critical_r
    from pilotwave.sweep import make_spec

    base = {"sigma": 8.0, "A": 1.0, "B": 5.0}
    for bad in (["15"], np.array([True]), [True, 2.0]):
        with pytest.raises(ParameterError, match="r"):
            evaluate_points(base | {"r": bad}, RunConfig(t_end=20.0))
    with pytest.raises(ParameterError, match="sigma"):
        critical_r(["10"], 1.0, 5.0)
    for bad in (["1", "2"], [True, 2.0]):
        with pytest.raises(ParameterError):
            make_spec({"B": bad}, sigma=10, r=10, A=1)
    with pytest.raises(ParameterError, match="1-D"):
        evaluate_points(base | {"r": np.ones((2, 2))}, RunConfig(t_end=20.0))


def test_make_spec_takes_a_model_object_and_stores_its_name() -> None:
    from pilotwave.model.lowmemory import LOWMEMORY
    from pilotwave.sweep import make_spec

    a = make_spec(["B=1:2:2"], model=LOWMEMORY, sigma=10, r=10, A=1, t_end=20)
    b = make_spec(["B=1:2:2"], model="lowmemory", sigma=10, r=10, A=1, t_end=20)
    assert a.to_json() == b.to_json() and '"model":"lowmemory"' in a.to_json()


def test_equal_multimode_arguments_give_one_model() -> None:
    from pilotwave.model.multimode import model_from_spec, multimode_model

    m = multimode_model("bessel-gauss", modes=64, decay=4 * math.pi)
    assert model_from_spec(m.name) is m
    assert multimode_model("bessel") is multimode_model(wave="bessel", modes=32)
    with pytest.raises(ParameterError, match="twice"):
        model_from_spec("multimode[wave=bessel,modes=4,modes=8]")
    with pytest.raises(ParameterError, match="modes"):
        multimode_model("bessel", modes=True)


def test_configuration_objects_are_checked() -> None:
    from pilotwave.analysis import classify_point
    from pilotwave.sweep import make_spec

    with pytest.raises(ParameterError, match="chaos_lyapunov"):
        Thresholds(chaos_lyapunov=float("nan"))
    with pytest.raises(ParameterError, match="stationary_velocity"):
        Thresholds(stationary_velocity=-1.0)
    with pytest.raises(ParameterError, match="settings"):
        RunConfig(settings="paper")
    with pytest.raises(ParameterError, match="thresholds"):
        make_spec(["A=0:1:2"], B=5, sigma=10, r=10, thresholds="x")
    with pytest.raises(ParameterError, match="params"):
        classify_point({"sigma": 10, "r": 10, "A": 1, "B": 5})
    with pytest.raises(ParameterError, match="distinct"):
        make_spec(["B=1:1.0000000000000002:3"], sigma=10, r=10, A=1)


def test_plot_draws_several_stores_side_by_side_and_refuses_mismatched_axes(tmp_path, capsys):
    grid = ["--vary", "A=0.5:1.5:2", "--vary", "B=1:5:3", "--sigma", "10", "--r", "10",
            "--t-end", "20", "--no-lyapunov", "--json"]
    full, mm, other = tmp_path / "full.zarr", tmp_path / "mm.zarr", tmp_path / "sr.zarr"
    assert cli(["sweep", *grid, "--store", full], capsys)[0] == 0
    assert cli(["sweep", *grid, "--model", "multimode", "--wave", "sin", "--store", mm],
               capsys)[0] == 0
    png = tmp_path / "both.png"
    rc, out, err = cli(["plot", full, mm, "--kind", "behaviour", "--kind", "velocity",
                        "--out", png], capsys)
    assert rc == 0 and out.strip() == str(png) and png.stat().st_size > 0, err
    assert cli(["sweep", "--vary", "sigma=7:9:2", "--vary", "r=12:14:2", "--A", "1", "--B", "5",
                "--t-end", "20", "--no-lyapunov", "--json", "--store", other], capsys)[0] == 0
    refused(["plot", full, other, "--out", png], capsys, "same two swept parameters")
    refused(["plot", full, mm, "--kind", "bifurcation", "--out", png], capsys, "behavior or velocity")
    refused(["plot", full, mm, "--out", png, "--overlay", full], capsys, "one store")
