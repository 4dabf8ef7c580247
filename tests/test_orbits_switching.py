"""Floquet multipliers by deflation, branch switching at a period doubling and the
attractor-following transect at a fold of cycles (docs/continuation.md), against independent
facts: a matrix built with known eigenvalues, numpy's eigenvalues, scipy's DOP853 with the
paper's right-hand sides (tests/orbitcheck.py), and brute-force simulations compared with the
points the continuation locates in the same test."""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pilotwave.analysis import Behavior, RunConfig, evaluate_points
from pilotwave.errors import ParameterError
from pilotwave.model import FULL, Params
from pilotwave.orbits import OrbitGuess, find_periodic, floquet, flow
from pilotwave.orbits.continuation import Continuation, Settings, period_doubled_branch
from pilotwave.orbits.following import following_transect
from pilotwave.orbits.shooting import OrbitProblem, param_index

from orbitcheck import RTOL, eq3, maxima_per_period, period_from_returns, section_returns

WAVELENGTH = 2 * math.pi / 5.0      # B = 5


# -- Floquet multipliers by deflation ---------------------------------------------------------

def test_deflation_recovers_a_multiplier_next_to_the_trivial_one_in_a_jordan_pair():
    """M = S J S^-1, J = diag(1, 1 - 1e-9, 0.5, -0.2) with J[0, 1] = 1 (the pair is nearly a
    Jordan block, as beside a fold of cycles), the field along S e_1. The eigenvalues of M split
    the pair with errors of ~6e-9 (so choosing the trivial one among them cannot resolve a
    multiplier 1e-9 from 1); deflating the field gives 1 - 1e-9 to round-off."""
    rng = np.random.default_rng(3)
    S = rng.standard_normal((4, 4)) + 3.0 * np.eye(4)
    mu = np.array([1.0, 1.0 - 1e-9, 0.5, -0.2])
    J = np.diag(mu)
    J[0, 1] = 1.0
    M = S @ J @ np.linalg.inv(S)
    fl = floquet(M, -2.5 * S[:, 0])
    assert fl.trivial_error < 1e-13 and abs(fl.trivial - 1.0) < 1e-13
    assert np.max(np.abs(fl.nontrivial.imag)) < 1e-13
    assert np.max(np.abs(fl.nontrivial.real - mu[1:])) < 1e-13    # sorted by decreasing modulus
    assert fl.test_functions()["fold"] == pytest.approx(-1e-9 * 0.5 * 1.2, rel=1e-5)


@pytest.mark.parametrize("prm,T_paper", [((8.0, 15.0, 1.0, 5.0), 3.378),     # Fig. 3(d)
                                         ((10.0, 10.0, 1.0, 5.0), 23.26)])   # Fig. 4(a)
def test_deflated_multipliers_are_numpys_eigenvalues_without_the_one_at_1(prm, T_paper):
    orbit = find_periodic(Params(*prm), "stationary")
    assert orbit.converged and abs(orbit.period - T_paper) < 5e-3 and orbit.stable
    M = flow(FULL, np.array(prm), orbit.y0, orbit.period).jacobian
    mu = np.linalg.eigvals(M)
    i = int(np.argmin(np.abs(mu - 1.0)))
    assert abs(mu[i] - 1.0) < 1e-6
    rest = np.delete(mu, i)
    rest = rest[np.lexsort((-rest.imag, -np.abs(rest)))]
    f = np.array(eq3(prm)[0](0.0, orbit.y0))
    fl = floquet(M, f)
    scale = max(1.0, float(np.linalg.norm(M, 2)))
    assert np.max(np.abs(fl.nontrivial - rest)) < 1e-10 * scale
    assert fl.trivial_ok and abs(fl.trivial - 1.0) < 1e-8


# -- branch switching at the period doubling of the runaway branch (sigma = 8) ---------------

