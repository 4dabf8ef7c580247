"""Classification against the behaviours the paper names (Sec. IV, Figs. 3, 4, 6, 8)."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from pilotwave.analysis import Behavior, Flag, RunConfig, Thresholds, classify, classify_point, evaluate_points
from pilotwave.analysis.lyapunov import lyapunov_two_trajectory
from pilotwave.errors import ParameterError
from pilotwave.model import Params
from pilotwave.solvers import resolve_settings

# (A, B, sigma, r) -> behaviour, from the captions of Figs. 3 and 4 (IC stationary, t = 2000)
PAPER_POINTS = [
    ((1, 5, 8, 15), "back_and_forth"),      # Fig. 3(d)
    ((1, 5, 20, 15), "runaway"),            # Fig. 3(e)
    ((1, 5, 4.5, 19.5), "irregular"),       # Fig. 3(f)
    ((1, 5, 10, 10), "back_and_forth"),     # Fig. 4(a), multi-loop orbit
    ((1, 5, 10, 40), "irregular"),          # Fig. 4(b), Lorenz-like attractor
    ((1.05, 9, 10, 10), "irregular"),       # Fig. 4(c), stays in a well, then jumps
    ((0.6, 1.55, 10, 10), "irregular"),     # Fig. 4(d), hops between pairs of wells
]
CHAOTIC = [p for p, b in PAPER_POINTS if b == "irregular"]


def params(point) -> Params:
    A, B, sigma, r = point
    return Params(sigma, r, A, B)


def cfg(preset: str = "default", **kw) -> RunConfig:
    kw.setdefault("lyapunov", True)     # these tests check exponents: compute them everywhere
    return RunConfig(settings=resolve_settings(preset), **kw)


@pytest.mark.parametrize("point,expected", PAPER_POINTS, ids=[str(p) for p, _ in PAPER_POINTS])
def test_paper_behaviours_default_preset(point, expected):
    res = classify_point(params(point), "stationary", cfg())
    assert res["behavior"] == expected
    if expected == "irregular":
        assert res["lyapunov"] > 0.04, res["lyapunov"]
    else:
        assert abs(res["lyapunov"]) < 0.01
        assert res["maxima_per_period"] > 0


def test_multiloop_orbit_of_fig4a():
    """Fig. 4(a): back-and-forth with complex oscillations: several maxima per period."""
    res = classify_point(params((1, 5, 10, 10)), "stationary", cfg())
    assert res["maxima_per_period"] >= 3
    assert res["wavelengths_per_period"] == 0
    # amplitude of the order of the self-generated wavelength 2 pi (paper Sec. IV)
    assert 2.0 < res["x_range"] < 4 * 2 * np.pi
    assert res["x_range"] == pytest.approx(res["x_max"] - res["x_min"], rel=1e-15)


def test_runaway_drifts_an_integer_number_of_wavelengths():
    # t_end 4000: at 2000 the window still holds ~0.1 % of transient in the time mean
    res = classify_point(params((1, 5, 20, 15)), "stationary", cfg(t_end=4000.0))
    assert res["wavelengths_per_period"] != 0
    wl = 2 * np.pi / 5
    assert res["drift_velocity"] == pytest.approx(res["wavelengths_per_period"] * wl / res["period"])
    # the time mean over the window agrees with the periodic drift
    assert res["mean_velocity"] == pytest.approx(res["drift_velocity"], rel=1e-4)


@pytest.mark.parametrize("preset", ["paper", "reference"])
def test_paper_behaviours_other_presets(preset):
    got = {p: classify_point(params(p), "stationary", cfg(preset))["behavior"] for p, _ in PAPER_POINTS}
    assert got == {p: b for p, b in PAPER_POINTS}


def test_multistability_stationary_and_walker_coexist():
    """(sigma, r) = (10, 10), AB > 9.9 so the trough is linearly stable (r < r_c, eq. 5):
    the stationary IC stays put while the free-walker IC keeps running (Fig. 6b)."""
    from pilotwave.stability import critical_r

    for A, B in [(2.0, 6.0), (2.0, 5.0), (1.5, 7.0)]:
        assert critical_r(10.0, A, B) > 10.0
        p = Params(10.0, 10.0, A, B)
        assert classify_point(p, "stationary", cfg())["behavior"] == "stationary"
        walk = classify_point(p, "walker", cfg())
        assert walk["behavior"] == "runaway"
        assert abs(walk["mean_velocity"]) == pytest.approx(3.0, rel=0.05)  # sqrt(r - 1)


def test_lowmemory_is_never_irregular():
    """A 2-D autonomous flow cannot be chaotic (Poincare-Bendixson, paper Sec. IV.A)."""
    A, B = np.meshgrid(np.linspace(0.05, 2.0, 20), np.linspace(0.1, 10.0, 20), indexing="ij")
    out = evaluate_points({"A": A.ravel(), "B": B.ravel(), "sigma": 5.0, "r": 5.0},
                          cfg(model="lowmemory"))
    beh = out["behavior"]
    assert not np.any(beh == Behavior.irregular), np.unique(beh, return_counts=True)
    assert not np.any(beh == Behavior.diverged)
    # r = 5 > e: the trough is unstable, only the two unsteady classes of Fig. 8 appear
    assert set(np.unique(beh)) <= {Behavior.back_and_forth, Behavior.runaway}
    assert np.all(np.abs(out["lyapunov"]) < 0.02)


def test_lowmemory_stable_below_r_equals_e():
    res = classify_point(Params(5.0, 2.5, 1.0, 2.0), "stationary", cfg(model="lowmemory"))
    assert res["behavior"] == "stationary"


def _mixed_points():
    rng = np.random.default_rng(7)
    n = 24
    return {"A": rng.uniform(0.3, 2.0, n), "B": rng.uniform(0.5, 8.0, n),
            "sigma": rng.uniform(3, 25, n), "r": rng.uniform(5, 30, n)}


def test_determinism_threads_and_order():
    pts = _mixed_points()
    config = cfg(t_end=600.0)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = evaluate_points(pts, config)
        numba.set_num_threads(max(2, threads))
        two = evaluate_points(pts, config)
    finally:
        numba.set_num_threads(threads)
    perm = np.random.default_rng(1).permutation(len(pts["A"]))
    shuffled = evaluate_points({k: v[perm] for k, v in pts.items()}, config)
    for name in ("behavior", "lyapunov", "mean_velocity", "sample_mean_velocity", "period",
                 "maxima_X", "final_state", "steps_accepted"):
        np.testing.assert_array_equal(one[name], two[name], err_msg=name)
        np.testing.assert_array_equal(one[name][perm], shuffled[name], err_msg=name)


@pytest.mark.parametrize("point", [(1, 5, 8, 15), (1, 5, 20, 15), (1, 5, 10, 10)])
def test_periodic_lyapunov_near_zero(point):
    res = classify_point(params(point), "stationary", cfg("reference"))
    assert abs(res["lyapunov"]) < 0.01


@pytest.mark.parametrize("point", CHAOTIC, ids=[str(p) for p in CHAOTIC])
def test_variational_lyapunov_matches_two_trajectory(point):
    """Variational (kernel) and two-trajectory estimates within 10 %; a long window (5000)
    keeps the sampling noise of the chaotic average below a few per cent."""
    from pilotwave.simulation import trajectory

    p = params(point)
    t_end, window = 6000.0, 1.0 / 6.0
    var = trajectory(p, "stationary", t_end=t_end, window=window, dt_out=None,
                     preset="reference", lyapunov=True).feature("lyapunov")
    two = lyapunov_two_trajectory(p, t_end=t_end, window=window)
    assert var > 0.04
    assert two == pytest.approx(var, rel=0.10)


def _features(**kw):
    base = dict(status=0, max_abs_X=1.0, max_abs_X_early=1.0, max_abs_X_late=1.0, X_min=-1.0,
                X_max=1.0, mean_velocity=0.0, lyapunov=0.0, n_maxima=100,
                maxima_per_period=1, x_shift_per_period=0.0, wavelength=1.0,
                x_window_start=0.0, x_final=0.0)
    base.update(kw)
    return {k: np.array([v]) for k, v in base.items()}


def test_classifier_rules():
    """The pure classifier on hand-made features: every rule and flag."""
    c = lambda **kw: tuple(int(v[0]) for v in classify(_features(**kw)))  # noqa: E731
    assert c() == (Behavior.back_and_forth, 0)
    assert c(x_shift_per_period=2.0)[0] == Behavior.runaway
    assert c(max_abs_X=5e-4, max_abs_X_early=5e-4, max_abs_X_late=1e-5) == (Behavior.stationary, 0)
    assert c(status=1) == (Behavior.failed, Flag.non_finite)   # issue 14: failed, not diverged
    assert c(status=3) == (Behavior.failed, Flag.step_budget)
    irr = c(maxima_per_period=0, lyapunov=0.3)
    assert irr == (Behavior.irregular, 0)
    quasi = c(maxima_per_period=0, lyapunov=0.001)
    assert quasi == (Behavior.back_and_forth, Flag.quasi_periodic)
    quasi_run = c(maxima_per_period=0, lyapunov=0.001, x_final=50.0)
    assert quasi_run == (Behavior.runaway, Flag.quasi_periodic)
    unconf = c(maxima_per_period=0, lyapunov=np.nan)
    assert unconf == (Behavior.irregular, Flag.unconfirmed)
    steady = c(maxima_per_period=0, n_maxima=0, X_min=2.999999, X_max=3.0, max_abs_X=3.0,
               mean_velocity=3.0, wavelength=np.inf)
    assert steady == (Behavior.runaway, Flag.steady)
    dep = c(max_abs_X_early=1e-6)
    assert dep[1] & Flag.departing
    dec = c(maxima_per_period=0, lyapunov=0.0, max_abs_X_late=0.1)
    assert dec[1] & Flag.decaying
    assert c(lyapunov=0.5)[1] & Flag.lyapunov_disagrees
    # thresholds are parameters: re-classification without integrating
    assert int(classify(_features(max_abs_X=0.5), Thresholds(stationary_velocity=1.0))[0][0]) == Behavior.stationary


# -- early exit (RunConfig.early_exit) ------------------------------------------------------

EXIT_POINTS = {
    # (A, B, sigma, r): settled periodic orbits, which stop early
    "back_and_forth": (1.0, 5.0, 8.0, 15.0),
    "multi_loop": (1.0, 5.0, 10.0, 10.0),
    # never settled at the exit tolerance: chaotic, and a trajectory that rests at round-off
    # amplitude on a weakly unstable trough (r just above r_c) before turning chaotic
    "irregular": (1.0, 5.0, 4.5, 19.5),
    "slow_departure": (float(np.linspace(0.01, 4.0, 32)[30]), float(np.linspace(0.05, 10.0, 32)[18]),
                       5.0, 20.0),
}


def exit_pair():
    pts = {k: np.array([p[i] for p in EXIT_POINTS.values()])
           for i, k in enumerate(("A", "B", "sigma", "r"))}
    return (evaluate_points(pts, cfg()), evaluate_points(pts, cfg(early_exit=True)),
            list(EXIT_POINTS))


def test_early_exit_keeps_the_classification_of_periodic_orbits():
    full, fast, names = exit_pair()
    for j, name in enumerate(names):
        for k in ("behavior", "maxima_per_period", "wavelengths_per_period"):
            assert np.array_equal(full[k][j], fast[k][j], equal_nan=True), (name, k)
        if name in ("back_and_forth", "multi_loop"):
            assert fast["t_final"][j] < 0.3 * 2000.0 and fast["flags"][j] & Flag.early_exit
            assert fast["steps_accepted"][j] < 0.3 * full["steps_accepted"][j]
            assert fast["period"][j] == pytest.approx(full["period"][j], rel=1e-5)
            for k in ("X_min", "X_max", "max_abs_X"):
                assert fast[k][j] == pytest.approx(full[k][j], rel=1e-5), (name, k)
            assert fast["x_range"][j] == pytest.approx(full["x_range"][j], rel=1e-3)
            assert abs(fast["mean_velocity"][j] - full["mean_velocity"][j]) < 1e-3
            assert abs(fast["sample_mean_velocity_run"][j]
                       - full["sample_mean_velocity_run"][j]) < 1e-2
            assert abs(fast["n_maxima"][j] - full["n_maxima"][j]) <= 1
            assert np.isnan(fast["lyapunov"][j])   # not measured: the run stopped before the window
        else:
            # not settled: the detection only reads, so the run is bit for bit the full one
            assert fast["t_final"][j] == 2000.0 and not fast["flags"][j] & Flag.early_exit
            for k in full:
                assert np.array_equal(full[k][j], fast[k][j], equal_nan=True), (name, k)


def test_early_exit_is_deterministic_across_threads(numba_threads):
    pts = {"A": np.linspace(0.5, 2.0, 6), "B": np.linspace(2.0, 6.0, 6), "sigma": 10.0,
           "r": 10.0}
    runs = []
    for k in (1, 2):
        with numba_threads(k):
            runs.append(evaluate_points(pts, cfg(early_exit=True, lyapunov=False)))
    for name in runs[0]:
        assert np.array_equal(runs[0][name], runs[1][name], equal_nan=True), name


def test_early_exit_is_part_of_a_sweeps_specification(tmp_path):
    from pilotwave.sweep import SpecMismatchError, make_spec, run_sweep

    fixed = dict(sigma=10.0, r=10.0, B=5.0, t_end=100.0)
    run_sweep(make_spec(["A=0.5:1:2"], **fixed), store=tmp_path / "s.zarr", progress=False)
    with pytest.raises(SpecMismatchError, match="early_exit"):
        run_sweep(make_spec(["A=0.5:1:2"], early_exit=True, **fixed), store=tmp_path / "s.zarr",
                  progress=False)
    with pytest.raises(ParameterError, match="early_exit"):
        make_spec(["A=0.5:1:2"], early_exit="yes", **fixed)


def test_reclassify_a_store_gives_back_its_classes_and_follows_new_thresholds(tmp_path) -> None:
    from pilotwave.analysis import Thresholds, reclassify
    from pilotwave.sweep import make_spec, open_store, run_sweep

    spec = make_spec(["A=0.2:2:5", "B=0.5:6:5"], sigma=10, r=10, ic="walker", t_end=300.0)
    run_sweep(spec, tmp_path / "s.zarr", progress=False)
    ds = open_store(tmp_path / "s.zarr")
    beh, flags = reclassify(ds)
    assert np.array_equal(beh, ds.behavior.values) and np.array_equal(flags, ds.flags.values)
    assert len(np.unique(beh)) >= 3          # a map with several classes, not a trivial one
    # a huge chaos threshold turns every irregular cell into a (quasi-periodic) walker
    beh2, _ = reclassify(ds, Thresholds(chaos_lyapunov=1e9))
    irregular = ds.behavior.values == 3
    assert irregular.any() and not (beh2 == 3).any()
    assert np.array_equal(beh2[~irregular], beh[~irregular])


def _same_outputs(a, b):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]), err_msg=k)


@pytest.mark.parametrize("model,early_exit", [("full", True), ("full", False), ("lowmemory", True)])
def test_lyapunov_passes_give_bitwise_the_same_results(model, early_exit):
    """How the exponent is computed where it is needed (``lyapunov_pass``: a separate re-run of
    the undecided points, one joint run with the variational equations, or "auto" with its
    probe) changes only the speed. A 24 x 24 (A, B) grid at sigma = 8, r = 15 holds irregular,
    periodic and resting points (checked; the low-memory model at r = 3 two periodic classes),
    and has more than PROBE_MIN points, so "auto" probes."""
    from pilotwave.analysis.evaluate import PROBE_MIN, lyapunov_pass_for

    n = 24
    A, B = np.meshgrid(np.linspace(0.05, 2.0, n), np.linspace(0.3, 9.0, n), indexing="ij")
    pts = {"A": A.ravel(), "B": B.ravel(), "sigma": 8.0, "r": 15.0 if model == "full" else 3.0}
    cfg = RunConfig(model=model, t_end=400.0, early_exit=early_exit)
    assert n * n >= PROBE_MIN
    runs = {p: evaluate_points(pts, cfg, lyapunov_pass=p) for p in ("separate", "joint", "auto")}
    classes = set(runs["separate"]["behavior"].tolist())
    computed = runs["separate"]["lyapunov_computed"] != 0
    assert len(classes) >= 2
    if model == "full":
        assert {int(Behavior.stationary), int(Behavior.back_and_forth),
                int(Behavior.irregular)} <= classes and 0 < computed.sum() < n * n
        assert np.isfinite(runs["separate"]["lyapunov"][computed]).all()
    assert np.isnan(runs["separate"]["lyapunov"][~computed]).all()
    _same_outputs(runs["separate"], runs["joint"])
    _same_outputs(runs["separate"], runs["auto"])
    # and the choice itself: "joint" where the undecided points take most of the steps
    steps = runs["separate"]["steps_accepted"] + runs["separate"]["steps_rejected"]
    share = steps[computed].sum() / steps.sum()
    assert lyapunov_pass_for(runs["separate"]) == ("joint" if share > 1 / 3 else "separate")
    with pytest.raises(ValueError, match="lyapunov_pass"):
        evaluate_points(pts, cfg, lyapunov_pass="both")
