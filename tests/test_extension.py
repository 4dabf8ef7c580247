"""The extension interface (docs/architecture.md, "Adding a model"): a model written in this
file alone, with no change to the package, runs through ``trajectory``, ``classify_point`` and
a 2-D sweep.

The model is a damped, periodically driven particle in the sinusoidal potential,

    x' = X,   X' = -sigma X + A sin(B x) + r u,   u' = -OMEGA w,   w' = OMEGA u,

with the four sweepable parameters (sigma, r, A, B) read as (damping, drive amplitude,
potential amplitude, wavenumber) and a fixed drive frequency; the drive cos(OMEGA t) is the
oscillator (u, w) = (cos, sin)(OMEGA t), so the system is autonomous and its state returns on a
periodic orbit (a drive phase growing without bound never would, and the period test compares
every component). For A = 0 it is linear, and the
references below are closed forms and scipy's DOP853 at tight tolerance, never pilotwave.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pilotwave.analysis import Behavior, RunConfig, classify_point
from pilotwave.errors import ParameterError
from pilotwave.model import InitialCondition, Model, Params
from pilotwave.simulation import trajectory
from pilotwave.solvers import resolve_settings
from pilotwave.sweep import make_spec, run_sweep

OMEGA = 2.0 / 3.0


@nb.njit(cache=True)
def pendulum_rhs(y, p, out):
    sigma, r, A, B = p[0], p[1], p[2], p[3]
    out[0] = y[1]
    out[1] = -sigma * y[1] + A * math.sin(B * y[0]) + r * y[2]
    out[2] = -OMEGA * y[3]
    out[3] = OMEGA * y[2]


@nb.njit(cache=True)
def pendulum_jvp(y, p, v, out):
    sigma, r, A, B = p[0], p[1], p[2], p[3]
    out[0] = v[1]
    out[1] = A * B * math.cos(B * y[0]) * v[0] - sigma * v[1] + r * v[2]
    out[2] = -OMEGA * v[3]
    out[3] = OMEGA * v[2]


def pendulum_pack(params: Params) -> np.ndarray:
    return np.array([params.sigma, params.r, params.A, params.B])


def pendulum_initial_state(params: Params, ic: InitialCondition) -> np.ndarray:
    if ic.kind == "walker":
        raise ParameterError("ic", "walker", "has no meaning for the driven pendulum")
    X = 0.0 if ic.kind == "stationary" else float(ic.X0)
    return ic.checked(np.array([ic.position(params), X + ic.perturbation, 1.0, 0.0]))


def pendulum_jacobian(params: Params, y: np.ndarray) -> np.ndarray:
    s, r, A, B = params.sigma, params.r, params.A, params.B
    return np.array([[0.0, 1.0, 0.0, 0.0],
                     [A * B * math.cos(B * y[0]), -s, r, 0.0],
                     [0.0, 0.0, 0.0, -OMEGA],
                     [0.0, 0.0, OMEGA, 0.0]])


PENDULUM = Model(name="driven-pendulum", variables=("x", "X", "u", "w"), rhs=pendulum_rhs,
                 jvp=pendulum_jvp, pack=pendulum_pack, initial_state=pendulum_initial_state,
                 jacobian=pendulum_jacobian, description="damped driven pendulum (test model)")


def scipy_reference(params: Params, y0: np.ndarray, t: np.ndarray) -> np.ndarray:
    s, r, A, B = params.sigma, params.r, params.A, params.B

    def f(_t, y):
        return [y[1], -s * y[1] + A * math.sin(B * y[0]) + r * y[2], -OMEGA * y[3], OMEGA * y[2]]

    sol = solve_ivp(f, (0.0, t[-1]), y0, method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12)
    assert sol.success
    return sol.y.T


def test_trajectory_of_the_test_model_matches_scipy():
    """A nonlinear, chaotic-regime point (the textbook gamma = 0.5, F = 1.2, omega = 2/3) over
    a short run, at the reference preset: pilotwave's samples against DOP853 at 1e-12."""
    params = Params(sigma=0.5, r=1.2, A=1.0, B=1.0)
    ic = InitialCondition("custom", x0=0.2, X0=0.1)
    tr = trajectory(params, ic, model=PENDULUM, t_end=30.0, dt_out=0.5, preset="reference")
    ref = scipy_reference(params, np.array([0.2, 0.1, 1.0, 0.0]), tr.time)
    assert tr.samples.shape == ref.shape
    assert np.max(np.abs(tr.samples - ref)) < 1e-7


def test_classify_and_sweep_run_the_test_model():
    """Closed forms decide the classes. Without drive and with damping the particle rests
    in its trough (stationary); with A = 0 the driven particle settles on the periodic
    x = c + (r / (OMEGA sqrt(sigma^2 + OMEGA^2))) sin(OMEGA t - delta), no drift, amplitude of X
    r / sqrt(sigma^2 + OMEGA^2) (back and forth). A 3 x 5 sweep over (r, sigma) gives the
    same classes point by point as classify_point."""
    cfg = RunConfig(model=PENDULUM, t_end=200.0, settings=resolve_settings("default"))
    rest = classify_point(Params(sigma=0.5, r=0.0, A=1.0, B=1.0), "stationary", cfg)
    assert rest["behavior"] == "stationary"
    sigma, r = 0.5, 1.0
    driven = classify_point(Params(sigma=sigma, r=r, A=0.0, B=1.0), "stationary", cfg)
    assert driven["behavior"] == "back_and_forth"
    assert driven["period"] == pytest.approx(2 * math.pi / OMEGA, rel=1e-4)
    assert driven["max_abs_X"] == pytest.approx(r / math.hypot(sigma, OMEGA), rel=1e-3)
    # x = c + r / (OMEGA hypot) sin(OMEGA t - delta), tan delta = OMEGA / sigma (the transient
    # e^(-sigma t) is e^-50 at the window's start): the exact time mean over [100, 200]
    delta = math.atan2(OMEGA, sigma)
    a = r / (OMEGA * math.hypot(sigma, OMEGA))
    drift = a * (math.sin(OMEGA * 200.0 - delta) - math.sin(OMEGA * 100.0 - delta)) / 100.0
    assert driven["mean_velocity"] == pytest.approx(drift, abs=1e-6)

    spec = make_spec({"r": (0.0, 1.0, 3), "sigma": (0.5, 1.5, 5)}, A=0.0, B=1.0,
                     model=PENDULUM, t_end=200.0)
    ds = run_sweep(spec, progress=False)
    beh = ds["behavior"].values
    assert beh.shape == (3, 5)
    assert all(Behavior(int(b)).name == "stationary" for b in beh[0])
    assert all(Behavior(int(b)).name == "back_and_forth" for row in beh[1:] for b in row)
    # cell (r = 1, sigma = 0.5) is the point classified alone above
    assert float(ds["max_abs_X"].values[2, 0]) == pytest.approx(driven["max_abs_X"], rel=1e-12)
    amp = ds["max_abs_X"].values[2]
    want = 1.0 / np.hypot(ds["sigma"].values, OMEGA)
    np.testing.assert_allclose(amp, want, rtol=1e-3)
