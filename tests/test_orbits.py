"""Periodic orbits, Floquet multipliers and continuation (pilotwave.orbits) against independent
facts: scipy's DOP853 at rtol 1e-12 (right-hand sides written here from the paper's equations,
not the package's), the closed forms of eqs. 5-6 and App. A, and brute-force transects."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pilotwave.model import FULL, LOWMEMORY, Params
from pilotwave.orbits import OrbitGuess, find_periodic, flow, seed_from_trajectory

RTOL = 1e-12


def eq3(p):
    """Eq. (3) and its Jacobian, written from the paper."""
    s, r, A, B = p

    def f(t, y):
        x, X, Y, Z = y
        return [X, s * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z]

    def jac(y):
        x, X, Y, Z = y
        return np.array([[0, 1, 0, 0], [s * A * B * math.cos(B * x), -s, s, 0],
                         [0, r - Z, -1, -X], [0, Y, X, -1]], dtype=float)
    return f, jac


def eq9(p):
    """The low-memory model (paper's eqs. for x' = v, v' = sigma((r/e) sin v + A sin Bx - v))."""
    s, r, A, B = p

    def f(t, y):
        x, v = y
        return [v, s * (r / math.e * math.sin(v) + A * math.sin(B * x) - v)]

    def jac(y):
        x, v = y
        return np.array([[0, 1], [s * A * B * math.cos(B * x), s * (r / math.e * math.cos(v) - 1)]])
    return f, jac


def reference_flow(model, p, y0, T):
    f, jac = (eq3 if model == "full" else eq9)(p)
    n = len(y0)

    def aug(t, z):
        y = z[:n]
        P = z[n:].reshape(n, n)
        return np.concatenate([f(t, y), (jac(y) @ P).ravel()])
    sol = solve_ivp(aug, (0, T), np.concatenate([y0, np.eye(n).ravel()]), method="DOP853",
                    rtol=RTOL, atol=RTOL)
    return sol.y[:n, -1], sol.y[n:, -1].reshape(n, n)


def section_returns(model, p, y0, t_end):
    """Times and states at the local maxima of the velocity (X' = 0 from above), by scipy."""
    f, _ = (eq3 if model == "full" else eq9)(p)

    def accel(t, y):
        return f(t, y)[1]
    accel.direction = -1
    sol = solve_ivp(f, (0, t_end), y0, method="DOP853", rtol=RTOL, atol=RTOL, events=accel)
    return sol.t_events[0], sol.y_events[0]


def period_from_returns(t, Y, B, n_per):
    """The simulated period: mean time between section returns ``n_per`` maxima apart over the
    second half of the run, with the return check (state equal modulo 2 pi/B in x)."""
    half = len(t) // 2
    dt = t[half + n_per:] - t[half:-n_per]
    dx = Y[half + n_per:, 0] - Y[half:-n_per, 0]
    wl = 2 * math.pi / B
    assert np.max(np.abs(Y[half + n_per:, 1:] - Y[half:-n_per, 1:])) < 1e-7
    assert np.max(np.abs(dx / wl - np.round(dx / wl))) < 1e-7
    return float(np.mean(dt)), int(np.round(np.mean(dx) / wl))


def maxima_per_period(orbit):
    X = orbit.samples[:-1, 1]          # one period, the end point dropped (it is the start)
    return int(np.sum((X > np.roll(X, 1)) & (X >= np.roll(X, -1))))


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
    t, Y = section_returns("lowmemory", (5, 5, 1, 5), orbit.y0 + 1e-4, 80 * orbit.period)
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