@functools.lru_cache(maxsize=1)
def period_doubling():
    """The runaway orbit (n = 3) of the trough's trajectory at (A, B, sigma, r) = (1, 5, 8, 11),
    continued down in r to its period doubling: (continuation, located point)."""
    prm = Params(8.0, 11.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    assert orbit.converged and orbit.n_shift == 3 and orbit.stable
    cont = Continuation(OrbitProblem(FULL, 3, orbit.segments), FULL.pack(prm), param_index("r"),
                        (8.0, 14.0), Settings(max_points=40))
    _, specials, reason = cont.run(orbit.u, -1.0, stop_on=("period-doubling",))
    pd = [sp for sp in specials if sp.kind == "period-doubling"]
    assert len(pd) == 1, (specials, reason)
    return cont, pd[0]


@functools.lru_cache(maxsize=2)
def doubled_branch(max_points: int):
    """The branch switched at the period doubling (``continuation.period_doubled_branch``, as
    ``continue_branches`` switches): (doubled problem, points, special points, reason)."""
    cont, sp = period_doubling()
    c2, u0, t = period_doubled_branch(cont, sp, Settings(max_points=max_points))
    assert c2.settings.detect_after == 1
    return (c2.problem, *c2.run(u0, 1.0, t0=t))


def test_period_doubled_branch_continues_with_twice_the_period_and_squared_multipliers():
    _, sp = period_doubling()
    assert 8.55 < sp.value < 8.65 and np.min(np.abs(sp.multipliers[1:] + 1.0)) < 1e-6
    doubled, points, specials, reason = doubled_branch(15)
    assert doubled.n_shift == 6 and reason == "maximum number of points", reason
    assert len(points) == 15 and specials == []      # no spurious fold at the branch point
    assert all(p.residual < 1e-8 and p.floquet.trivial_ok for p in points)
    r = np.array([p.w[-1] for p in points])
    T = np.array([p.w[-2] for p in points])
    assert np.all(r < sp.value + 1e-7) and r[-1] < sp.value - 1e-6     # it exists below the PD
    assert np.max(np.abs(T[:10] / (2 * sp.period) - 1.0)) < 1e-4
    # beside the branch point: the doubled orbit's multipliers are the single orbit's squared
    # (the -1 becomes a second +1: the pitchfork of the doubled problem)
    squares = np.sort((sp.multipliers[1:] ** 2).real)
    assert np.max(np.abs(np.sort(points[0].floquet.nontrivial.real) - squares)) < 1e-6
    # an independent integrator returns the last point's start after one period, shifted by
    # 2n = 6 wavelengths
    ys, T_last = doubled.split(points[-1].w[:-1])
    f, _ = eq3(at_r(points[-1].w[-1]))
    sol = solve_ivp(f, (0, T_last), ys[0], method="DOP853", rtol=RTOL, atol=RTOL)
    end = sol.y[:, -1] - ys[0]
    assert abs(end[0] - 6 * WAVELENGTH) < 1e-8 and np.max(np.abs(end[1:])) < 1e-8


def at_r(r: float) -> tuple[float, float, float, float]:
    """(sigma, r, A, B) on the transect sigma = 8, A = 1, B = 5."""
    return (8.0, float(r), 1.0, 5.0)


@pytest.mark.slow
def test_period_doubled_orbit_is_the_attractor_where_it_is_stable():
    """Further down the doubled branch (before its own period doubling) the doubled orbit is
    stable and the single orbit unstable (a supercritical period doubling): a long scipy
    simulation started beside it returns the doubled period and a shift of 6 wavelengths."""
    _, sp = period_doubling()
    _, points, specials, _ = doubled_branch(125)
    second = [s.index for s in specials if s.kind == "period-doubling"]
    last = second[0] if second else len(points) - 1
    best = min(points[:last], key=lambda p: abs(p.floquet.leading))
    r, T = float(best.w[-1]), float(best.w[-2])
    assert abs(best.floquet.leading) < 0.5 and 8.59 < r < sp.value
    single = find_periodic(Params(*at_r(r)), OrbitGuess(sp.u[:4], sp.period, 3))
    assert single.converged and not single.stable and single.floquet.leading.real < -1.0
    orbit = find_periodic(Params(*at_r(r)), OrbitGuess(best.w[:4], T, 6), segments=2)
    assert orbit.converged and orbit.stable and abs(orbit.period - T) < 1e-8
    y = orbit.y0 + 1e-4 * np.random.default_rng(2).standard_normal(4)
    t, Y = section_returns("full", at_r(r), y, 80 * T)
    T_sim, n_sim = period_from_returns(t, Y, 5.0, maxima_per_period(orbit))
    assert n_sim == 6
    assert abs(T_sim / T - 1.0) < 1e-9
    assert abs(T_sim - 2 * single.period) > 1e-3     # not two laps of the single orbit


# -- the attractor-following transect through the runaway fold --------------------------------

def test_following_transect_leaves_the_runaway_class_within_one_step_of_the_fold():
    """Stepping r up from the runaway orbit (n = 3) at r = 11, each point started where the
    previous one ended: the runaway class holds up to the last grid point below the fold the
    continuation locates, and no further (from the trough it ends 0.4 earlier: coexistence)."""
    prm = Params(8.0, 11.0, 1.0, 5.0)
    orbit = find_periodic(prm, "stationary")
    cont = Continuation(OrbitProblem(FULL, orbit.n_shift, orbit.segments), FULL.pack(prm),
                        param_index("r"), (10.0, 15.0), Settings(max_points=20))
    _, specials, _ = cont.run(orbit.u, 1.0, stop_on=("fold",))
    fold = next(sp for sp in specials if sp.kind == "fold").value
    assert 13.5 < fold < 13.8
    step = 0.05
    r = np.round(np.arange(11.0, 14.2 + 1e-9, step), 12)
    out = following_transect(prm, "r", r, orbit.y0)
    runaway3 = (out["behavior"] == Behavior.runaway) & (np.abs(out["wavelengths_per_period"]) == 3)
    assert np.all(runaway3[r < fold]), r[~runaway3 & (r < fold)]
    assert not np.any(runaway3[r > fold])
    last = r[runaway3].max()
    assert fold - step < last < fold
    beyond = out["behavior"][r > fold]
    assert np.all(beyond == Behavior.back_and_forth)      # the orbit of Fig. 3(d)'s family


def test_evaluate_points_starts_from_given_states_and_refuses_wrong_shapes():
    """States given as (x, X, Y, Z) run exactly as the custom rule's (x0, X0, X0, X0^2)."""
    pts = {"sigma": 8.0, "r": np.array([11.0, 15.0]), "A": 1.0, "B": 5.0}
    cfg = RunConfig(t_end=200.0)
    states = np.array([[0.3, 2.0, 2.0, 4.0]] * 2)
    given = evaluate_points(pts, cfg, states=states)
    custom = evaluate_points({**pts, "x0": 0.3, "X0": 2.0}, replace(cfg, ic="custom"))
    assert np.array_equal(given["final_state"], custom["final_state"])
    assert not np.array_equal(given["final_state"], evaluate_points(pts, cfg)["final_state"])
    with pytest.raises(ParameterError, match="states"):
        evaluate_points(pts, cfg, states=states[:1])


def test_following_diagram_up_and_down_differs_exactly_between_the_two_folds():
    """The diagram's following transect (``--brute-following``) goes up the range from the
    trough and back down: the two sweeps see different orbits (runaway up, back-and-forth
    down) exactly on the grid points between the back-and-forth orbit's fold of cycles
    (r = 10.703445, test_orbits.py) and the runaway orbit's (r = 13.656796, above), and the
    same orbit outside."""
    from pilotwave.orbits.diagram import brute_force

    attrs = {"model": "full", "sigma": 8.0, "r": 12.0, "A": 1.0, "B": 5.0, "vary": "r",
             "range": [10.0, 14.5], "initial_condition": "stationary"}
    out = brute_force(attrs, 10, following=True)
    r = out["value"][:10]
    up, down = out["period"][:10], out["period"][10:][::-1]
    assert np.array_equal(out["value"][10:], r[::-1]) and np.all(np.isfinite(out["period"]))
    band = (r > 10.703445) & (r < 13.656796)
    assert np.all(np.abs(up - down)[band] > 0.5)
    assert np.all(np.abs(up - down)[~band] < 1e-5 * up[~band])
