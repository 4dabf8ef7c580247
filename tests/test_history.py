"""The direct integro-differential solver (history quadrature) against the mode expansion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import j1

from pilotwave.errors import ParameterError
from pilotwave.history import (force_of, modes_force, sin_force, solve_history, solve_wave)
from pilotwave.model import Params
from pilotwave.model.multimode import multimode_model
from pilotwave.simulation import trajectory

P = Params(10.0, 10.0, 1.0, 5.0)
T_END = 50.0


def mode_solution(wave, modes, X0, dt, params=P):
    """Multi-mode ODEs from rest since t = -infinity, kicked: (pi/B, X0, 0, ..., 0)."""
    m = multimode_model(wave, modes)
    y0 = np.zeros(m.dim)
    y0[0] = math.pi / params.B
    y0[1] = X0
    tr = trajectory(params, "stationary", model=m, t_end=T_END, dt_out=dt, preset="reference",
                    rtol=1e-12, atol=1e-14, y0=y0)
    return tr.samples[:, 0], tr.samples[:, 1], tr.samples[:, 2::2].sum(axis=1)


def test_sin_history_equals_the_mode_expansion():
    """W = cos x: a kicked walker, x goes from 0.6 to 12 with back-and-forth loops."""
    h = 0.025
    res = solve_wave("sin", P, math.pi / P.B, 3.0, T_END, h=h, levels=3)
    x, X, F = mode_solution("sin", None, 3.0, h)
    assert np.max(np.abs(res.x - x)) < 1e-6
    assert np.max(np.abs(res.X - X)) < 1e-6
    assert np.max(np.abs(res.memory_force - F)) < 1e-6
    assert np.max(np.abs(res.x - x)) < 1e-8       # what it actually reaches (~6e-10)
    assert res.passes_per_step < 2.0


def test_bessel_history_equals_the_mode_expansion():
    """W = J0 (exact J1 force) against the 32-mode expansion: a runaway walker to x ~ -117."""
    h = 0.05
    res = solve_wave("bessel", P, math.pi / P.B, 2.5, T_END, h=h, levels=3, exact=True)
    x, X, F = mode_solution("bessel", 32, 2.5, h)
    assert np.ptp(x) > 100
    assert np.max(np.abs(res.x - x)) < 1e-6
    assert np.max(np.abs(res.X - X)) < 1e-6
    assert np.max(np.abs(res.memory_force - F)) < 1e-6


@pytest.mark.slow
def test_bessel_history_with_the_same_modes():
    """The same 32-mode force in both solvers (~40 s: 32 sines per history node)."""
    h = 0.05
    res = solve_wave("bessel", P, math.pi / P.B, 2.5, T_END, modes=32, h=h, levels=3)
    x, X, _ = mode_solution("bessel", 32, 2.5, h)
    assert np.max(np.abs(res.x - x)) < 1e-6
    assert np.max(np.abs(res.X - X)) < 1e-6


@pytest.mark.slow
def test_bessel_gauss_history_equals_the_mode_expansion():
    d = 4 * math.pi
    h = 0.05
    force, q = force_of("bessel-gauss", decay=d, exact=True)
    res = solve_history(force, P, math.pi / P.B, 2.5, T_END, q=q, h=h, levels=3)
    m = multimode_model("bessel-gauss", 48, d)
    y0 = np.zeros(m.dim)
    y0[0], y0[1] = math.pi / P.B, 2.5
    tr = trajectory(P, "stationary", model=m, t_end=T_END, dt_out=h, preset="reference",
                    rtol=1e-12, atol=1e-14, y0=y0)
    assert np.max(np.abs(res.x - tr.samples[:, 0])) < 1e-6


def test_fourth_order_convergence_and_richardson():
    """Base errors fall 16-fold per halving of h; the extrapolation gains orders."""
    h = 0.02
    res = solve_wave("sin", P, math.pi / P.B, 3.0, T_END, h=h, levels=3)
    x, _, _ = mode_solution("sin", None, 3.0, h)
    e = [np.max(np.abs(lv - x)) for lv in res.levels_x]
    assert 14 < e[0] / e[1] < 18 and 14 < e[1] / e[2] < 18
    assert np.max(np.abs(res.x - x)) < e[2] / 100
    # the error estimate is conservative
    assert res.error_estimate.max() >= np.max(np.abs(res.x - x))


def test_python_callable_equals_numba_force():
    params = Params(5.0, 4.0, 0.5, 1.3)
    kw = dict(h=0.05, levels=2)
    a = solve_history(sin_force, params, 0.0, 1.0, 10.0, **kw)
    b = solve_history(np.sin, params, 0.0, 1.0, 10.0, fprime=np.cos,
                      fsecond=lambda u: -np.sin(u), **kw)
    c = solve_history(np.sin, params, 0.0, 1.0, 10.0, **kw)     # finite-difference derivatives
    assert np.max(np.abs(a.x - b.x)) < 1e-12
    assert np.max(np.abs(a.x - c.x)) < 1e-7


def test_scipy_bessel_as_a_python_callable():
    """Any vectorised Python f works: scipy's j1 against the 24-mode expansion."""
    params = Params(5.0, 6.0, 0.5, 2.0)
    res = solve_history(j1, params, math.pi / 2.0, 1.5, 10.0, h=0.05, levels=2)
    x, X, _ = mode_solution("bessel", 24, 1.5, 0.05, params)
    assert np.max(np.abs(res.x - x[:res.x.size])) < 1e-6


def test_a_particle_left_at_rest_stays_at_rest():
    res = solve_wave("sin", Params(10, 10, 1, 5), math.pi / 5, 0.0, 10.0, h=0.05, levels=2)
    assert np.max(np.abs(res.X)) < 1e-12


def test_mode_force_matches_the_spectrum():
    force, q = force_of("bessel", 20)
    assert force is modes_force
    from pilotwave.model.waveforms import bessel_spectrum
    s = bessel_spectrum(20)
    u = np.linspace(-30, 30, 7)
    assert np.allclose([force(v, q)[0] for v in u], s.f(u), atol=1e-14)
    # f' and f'' by finite differences
    for v in (0.3, 7.0):
        f0, f1, f2 = force(v, q)
        e = 1e-5
        assert abs((force(v + e, q)[0] - force(v - e, q)[0]) / (2 * e) - f1) < 1e-8
        assert abs((force(v + e, q)[1] - force(v - e, q)[1]) / (2 * e) - f2) < 1e-8
    for name in ("bessel", "bessel-gauss"):
        force, q = force_of(name, decay=5.0 if name == "bessel-gauss" else None, exact=True)
        for v in (0.0, 1e-6, 0.4, 9.0):
            f0, f1, f2 = force(v, q)
            e = 1e-5
            assert abs((force(v + e, q)[0] - force(v - e, q)[0]) / (2 * e) - f1) < 1e-8
            assert abs((force(v + e, q)[1] - force(v - e, q)[1]) / (2 * e) - f2) < 1e-8


def test_bad_input():
    with pytest.raises(ParameterError):
        solve_history(sin_force, P, 0.0, 1.0, 10.0, h=0.03)       # does not divide t_end
    with pytest.raises(ParameterError):
        solve_history(sin_force, P, 0.0, 1.0, 10.0, levels=0)
    with pytest.raises(ParameterError):
        solve_history(sin_force, P, 0.0, float("nan"), 10.0)
    with pytest.raises(ParameterError):
        solve_history(sin_force, P, 0.0, 1.0, -1.0)
    with pytest.raises(ParameterError):
        solve_history(42, P, 0.0, 1.0, 10.0)
