"""Reference right-hand sides written from the paper (not the package's) and scipy DOP853
integrations, shared by the periodic-orbit tests (tests/test_orbits*.py)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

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
