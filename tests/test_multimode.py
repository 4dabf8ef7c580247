"""The multi-mode model (paper eq. 2 for cosine-sum wave forms) and its wave-form spectra."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import j0

from pilotwave.errors import ParameterError
from pilotwave.model import FULL, InitialCondition, Params, get_model
from pilotwave.model.multimode import (MultiModeModel, memory_force, model_from_spec,
                                       multimode_model, walker_speed)
from pilotwave.model.waveforms import (bessel_gauss_spectrum, bessel_spectrum,
                                       gauss_bessel_density, reconstruction_error, spectrum)
from pilotwave.simulation import trajectory

P = Params(10.0, 10.0, 1.0, 5.0)      # Fig. 4(a), a multi-loop back-and-forth orbit


# ------------------------------------------------------------------ sin == the 4-D model
@pytest.mark.parametrize("ic", ["stationary", "walker", InitialCondition("custom", X0=1.7),
                                InitialCondition("custom", x0=0.3, X0=-2.2)],
                         ids=["stationary", "walker", "custom", "custom-x0"])
def test_sin_reproduces_the_4d_model_bit_for_bit(ic):
    m = multimode_model("sin")
    assert m.dim == 4
    a = trajectory(P, ic, model=FULL, t_end=300.0, dt_out=0.25, lyapunov=True)
    b = trajectory(P, ic, model=m, t_end=300.0, dt_out=0.25, lyapunov=True)
    assert a.h_max == b.h_max
    assert np.array_equal(a.samples, b.samples)
    assert np.array_equal(a.features, b.features, equal_nan=True)
    assert np.array_equal(a.maxima, b.maxima, equal_nan=True)


def test_sin_functions_equal_the_4d_ones():
    m = multimode_model("sin")
    rng = np.random.default_rng(1)
    for _ in range(20):
        y = rng.normal(size=4) * 3
        v = rng.normal(size=4)
        p = m.pack(P)
        o1, o2 = np.empty(4), np.empty(4)
        FULL.rhs(y, FULL.pack(P), o1)
        m.rhs(y, p, o2)
        assert np.array_equal(o1, o2)
        FULL.jvp(y, FULL.pack(P), v, o1)
        m.jvp(y, p, v, o2)
        assert np.array_equal(o1, o2)
        assert np.array_equal(FULL.jacobian(P, y), m.jacobian(P, y))
    for ic in (InitialCondition("stationary"), InitialCondition("walker"),
               InitialCondition("custom", X0=0.4)):
        assert np.array_equal(FULL.initial_state(P, ic), m.initial_state(P, ic))


# ------------------------------------------------------------------ the general system
def test_jacobian_and_jvp_match_finite_differences():
    m = multimode_model("bessel-gauss", 12, 2 * math.pi)
    p = m.pack(P)
    rng = np.random.default_rng(3)
    y = rng.normal(size=m.dim)
    J = m.jacobian(P, y)
    eps = 1e-6
    Jfd = np.empty_like(J)
    for i in range(m.dim):
        yp, ym = y.copy(), y.copy()
        yp[i] += eps
        ym[i] -= eps
        fp, fm = np.empty(m.dim), np.empty(m.dim)
        m.rhs(yp, p, fp)
        m.rhs(ym, p, fm)
        Jfd[:, i] = (fp - fm) / (2 * eps)
    assert np.allclose(J, Jfd, atol=1e-7, rtol=1e-7)
    v = rng.normal(size=m.dim)
    out = np.empty(m.dim)
    m.jvp(y, p, v, out)
    assert np.allclose(out, J @ v, atol=1e-12, rtol=1e-12)


def test_rest_state_is_an_equilibrium_for_every_wave():
    for m in (multimode_model("bessel", 16), multimode_model("bessel-gauss", 24, 6.0)):
        y = m.initial_state(P, InitialCondition("stationary"))
        assert y.shape == (m.dim,) and np.all(y[1:] == 0.0) and y[0] == math.pi / P.B
        out = np.empty(m.dim)
        m.rhs(y, m.pack(P), out)
        assert np.max(np.abs(out)) < 1e-14


def test_bessel_walker_speed_matches_the_continuous_formula():
    # J0: 1 = r (2/pi) int_0^{pi/2} cos^2 t / (1 + u^2 cos^2 t) dt = (r/u^2)(1 - 1/sqrt(1+u^2))
    r = 10.0
    exact = brentq(lambda u: r / u ** 2 * (1 - 1 / math.sqrt(1 + u * u)) - 1, 0.1, 10, xtol=1e-15)
    u = walker_speed(bessel_spectrum(32), r)
    assert abs(u - exact) < 1e-12
    # a free walker (A = 0) started on the walker state keeps its speed
    m = multimode_model("bessel", 32)
    tr = trajectory(Params(10.0, r, 0.0, 1.0), "walker", model=m, t_end=200.0, dt_out=1.0,
                    preset="reference")
    assert np.max(np.abs(tr.samples[:, 1] - u)) < 1e-9
    assert np.max(np.abs(memory_force(m, tr.samples) - u)) < 1e-9


def test_walker_needs_enough_memory():
    with pytest.raises(ParameterError, match="r"):
        walker_speed(bessel_spectrum(32), 1.9)          # J0 needs r > 2
    assert walker_speed(bessel_spectrum(32), 2.1) > 0
    with pytest.raises(ParameterError):
        multimode_model("bessel").initial_state(Params(10, 1.5, 1, 1), InitialCondition("walker"))


def test_custom_state_balances_drag_and_reduces_to_walker():
    m = multimode_model("bessel-gauss", 48, 4 * math.pi)
    u = walker_speed(m.spectrum, P.r)
    yw = m.initial_state(P, InitialCondition("walker"))
    yc = m.initial_state(P, InitialCondition("custom", X0=u))
    assert np.allclose(yw, yc, rtol=1e-12, atol=1e-13)
    y = m.initial_state(P, InitialCondition("custom", X0=1.3))
    assert abs(memory_force(m, y) - 1.3) < 1e-14 and y[1] == 1.3
    y0 = m.initial_state(P, InitialCondition("custom", X0=0.0))
    assert np.all(y0[1:] == 0.0)


def test_trajectories_converge_in_the_number_of_modes():
    """Bessel runaway walker over t in [0, 100] (x reaches ~250): the error against M = 48
    falls geometrically with M (4.8e-2, 2.0e-3, 8.6e-5, 3.6e-6 for M = 6, 8, 10, 12) down to
    the integration tolerance (~3e-9) from M = 16 on."""
    def run(M):
        m = multimode_model("bessel", M)
        return trajectory(P, InitialCondition("custom", X0=2.5), model=m, t_end=100.0,
                          dt_out=0.5, preset="reference").samples[:, :2]
    ref = run(48)
    errs = [np.max(np.abs(run(M) - ref)) for M in (6, 8, 10, 12)]
    assert errs[0] > 1e-2
    assert all(b < a / 10 for a, b in zip(errs, errs[1:]))
    assert np.max(np.abs(run(16) - ref)) < 1e-7


def test_wave_field_from_the_state():
    from pilotwave.model.full import wave_field as wave_field_4d
    from pilotwave.model.multimode import wave_field

    y = np.array([0.7, 1.1, 0.8, 0.3])
    xs = np.linspace(-5, 5, 11)
    assert np.allclose(wave_field(multimode_model("sin"), xs, y, 10.0),
                       wave_field_4d(xs, y, 10.0), atol=1e-15)
    # a walker of the Bessel wave: -r dh/dx at the particle is the memory force, and at rest
    # since -infinity the field is W itself, centred on the particle
    m = multimode_model("bessel", 32)
    y = m.initial_state(P, InitialCondition("walker"))
    e = 1e-6
    dh = (wave_field(m, y[0] + e, y, P.r) - wave_field(m, y[0] - e, y, P.r)) / (2 * e)
    assert abs(-P.r * dh - memory_force(m, y)) < 1e-7
    rest = m.initial_state(P, InitialCondition("stationary"))
    assert np.allclose(wave_field(m, rest[0] + xs, rest, P.r), j0(xs), atol=1e-14)


# ------------------------------------------------------------------ spectra
def test_bessel_quadrature_error_falls_with_M():
    errs = [reconstruction_error(bessel_spectrum(M)) for M in (8, 14, 16, 18, 20, 24)]
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-13                       # spectral: 2 |J_{4M}(x)|, x <= 50
    g = [reconstruction_error(bessel_spectrum(M, "gauss")) for M in (16, 24, 32, 48)]
    assert all(b < a for a, b in zip(g, g[1:])) and g[-1] < 1e-13


def test_bessel_spectrum_is_folded_and_normalised():
    s = bessel_spectrum(20)
    assert s.modes == 20 and all(0 < k < 1 for k in s.k)
    assert abs(sum(s.c) - 1.0) < 1e-15            # W(0) = J0(0) = 1
    assert abs(s.curvature() - 0.5) < 1e-15       # -J0''(0) = 1/2


@pytest.mark.parametrize("decay", [2 * math.pi, 4 * math.pi, 8 * math.pi])
def test_bessel_gauss_reconstruction(decay):
    s = bessel_gauss_spectrum(48, decay)
    x = np.linspace(0, 50, 5001)
    direct = j0(x) * np.exp(-(x / decay) ** 2)
    assert np.max(np.abs(s.W(x) - direct)) < 1e-13
    assert abs(s.curvature() - (0.5 + 2 / decay ** 2)) < 1e-12
    # too few modes: the periodic images 2 pi / dk come inside the range
    assert reconstruction_error(bessel_gauss_spectrum(16, decay)) > 1e-3


def test_bessel_gauss_density_against_a_direct_fourier_transform():
    d = 4 * math.pi
    for k in (0.05, 0.5, 0.97, 1.0, 1.03, 1.4):
        # w(k) = (1/pi) int_0^inf W(x) cos(k x) dx
        val, _ = quad(lambda x: j0(x) * math.exp(-(x / d) ** 2), 0, 10 * d, weight="cos",
                      wvar=k, limit=400)
        assert abs(gauss_bessel_density(k, d)[0] - val / math.pi) < 1e-10


def test_spectrum_validation():
    with pytest.raises(ParameterError):
        spectrum("gauss")
    with pytest.raises(ParameterError):
        spectrum("sin", modes=3)
    with pytest.raises(ParameterError):
        spectrum("bessel", modes=0)
    with pytest.raises(ParameterError):
        spectrum("bessel", decay=5.0)
    with pytest.raises(ParameterError):
        spectrum("bessel-gauss", decay=-1.0)
    with pytest.raises(ParameterError):
        spectrum("bessel-gauss", decay=float("nan"))


# ------------------------------------------------------------------ names and specs
def test_spec_round_trip_and_get_model():
    for m in (multimode_model("sin"), multimode_model("bessel", 20),
              multimode_model("bessel", 20, rule="gauss"),
              multimode_model("bessel-gauss", 32, 7.5)):
        assert isinstance(m, MultiModeModel)
        again = model_from_spec(m.name)
        assert again.spectrum == m.spectrum
        assert get_model(m) is m
    assert model_from_spec("multimode").spectrum.is_unit_mode()
    assert multimode_model("bessel", 20).variables[:4] == ("x", "X", "Y1", "Z1")
    for bad in ("multimode[wave=foo]", "multimode[modes=x]", "multimode[colour=red]", "multi"):
        with pytest.raises(ParameterError):
            model_from_spec(bad)


def test_runs_through_evaluate_points():
    from pilotwave.analysis import RunConfig, evaluate_points

    m = multimode_model("bessel-gauss", 16, 2 * math.pi)
    cfg = RunConfig(model=m, ic="stationary", t_end=100.0, lyapunov=False)
    out = evaluate_points({"sigma": 10.0, "r": 10.0, "A": np.array([1.0, 0.5]),
                           "B": np.array([5.0, 1.0])}, cfg)
    assert out["final_state"].shape == (2, m.dim)
    assert np.all(out["status"] == 0)
