"""Periodic orbits, Floquet multipliers and continuation (pilotwave.orbits) against independent
facts: scipy's DOP853 at rtol 1e-12 (right-hand sides written from the paper's equations in
tests/orbitcheck.py, not the package's), the closed forms of eqs. 5-6 and App. A, and
brute-force transects."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from pilotwave.model import FULL, LOWMEMORY, Params
from pilotwave.orbits import OrbitGuess, find_periodic, flow, seed_from_trajectory

from orbitcheck import maxima_per_period, period_from_returns, reference_flow, section_returns


# -- item 1: the flow, its derivative and the orbits -----------------------------------------

@pytest.mark.parametrize("model,prm,y0,T", [
    (FULL, (8.0, 15.0, 1.0, 5.0), [0.3, 1.0, 1.0, 1.0], 3.378),
    (LOWMEMORY, (5.0, 5.0, 1.0, 5.0), [0.3, 1.0], 2.0),
])
def test_flow_and_monodromy_match_scipy_dop853(model, prm, y0, T):
    p = np.array(prm)
    res = flow(model, p, np.array(y0), T)
    y_ref, M_ref = reference_flow(model.name, prm, np.array(y0, float), T)
    assert res.ok
    assert np.max(np.abs(res.y - y_ref)) < 1e-9
    assert np.max(np.abs(res.jacobian - M_ref)) < 1e-8 * max(1.0, np.max(np.abs(M_ref)))


def test_back_and_forth_orbit_8_15_period_matches_long_simulation():
    prm = Params(8.0, 15.0, 1.0, 5.0)
    guess = seed_from_trajectory(prm, "stationary")   # the trajectory of Fig. 3(d)
    orbit = find_periodic(prm, guess)
    assert orbit.converged and orbit.residual < 1e-9
    assert orbit.n_shift == 0 and orbit.mean_velocity == 0.0
    assert abs(orbit.period - 3.378) < 5e-4                      # the paper's value
    fl = orbit.floquet
    assert fl.trivial_ok and abs(fl.trivial - 1) < 1e-8           # trivial multiplier is 1
    assert orbit.stable and np.all(np.abs(fl.nontrivial) < 1)
    # an independent long simulation from the trajectory's point
    t, Y = section_returns("full", (8, 15, 1, 5), guess.y0, 60 * orbit.period)
    T_sim, n_sim = period_from_returns(t, Y, 5.0, maxima_per_period(orbit))
    assert n_sim == 0
    assert abs(T_sim - orbit.period) < 1e-8


def test_stable_orbit_attracts_at_the_rate_of_its_leading_multiplier():
    """Successive section returns of a perturbed start shrink by |mu_leading| per period."""
    prm = Params(8.0, 15.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    mu = abs(orbit.floquet.leading)
    rng = np.random.default_rng(1)
    y = orbit.y0 + 1e-3 * rng.standard_normal(4)
    t, Y = section_returns("full", (8, 15, 1, 5), y, 40 * orbit.period)
    p = maxima_per_period(orbit)
    Ys = Y[::p]
    d = np.linalg.norm(np.diff(Ys, axis=0), axis=1)
    ok = d > 1e-9                                   # before round-off
    k = np.flatnonzero(ok)
    k = k[(k >= 3)]                                 # after the fastest modes died out
    rate = (d[k[-1]] / d[k[0]]) ** (1.0 / (k[-1] - k[0]))
    assert k[-1] - k[0] >= 15
    assert abs(rate - mu) < 0.02 * mu


def test_lowmemory_runaway_orbit_matches_simulation():
    prm = Params(5.0, 5.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary", model="lowmemory")
    assert orbit.converged and orbit.n_shift != 0
    assert orbit.floquet.trivial_ok
    # the nontrivial multiplier of a planar orbit is exp(integral of the divergence)
    div = 5.0 * (5.0 / math.e * np.cos(orbit.samples[:, 1]) - 1.0)
    expected = math.exp(np.trapezoid(div, orbit.time))
    assert abs(orbit.floquet.nontrivial[0].real - expected) < 1e-5 * expected
    t, Y = section_returns("lowmemory", (5, 5, 1, 5), orbit.y0 + 1e-4, 30 * orbit.period)
    T_sim, n_sim = period_from_returns(t, Y, 5.0, 1)
    assert n_sim == orbit.n_shift
    assert abs(T_sim - orbit.period) < 1e-8
    assert abs(orbit.mean_velocity - 2 * math.pi * n_sim / (5.0 * T_sim)) < 1e-8


def test_guess_that_does_not_converge_gives_status_and_residual():
    prm = Params(10.0, 10.0, 1.0, 5.0)
    orbit = find_periodic(prm, OrbitGuess(np.array([0.1, 3.0, -2.0, 7.0]), 1.0))
    assert not orbit.converged
    assert orbit.status in ("diverged", "max-iterations", "collapsed onto an equilibrium") \
        or orbit.status.startswith("integration")
    assert math.isfinite(orbit.residual)
    assert not orbit.stable


@pytest.mark.slow
@pytest.mark.parametrize("prm,T_paper,runaway", [
    ((10.0, 10.0, 1.0, 5.0), 23.26, False),     # Fig. 4(a)
    ((20.0, 15.0, 1.0, 5.0), None, True),       # Fig. 3(e), runaway
])
def test_paper_orbits_periods_match_long_simulations(prm, T_paper, runaway):
    s, r, A, B = prm
    params = Params(s, r, A, B)
    guess = seed_from_trajectory(params, "stationary")
    orbit = find_periodic(params, guess)
    assert orbit.converged and orbit.floquet.trivial_ok and orbit.stable
    if T_paper is not None:
        assert abs(orbit.period - T_paper) < 5e-3
    assert (orbit.n_shift != 0) == runaway
    t, Y = section_returns("full", prm, guess.y0, 100 * orbit.period)
    T_sim, n_sim = period_from_returns(t, Y, B, maxima_per_period(orbit))
    assert n_sim == orbit.n_shift
    assert abs(T_sim - orbit.period) < 1e-8
    assert abs(orbit.mean_velocity - 2 * math.pi * n_sim / (B * T_sim)) < 1e-8


# -- item 2/4: Hopf point, first Lyapunov coefficient, continuation -------------------------

from pilotwave.cli import main  # noqa: E402
from pilotwave.orbits.continuation import BranchSink, Continuation, Settings  # noqa: E402
from pilotwave.orbits.hopf import hopf_orbit_guess, hopf_point, predicted_amplitude_X  # noqa: E402
from pilotwave.orbits.shooting import OrbitProblem, param_index  # noqa: E402
from pilotwave.orbits.store import BranchStore, open_branches  # noqa: E402


@pytest.mark.parametrize("model,sigma", [(FULL, 10.0), (FULL, 3.0), (LOWMEMORY, 5.0)])
def test_hopf_frequency_is_eq6_and_branch_period_tends_to_2pi_over_omega(model, sigma):
    A, B = 1.0, 5.0
    hp = hopf_point(Params(sigma, 10.0, A, B), "r", model)
    if model is FULL:
        assert hp.params.r == pytest.approx(1 + A * B * sigma / (sigma + 1), rel=1e-14)   # eq. 5
        omega = math.sqrt(A * B * sigma / (sigma + 1))                                    # eq. 6
    else:
        assert hp.params.r == pytest.approx(math.e, rel=1e-14)
        omega = math.sqrt(A * B * sigma)                                                  # eq. A1
    assert abs(hp.omega - omega) < 1e-10 * omega
    gaps, rel = [], []
    for amp in (0.04, 0.02, 0.01):
        prm, guess, delta = hopf_orbit_guess(hp, model, amp)
        orbit = find_periodic(prm, guess, model=model)
        assert orbit.converged and orbit.floquet.trivial_ok
        gaps.append(abs(orbit.period - 2 * math.pi / omega))
        # the amplitude from shooting against the normal form with l1: an independent check of l1
        rel.append(abs(orbit.max_X / predicted_amplitude_X(hp, prm.r) - 1))
        # side of the bifurcation: a subcritical (l1 > 0) orbit is unstable, supercritical stable
        assert orbit.stable == (hp.l1 < 0)
    assert gaps[2] < gaps[1] < gaps[0] and gaps[2] < 2e-3 * 2 * math.pi / omega
    assert gaps[1] / gaps[2] == pytest.approx(4.0, rel=0.1)     # T - 2 pi/omega ~ amplitude^2
    assert max(rel) < 5e-3 and rel[2] < rel[0]


def continuation_8_15(bounds, direction, sink=BranchSink(), max_points=60):
    prm = Params(8.0, 15.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    prob = OrbitProblem(FULL, orbit.n_shift, orbit.segments)
    cont = Continuation(prob, FULL.pack(prm), param_index("r"), bounds,
                        Settings(max_points=max_points))
    return cont.run(orbit.u, direction, sink)


@functools.lru_cache(maxsize=1)
def fold_run():
    return continuation_8_15((10.0, 16.0), -1.0, max_points=25)


def test_continuation_locates_a_fold_where_a_multiplier_is_one():
    points, specials, reason = fold_run()
    folds = [sp for sp in specials if sp.kind == "fold"]
    assert len(folds) == 1, (specials, reason)
    fold = folds[0]
    assert 10.5 < fold.value < 10.9
    # independent of the tangent test: at the fold a nontrivial multiplier is +1
    assert np.min(np.abs(fold.multipliers[1:] - 1.0)) < 2e-3
    # the branch turns: r decreases to the fold, then increases
    r = np.array([p.w[-1] for p in points])
    assert r.min() == pytest.approx(fold.value, abs=0.02)
    assert np.all(r >= fold.value - 1e-6)
    # every point is an orbit: residual small, trivial multiplier 1
    assert all(p.residual < 1e-8 and p.floquet.trivial_ok for p in points)


@pytest.mark.slow
def test_fold_followed_in_sigma_is_a_fold_there_and_overlays_a_map(tmp_path):
    from matplotlib.figure import Figure

    from pilotwave.orbits.twoparam import BACK_STEPS, special_curve
    from pilotwave.plot.overlay import overlay_branches

    points, specials, _ = fold_run()
    fold = next(sp for sp in specials if sp.kind == "fold")
    store = BranchStore(tmp_path / "c.zarr", {"model": "full", "vary": "r", "range": [10, 16]}, 4)
    writer = store.new_branch("fold-curve", "test", vary="r", vary2="sigma")
    before = points[fold.index - BACK_STEPS]
    curve, reason = special_curve(FULL, Params(8.0, 15.0, 1.0, 5.0), "fold", "r", "sigma",
                                  [8.1], [(before.w[:-1], float(before.w[-1]))], -1.0, 0, 1,
                                  (5.0, 20.0), writer)
    assert reason == "all values done" and len(curve) == 1
    r_new, s_new = curve[0]
    assert s_new == 8.1 and abs(r_new - fold.value) < 1.0 and r_new != fold.value
    _, branches, _ = open_branches(tmp_path / "c.zarr")
    mu = branches[0].multipliers[0]
    assert np.min(np.abs(mu[1:] - 1.0)) < 2e-3               # a fold at the new sigma too
    ax = Figure().subplots()
    (line,) = overlay_branches(ax, tmp_path / "c.zarr", "sigma", "r")
    assert np.allclose(line.get_xdata(), [8.1]) and np.allclose(line.get_ydata(), [r_new])
    assert overlay_branches(ax, tmp_path / "c.zarr", "A", "B") == []


def test_branch_that_leaves_its_range_stops_with_the_reason(tmp_path):
    points, _, reason = continuation_8_15((14.5, 15.5), 1.0)
    assert reason.startswith("left the range")
    assert points[-1].w[-1] > 15.5 and all(14.5 <= p.w[-1] <= 15.5 for p in points[:-1])


def test_interrupted_branch_keeps_its_points_in_the_store(tmp_path):
    store = BranchStore(tmp_path / "b.zarr", {"model": "full", "vary": "r", "range": [10, 20]}, 4)
    writer = store.new_branch("periodic", "test")
    seen = []

    def on_point(orbit, cp):
        writer.append(orbit.multipliers, param=orbit.params.r, period=orbit.period,
                      max_X=orbit.max_X, stable=float(orbit.stable))
        seen.append(cp)
        if len(seen) == 4:
            raise KeyboardInterrupt
    points, _, reason = continuation_8_15((10.0, 20.0), 1.0, BranchSink(on_point))
    writer.finish(reason)
    assert reason == "interrupted"
    attrs, branches, special = open_branches(tmp_path / "b.zarr")   # a fresh reader
    assert branches[0].status == "interrupted"
    assert len(branches[0].data["param"]) == 4
    assert np.allclose(branches[0].data["param"], [p.w[-1] for p in seen])


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


@pytest.mark.parametrize("args,word", [
    (["--vary", "r=5"], "vary"),
    (["--vary", "q=5:40"], "vary"),
    (["--vary", "r=20:40"], "range"),
    (["--vary", "r=5:40", "--from-ic", "moving"], "from-ic"),
])
def test_continue_cli_refuses_bad_input_in_one_line(args, word, capsys, tmp_path):
    rc, out, err = cli(["continue", "--sigma", "10", "--r", "10", "--A", "1", "--B", "5",
                        "--out", tmp_path / "b.zarr", *args], capsys)
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err and word in err


def test_continue_cli_writes_branches_and_reports_an_aperiodic_seed(capsys, tmp_path):
    """An irregular trajectory (Fig. 4b) gives no orbit: said, not raised; the equilibrium and
    the Hopf branch are still written."""
    out = tmp_path / "b.zarr"
    rc, so, err = cli(["continue", "--sigma", "10", "--r", "40", "--A", "1", "--B", "5",
                       "--vary", "r=5:40", "--out", out, "--max-points", "5"], capsys)
    assert rc == 0, err
    assert "no orbit from the trajectory" in err
    attrs, branches, special = open_branches(out)
    assert branches[0].kind == "equilibrium" and branches[1].kind == "periodic"
    r_c = 1 + 5 * 10 / 11
    hopf = special["param"][special["name"] == "hopf"]
    assert hopf.size == 1 and hopf[0] == pytest.approx(r_c, rel=1e-14)
    stable = branches[0].data["stable"] > 0
    r = branches[0].data["param"]
    assert np.all(stable[r < r_c - 1e-9]) and not np.any(stable[r > r_c + 1e-9])
    assert all(b.status != "running" for b in branches)


@pytest.mark.slow
def test_runaway_class_of_a_brute_force_transect_ends_below_the_fold():
    """The runaway orbit (n = 3) that the trough's trajectory reaches at (A, B, sigma, r) =
    (1, 5, 8, 11) ends in a fold of cycles near r = 13.66. On a transect of the paper's brute
    force (simulations from the trough, t_end = 2000, the maps' classifier) no n = 3 runaway is
    found beyond the fold, and the runaway class ends below it. (It ends at r ~ 13.25, 0.4 below
    the fold: between the two the runaway orbit coexists with the back-and-forth orbit, and the
    trough's trajectory falls onto the latter; docs/continuation.md.)"""
    from pilotwave.analysis import Behavior, RunConfig, evaluate_points

    prm = Params(8.0, 11.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    assert orbit.converged and abs(orbit.n_shift) == 3
    cont = Continuation(OrbitProblem(FULL, orbit.n_shift, orbit.segments), FULL.pack(prm),
                        param_index("r"), (10.0, 15.0), Settings(max_points=20))
    _, specials, _ = cont.run(orbit.u, 1.0, stop_on=("fold",))
    fold = next(sp for sp in specials if sp.kind == "fold")
    step = 0.05
    r = fold.value + step * (np.arange(-12, 5) + 0.5)
    out = evaluate_points({"sigma": 8.0, "r": r, "A": 1.0, "B": 5.0},
                          RunConfig(lyapunov=False, early_exit=True))
    runaway3 = (out["behavior"] == Behavior.runaway) & (np.abs(out["wavelengths_per_period"]) == 3)
    assert not np.any(runaway3[r > fold.value]), (r, out["behavior"])
    assert np.any(runaway3[r < fold.value])
    last = r[runaway3].max()
    assert last < fold.value


def test_plot_overlay_draws_a_curve_store_on_a_map_and_refuses_other_stores(capsys, tmp_path):
    sweep = tmp_path / "map.zarr"
    rc, _, err = cli(["sweep", "--vary", "sigma=7:9:2", "--vary", "r=12:14:2", "--A", "1",
                      "--B", "5", "--t-end", "20", "--store", sweep, "--no-lyapunov", "--json"],
                     capsys)
    assert rc == 0, err
    store = BranchStore(tmp_path / "c.zarr", {"model": "full", "vary": "r", "range": [12, 14]}, 4)
    w = store.new_branch("fold-curve", "test", vary="r", vary2="sigma")
    for s_, r_ in ((7.5, 12.5), (8.5, 13.5)):
        w.append(np.ones(4), param=r_, param2=s_)
    w.finish("done")
    png = tmp_path / "m.png"
    rc, out, err = cli(["plot", sweep, "--out", png, "--overlay", tmp_path / "c.zarr"], capsys)
    assert rc == 0 and png.stat().st_size > 0, err
    rc, out, err = cli(["plot", sweep, "--out", png, "--overlay", sweep], capsys)
    assert rc == 2 and err.count("\n") == 1 and "branch store" in err


def test_runaway_orbit_continued_in_B_stays_an_orbit_of_a_long_simulation():
    """Continuation in B moves the shift 2 pi n / B with B (differentiated exactly): the last
    point of a short branch of the runaway orbit of Fig. 3(e) is, by an independent scipy run
    from its start, periodic modulo n wavelengths of the new B with the branch's period."""
    prm = Params(20.0, 15.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    assert orbit.converged and orbit.n_shift != 0
    prob = OrbitProblem(FULL, orbit.n_shift, orbit.segments)
    cont = Continuation(prob, FULL.pack(prm), param_index("B"), (4.9, 5.2), Settings(max_points=8))
    points, specials, reason = cont.run(orbit.u, 1.0, BranchSink())
    B = np.array([p.w[-1] for p in points])
    assert B.max() > 5.02 and all(p.residual < 1e-8 and p.floquet.trivial_ok for p in points)
    last = points[int(np.argmax(B))]
    ys, T = prob.split(last.w[:-1])
    Bl = float(last.w[-1])
    t, Y = section_returns("full", (20.0, 15.0, 1.0, Bl), ys[0], 100 * T)
    n_per = int(np.sum(t < T * (1 - 1e-9)))          # maxima of X within one period
    T_sim, n_sim = period_from_returns(t, Y, Bl, n_per)
    assert n_sim == orbit.n_shift
    assert abs(T_sim - T) < 1e-8
