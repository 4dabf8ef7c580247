"""Acceptance tests of the Dormand-Prince kernel (issue 2, item 7).

References are independent of the kernel: scipy's ``solve_ivp`` (DOP853, rtol = atol = 1e-12)
for trajectories, the closed-form free walker, numpy's eigenvalues of ``model.FULL.jacobian``
for growth rates (not ``pilotwave.stability``), and a fixed-step DP5 written out in this file,
with and without compensated summation, for the round-off trap of docs/architecture.md
("Compensated update").

Growth measurements project the deviation from the trough, d(t) = y(t) - (pi/B, 0, 0, 0), on
the left eigenvector w of the most unstable eigenvalue lambda: for the linearised dynamics
w.d(t) = e^{lambda t} w.d(0) exactly, so q(t) = |w.d(t)| grows as e^{Re(lambda) t} without the
oscillation of |d(t)| when lambda is complex.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pilotwave.model import FULL, LOWMEMORY, InitialCondition, Params
from pilotwave.simulation import run_batch, trajectory
from pilotwave.solvers import dopri5 as D
from pilotwave.solvers import layout as L
from pilotwave.solvers.batch import integrate_batch
from pilotwave.solvers.options import options
from pilotwave.solvers.presets import CAP_FACTOR, max_step_for, resolve_settings


# ================================================================ references and helpers

def full_rhs_py(t, y, sigma, r, A, B):
    x, X, Y, Z = y
    return [X, sigma * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z]


def lowmemory_rhs_py(t, y, sigma, r, A, B):
    return [y[1], sigma * (r / math.e * math.sin(y[1]) + A * math.sin(B * y[0]) - y[1])]


def scipy_reference(model, params, y0, t_eval, rtol=1e-12, atol=1e-12):
    f = full_rhs_py if model is FULL else lowmemory_rhs_py
    sol = solve_ivp(f, (0.0, float(t_eval[-1])), y0, method="DOP853", rtol=rtol, atol=atol,
                    t_eval=t_eval, args=(params.sigma, params.r, params.A, params.B))
    assert sol.success
    return sol.y.T


def max_rel_error(a, ref):
    """max |a - ref| / max(|ref|, 1): relative for O(1)+ values, absolute near zero."""
    return float(np.max(np.abs(a - ref) / np.maximum(np.abs(ref), 1.0)))


def run_kernel(params, y0, t_end, rtol, atol, h_max, dt_out=0.05, model=FULL, lyapunov=False,
               max_steps=10**8):
    """The kernel called directly (explicit step cap); returns (time, samples, features)."""
    y = np.array(y0, dtype=float)
    n = int(math.floor(t_end / dt_out * (1.0 + 1e-12))) + 1
    samples = np.full((n, model.dim), np.nan)
    feats = np.zeros(L.N_FEATURES)
    ring = np.full((8, model.dim + 1), np.nan)
    D.integrate(model.rhs, model.jvp, y, model.pack(params), h_max,
                options(t_end, 0.0, rtol, atol, dt_out, max_steps, 0.0, lyapunov), samples,
                feats, ring)
    return np.arange(n) * dt_out, samples, feats


def trough_mode(params):
    """(lambda with max Re, left eigenvector w, the trough state) of eq. (3) at x = pi/B."""
    y_eq = np.array([math.pi / params.B, 0.0, 0.0, 0.0])
    J = FULL.jacobian(params, y_eq)
    ev, W = np.linalg.eig(J.T)          # left eigenvectors of J
    i = int(np.argmax(ev.real))
    return ev[i], W[:, i], y_eq


def roundoff_seed(params):
    """Amplitude scale of the unstable mode seeded by round-off alone.

    At x = fl(pi/B) the right-hand side is b = (0, sigma A s0, 0, 0), s0 = sin(B fl(pi/B))
    ~ 1e-16; the linearised deviation from that start is d(t) = (e^{Jt} - 1) J^-1 b, so
    w.d(t) = (e^{lambda t} - 1) w.b / lambda: q(t) = q0 |e^{lambda t} - 1|, q0 = |w.b / lambda|.
    """
    lam, w, y_eq = trough_mode(params)
    s0 = math.sin(params.B * y_eq[0])
    b = np.array([0.0, params.sigma * params.A * s0, 0.0, 0.0])
    return abs(w @ b / lam)


def departure(params, t, samples, q_hi=1e-4):
    """(t*, effective rate ln(q(t*)/q0)/t*) where t* is the first sample with q > q_hi."""
    lam, w, y_eq = trough_mode(params)
    q = np.abs((samples - y_eq) @ w)
    i = int(np.argmax(q > q_hi))
    if not q[i] > q_hi:
        return math.inf, 0.0
    return float(t[i]), math.log(q[i] / roundoff_seed(params)) / float(t[i])


def fitted_rate(params, t, samples, q_lo, q_hi):
    """Slope of log q(t) over the samples with q_lo < q < q_hi before q first exceeds q_hi."""
    lam, w, y_eq = trough_mode(params)
    q = np.abs((samples - y_eq) @ w)
    end = int(np.argmax(q > q_hi)) if np.any(q > q_hi) else len(q)
    sel = (q[:end] > q_lo)
    assert sel.sum() > 20, "too few samples in the fit range"
    return float(np.polyfit(t[:end][sel], np.log(q[:end][sel]), 1)[0])


def run_time_for(params, factor=1.6):
    """A run long enough to depart: factor * ln(1e-4 / q0) / Re(lambda)."""
    lam = trough_mode(params)[0]
    return factor * math.log(1e-4 / roundoff_seed(params)) / lam.real + 10.0


# Points with an unstable trough, max Re(lambda) from 0.09 to 0.93 (numpy eigvals):
#   (10, 5.75, 1, 5) 0.0883+2.11i   (10, 6, 1, 5) 0.193+2.09i   (10, 7, 1, 5) 0.580+1.94i
#   (10, 8, 1, 5) 0.929+1.74i       (10, 10, 1.05, 9) 0.169+2.88i (paper Fig. 4c)
#   (10, 2, 1, 0.5) 0.237+0.62i     (5, 2.2, 1, 0.5) 0.294
TROUGH_POINTS = [(10.0, 5.75, 1.0, 5.0), (10.0, 6.0, 1.0, 5.0), (10.0, 7.0, 1.0, 5.0),
                 (10.0, 8.0, 1.0, 5.0), (10.0, 10.0, 1.05, 9.0), (10.0, 2.0, 1.0, 0.5),
                 (5.0, 2.2, 1.0, 0.5)]


def as_params(pt):
    sigma, r, A, B = pt
    return Params(sigma, r, A, B)


# ================================================================ agreement with scipy DOP853

# (sigma, r, A, B) and custom ICs (x0, X0); x0 None is pi/B. Over t in [0, 20] the measured
# max relative error at `reference` is 3e-10 .. 3e-7 (the last at (20, 15), X0 = 3).
SCIPY_CASES = [
    ((10.0, 10.0, 1.0, 5.0), (0.3, 1.0)), ((10.0, 10.0, 1.0, 5.0), (None, 3.0)),
    ((10.0, 10.0, 1.0, 5.0), (1.0, -0.5)),
    ((20.0, 15.0, 1.0, 5.0), (0.3, 1.0)), ((20.0, 15.0, 1.0, 5.0), (None, 3.0)),
    ((35.0, 35.0, 1.0, 5.0), (0.3, 1.0)), ((35.0, 35.0, 1.0, 5.0), (None, 3.0)),
    ((35.0, 35.0, 1.0, 5.0), (1.0, -0.5)),
    ((8.0, 15.0, 1.0, 5.0), (None, 3.0)), ((8.0, 15.0, 1.0, 5.0), (1.0, -0.5)),
    ((10.0, 10.0, 1.05, 9.0), (0.3, 1.0)), ((10.0, 10.0, 1.05, 9.0), (None, 3.0)),
    ((10.0, 10.0, 0.6, 1.55), (0.3, 1.0)), ((10.0, 10.0, 0.6, 1.55), (1.0, -0.5)),
]


@pytest.mark.parametrize("pt, ic", SCIPY_CASES)
def test_full_model_agrees_with_scipy_dop853(pt, ic):
    p = as_params(pt)
    ic = InitialCondition("custom", x0=ic[0], X0=ic[1])
    tr = trajectory(p, ic, t_end=20.0, dt_out=0.1, preset="reference")
    ref = scipy_reference(FULL, p, FULL.initial_state(p, ic), tr.time)
    assert int(tr.feature("status")) == L.STATUS_OK
    assert max_rel_error(tr.samples, ref) < 1e-6


@pytest.mark.parametrize("pt", [(10.0, 40.0, 1.0, 5.0), (4.5, 19.5, 1.0, 5.0)])
def test_chaotic_points_agree_while_the_error_is_below_lyapunov_growth(pt):
    """Irregular walkers: both solvers' errors (~1e-10, 1e-12) grow as e^{lambda_L t}
    (lambda_L ~ 1), so agreement to 1e-6 holds over t in [0, 5], not [0, 20] (measured there:
    2e-4 at (10, 40) and 3e-5 at (4.5, 19.5))."""
    p = as_params(pt)
    ic = InitialCondition("custom", x0=0.3, X0=1.0)
    tr = trajectory(p, ic, t_end=5.0, dt_out=0.1, preset="reference")
    ref = scipy_reference(FULL, p, FULL.initial_state(p, ic), tr.time)
    assert max_rel_error(tr.samples, ref) < 1e-6


@pytest.mark.parametrize("pt, ic", [((1.0, 5.0, 1.0, 5.0), (0.3, 1.0)),
                                    ((1.0, 5.0, 1.0, 5.0), (None, 3.0)),
                                    ((2.0, 4.0, 0.5, 1.0), (0.3, 1.0)),
                                    ((5.0, 8.0, 1.0, 2.0), (None, 3.0)),
                                    ((5.0, 8.0, 1.0, 2.0), (0.3, 1.0))])
def test_lowmemory_model_agrees_with_scipy_dop853(pt, ic):
    p = as_params(pt)
    ic = InitialCondition("custom", x0=ic[0], X0=ic[1])
    tr = trajectory(p, ic, model="lowmemory", t_end=20.0, dt_out=0.1, preset="reference")
    ref = scipy_reference(LOWMEMORY, p, LOWMEMORY.initial_state(p, ic), tr.time)
    assert max_rel_error(tr.samples, ref) < 1e-6


def test_dense_output_matches_scipy_between_steps():
    """Samples at dt_out = 0.037 (not aligned with any step) come from the continuous
    extension; they agree with DOP853 at the same times like the step ends do."""
    p = Params(20.0, 15.0, 1.0, 5.0)
    ic = InitialCondition("custom", x0=0.3, X0=1.0)
    tr = trajectory(p, ic, t_end=20.0, dt_out=0.037, preset="reference")
    assert len(tr.time) == 541 and tr.time[-1] == pytest.approx(19.98)
    ref = scipy_reference(FULL, p, FULL.initial_state(p, ic), tr.time)
    assert max_rel_error(tr.samples, ref) < 1e-6
    # at the default preset the dense output is as accurate as its tolerance allows
    tr6 = trajectory(p, ic, t_end=20.0, dt_out=0.037, preset="default")
    assert max_rel_error(tr6.samples, ref) < 1e-3


def test_tolerances_deliver_monotone_accuracy():
    """Tighter rtol (atol = 1e-3 rtol) gives a smaller error against DOP853 at 1e-12."""
    p = Params(10.0, 10.0, 1.0, 5.0)
    ic = InitialCondition("custom", x0=0.3, X0=1.0)
    errors = []
    for rtol in (1e-4, 1e-6, 1e-8, 1e-10):
        tr = trajectory(p, ic, t_end=20.0, dt_out=0.1, rtol=rtol, atol=1e-3 * rtol,
                        preset="paper")   # paper: no step cap, the tolerances alone decide
        if not errors:
            ref = scipy_reference(FULL, p, FULL.initial_state(p, ic), tr.time)
        errors.append(max_rel_error(tr.samples, ref))
    assert errors[0] > errors[1] > errors[2] > errors[3]
    # each factor 100 in rtol buys at least a factor 10 in accuracy
    assert all(a > 10.0 * b for a, b in zip(errors, errors[1:]))


# ================================================================ the free walker

@pytest.mark.parametrize("sigma, r", [(10.0, 10.0), (20.0, 15.0), (5.0, 4.0), (35.0, 30.0),
                                      (8.0, 10.0), (4.0, 3.0)])
def test_free_walker_is_kept_exactly(sigma, r):
    """A = 0, walker IC: X = Y = sqrt(r-1), Z = r-1 is an equilibrium of (X, Y, Z) (stable for
    these r below the Hopf point sigma (sigma+4)/(sigma-2)) and x = x0 + sqrt(r-1) t.

    X stays within 1e-8 (measured: <= 4.4e-16, two ulps). For x the tolerance is 8 ulps of
    x(t): the reference x0 + u t is itself rounded (1/2 ulp), the samples are the continuous
    extension from the uncompensated state (<= 1 ulp), and with compensated summation of the
    state and of the time nothing accumulates over the ~3e4-6e4 steps (measured <= 2 ulps;
    without compensating t the samples drifted by 5e-9, ~5000 ulps, at t = 2000).
    """
    p = Params(sigma, r, 0.0, 5.0)
    tr = trajectory(p, "walker", t_end=2000.0, dt_out=0.1, preset="default")
    assert int(tr.feature("status")) == L.STATUS_OK
    u = math.sqrt(r - 1.0)
    assert np.max(np.abs(tr.samples[:, 1] - u)) < 1e-8
    x_exact = math.pi / 5.0 + u * tr.time
    assert np.all(np.abs(tr.samples[:, 0] - x_exact) <= 8.0 * np.spacing(np.abs(x_exact)))
    assert tr.final_state[0] == pytest.approx(math.pi / 5.0 + u * 2000.0, rel=1e-15, abs=0)


def test_free_walker_paper_preset_documented():
    """The `paper` preset (ode45-like, max step t_end/10 = 200) keeps the walker only where the
    stability-limited step happens to be harmless: at (10, 10) X is exact (14 steps), at
    (20, 15) its steps sit at the edge of DP5's stability region and X wanders by ~7e-3
    (measured 6.5e-3 over t = 2000, x off by 3.7e-3)."""
    tr = trajectory(Params(10.0, 10.0, 0.0, 5.0), "walker", t_end=2000.0, preset="paper")
    assert np.max(np.abs(tr.samples[:, 1] - 3.0)) < 1e-8
    tr = trajectory(Params(20.0, 15.0, 0.0, 5.0), "walker", t_end=2000.0, preset="paper")
    assert 1e-4 < np.max(np.abs(tr.samples[:, 1] - math.sqrt(14.0))) < 0.1


# ================================================================ growth rates at a trough

@pytest.mark.parametrize("pt", [(10.0, 7.0, 1.0, 5.0), (20.0, 15.0, 1.0, 5.0),
                                (10.0, 10.0, 1.0, 5.0), (8.0, 15.0, 1.0, 5.0),
                                (10.0, 10.0, 0.6, 1.55)])
def test_growth_of_a_small_perturbation_matches_max_re_lambda(pt):
    """X perturbed by 1e-8 at the trough: the unstable mode grows at max Re(lambda) (2 %)."""
    p = as_params(pt)
    lam = trough_mode(p)[0]
    t_end = math.log(1e-3 / 1e-8) / lam.real + 5.0
    tr = trajectory(p, InitialCondition("stationary", perturbation=1e-8), t_end=t_end,
                    dt_out=min(0.05, t_end / 200), preset="default")
    rate = fitted_rate(p, tr.time, tr.samples, 1e-10, 1e-4)
    assert rate == pytest.approx(lam.real, rel=0.02)


@pytest.mark.parametrize("preset", ["default", "reference"])
@pytest.mark.parametrize("pt", TROUGH_POINTS)
def test_roundoff_departure_is_physical(pt, preset):
    """Started exactly on an unstable trough (the only perturbation is sin(B fl(pi/B))), the
    deviation grows from the round-off seed at max Re(lambda).

    Two measures: the slope of log q between 1e-12 and 1e-6 (2 %; measured to 1e-4), and the
    effective rate from the seed level, ln(q(t*)/q0)/t* with q(t*) = 1e-4 (10 %; measured
    0.957-1.071 at both presets). The second includes the departure time; its residual error
    is the seed itself, which the ulp quantisation of x makes uncertain by a factor of a few.
    The `paper` preset on the same points: see ``test_roundoff_departure_paper_preset``.
    """
    p = as_params(pt)
    lam = trough_mode(p)[0]
    t, samples, _ = run_for_preset(p, preset)
    assert fitted_rate(p, t, samples, 1e-12, 1e-6) == pytest.approx(lam.real, rel=0.02)
    t_star, rate = departure(p, t, samples)
    assert t_star < math.inf
    assert rate == pytest.approx(lam.real, rel=0.10)


def run_for_preset(p, preset, rtol=None, atol=None, cap=None):
    s = resolve_settings(preset)
    y0 = FULL.initial_state(p, InitialCondition("stationary"))
    t_end = run_time_for(p)
    h_max = max_step_for(FULL, p, y0, t_end, s) if cap is None else cap
    return run_kernel(p, y0, t_end, rtol or s.rtol, atol or s.atol, h_max)


def test_roundoff_departure_paper_preset():
    """The `paper` preset (rtol 1e-3, atol 1e-6, max step t_end/10, as ode45) departs earlier.

    Measured effective rate / Re(lambda) and departure time t* (q = 1e-4) vs the physical
    ln(1e-4/q0)/Re(lambda):
      (10, 5.75, 1, 5)  1.236  t* = 266 (physical 329)
      (10, 6, 1, 5)     1.210  t* = 124 (151)
      (10, 7, 1, 5)     1.127  t* = 44  (50)
      (10, 8, 1, 5)     1.043  t* = 30  (31)
      (10, 10, 1.05, 9) 1.378  t* = 127 (175)
      (10, 2, 1, 0.5)   1.002  t* = 114 (114)
      (5, 2.2, 1, 0.5)  1.016  t* = 90  (92)
    The growth rate itself (slope between 1e-12 and 1e-6) is still right; the early departure
    is the round-off amplified to a larger seed while the step is large (failure mode (b) of
    docs/architecture.md "Step cap" / presets.py). With the step cap the same tolerances are physical
    (``test_step_cap_makes_loose_tolerances_physical``).
    """
    early = {}
    for pt in TROUGH_POINTS:
        p = as_params(pt)
        lam = trough_mode(p)[0]
        t, samples, _ = run_for_preset(p, "paper")
        assert fitted_rate(p, t, samples, 1e-12, 1e-6) == pytest.approx(lam.real, rel=0.02)
        early[pt] = departure(p, t, samples)[1] / lam.real
    assert all(v > 0.97 for v in early.values())            # never later than physical
    assert early[(10.0, 10.0, 1.05, 9.0)] > 1.2              # clearly early where documented
    assert early[(10.0, 5.75, 1.0, 5.0)] > 1.15


# ---------------------------------------------------------------- failure mode (a): lost increments

@numba.njit(cache=True)
def fixed_step_dp5(y, p, h, n_steps, every, kahan):
    """Textbook fixed-step DP5 (5th-order solution) for eq. (3), written out independently:
    the update y += h * sum(b_i k_i) with or without compensated summation. Returns the state
    every ``every`` steps."""
    n = 4
    out = np.empty((n_steps // every + 1, n))
    c = np.zeros(n)
    k = np.empty((7, n))
    ys = np.empty(n)
    a = ((0.0, 0.0, 0.0, 0.0, 0.0),
         (1.0 / 5.0, 0.0, 0.0, 0.0, 0.0),
         (3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0),
         (44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0),
         (19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0),
         (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0))
    b = (35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0)
    sigma, r, A, B = p[0], p[1], p[2], p[3]
    out[0] = y
    for s in range(1, n_steps + 1):
        for st in range(6):
            for i in range(n):
                acc = 0.0
                for j in range(st):
                    acc += a[st][j] * k[j, i]
                ys[i] = y[i] + h * acc
            k[st, 0] = ys[1]
            k[st, 1] = sigma * (ys[2] - ys[1] + A * math.sin(B * ys[0]))
            k[st, 2] = -ys[1] * ys[3] + r * ys[1] - ys[2]
            k[st, 3] = ys[1] * ys[2] - ys[3]
        for i in range(n):
            inc = 0.0
            for j in range(6):
                inc += b[j] * k[j, i]
            inc *= h
            if kahan:
                d = inc - c[i]
                t = y[i] + d
                c[i] = (t - y[i]) - d
                y[i] = t
            else:
                y[i] = y[i] + inc
        if s % every == 0:
            out[s // every] = y
    return out


@pytest.mark.parametrize("pt", [(10.0, 5.75, 1.0, 5.0), (10.0, 6.0, 1.0, 5.0)])
def test_lost_increments_without_compensation(pt):
    """Failure mode (a) of docs/architecture.md, "Compensated update": with steps of 0.02 the
    increment h X ~ 1e-18 is below half an ulp of x ~ 0.63 and an uncompensated DP5 never leaves the trough (within 1.6 times
    the physical departure time); the same DP5 with Kahan summation departs at the physical
    rate (measured 1.074 and 1.051 Re(lambda)), and so does the kernel forced to h <= 0.02.
    (At h = 0.05 the uncompensated solver leaves, late: measured 0.71 and 0.74 Re(lambda).)"""
    p = as_params(pt)
    lam = trough_mode(p)[0]
    y0 = FULL.initial_state(p, InitialCondition("stationary"))
    t_end = run_time_for(p)
    h = 0.02
    n_steps = int(t_end / h)
    every = 5
    times = np.arange(n_steps // every + 1) * h * every
    plain = fixed_step_dp5(y0.copy(), FULL.pack(p), h, n_steps, every, False)
    comp = fixed_step_dp5(y0.copy(), FULL.pack(p), h, n_steps, every, True)
    assert departure(p, times, plain)[0] == math.inf       # never departs
    assert departure(p, times, comp)[1] == pytest.approx(lam.real, rel=0.10)
    s = resolve_settings("default")
    t, samples, _ = run_kernel(p, y0, t_end, s.rtol, s.atol, h_max=h)
    assert departure(p, t, samples)[1] == pytest.approx(lam.real, rel=0.10)


# ---------------------------------------------------------------- failure mode (b): the step cap

def test_step_cap_values():
    """default/reference: h_max = min(t_end/10, CAP_FACTOR / rho), rho the largest |eigenvalue|
    of the Jacobian at the initial state, a peak (x = 0) and a trough (x = pi/B); paper: the
    ode45 MaxStep t_end/10; an explicit max_step lowers either."""
    assert CAP_FACTOR == 1.0
    p = Params(10.0, 10.0, 1.05, 9.0)
    y0 = FULL.initial_state(p, InitialCondition("custom", x0=0.3, X0=1.0))
    states = [y0, np.zeros(4), np.array([math.pi / 9.0, 0.0, 0.0, 0.0])]
    rho = max(np.max(np.abs(np.linalg.eigvals(FULL.jacobian(p, s)))) for s in states)
    for preset in ("default", "reference"):
        s = resolve_settings(preset)
        assert max_step_for(FULL, p, y0, 2000.0, s) == pytest.approx(CAP_FACTOR / rho, rel=1e-12)
        assert max_step_for(FULL, p, y0, 0.5, s) == pytest.approx(0.05)      # t_end/10 wins
    assert max_step_for(FULL, p, y0, 2000.0, resolve_settings("paper")) == 200.0
    assert max_step_for(FULL, p, y0, 2000.0, resolve_settings("paper", max_step=0.5)) == 0.5
    # the cap is honoured: no accepted step is longer (steps >= t_end / h_max)
    tr = trajectory(p, "stationary", t_end=50.0, preset="default")
    assert tr.feature("steps_accepted") >= 50.0 / tr.h_max


@pytest.mark.parametrize("pt", [(10.0, 5.75, 1.0, 5.0), (10.0, 10.0, 1.05, 9.0)])
def test_step_cap_makes_loose_tolerances_physical(pt):
    """Failure mode (b): with ode45's tolerances (rtol 1e-3, atol 1e-6) the state sits ~1e10
    below atol, the uncapped step grows to the stability limit and the departure is early
    (1.24 and 1.38 Re(lambda)); the same tolerances with h <= CAP_FACTOR / rho depart at the
    physical rate (measured 1.071, 0.957)."""
    p = as_params(pt)
    lam = trough_mode(p)[0]
    y0 = FULL.initial_state(p, InitialCondition("stationary"))
    cap = max_step_for(FULL, p, y0, run_time_for(p), resolve_settings("default"))
    t, samples, _ = run_for_preset(p, "paper", cap=cap)
    assert departure(p, t, samples)[1] == pytest.approx(lam.real, rel=0.10)
    t, samples, _ = run_for_preset(p, "paper")
    assert departure(p, t, samples)[1] > 1.15 * lam.real


# ================================================================ sampling and the step sequence

def test_sampling_never_changes_the_step_sequence():
    p = Params(10.0, 10.0, 1.0, 5.0)
    runs = [trajectory(p, "stationary", t_end=300.0, dt_out=dt, preset="default")
            for dt in (None, 0.1, 0.037, 1.0, 300.0)]
    base = runs[0]
    for tr in runs[1:]:
        assert np.array_equal(tr.final_state, base.final_state)
        for name in ("steps_accepted", "steps_rejected", "x_final", "x_window_start",
                     "mean_velocity", "n_maxima", "X_min", "X_max", "max_abs_X"):
            assert tr.feature(name) == base.feature(name), name
        assert np.array_equal(tr.maxima, base.maxima, equal_nan=True)
    # the samples on a common grid are the same numbers
    a, b = runs[1], runs[3]
    assert np.array_equal(a.samples[::10], b.samples)


def test_lyapunov_on_off_gives_the_same_trajectory():
    p = Params(10.0, 40.0, 1.0, 5.0)
    off = trajectory(p, "stationary", t_end=300.0, dt_out=0.1, preset="default", lyapunov=False)
    on = trajectory(p, "stationary", t_end=300.0, dt_out=0.1, preset="default", lyapunov=True)
    assert np.array_equal(on.samples, off.samples)
    assert np.array_equal(on.final_state, off.final_state)
    skip = {L.LYAPUNOV, L.LYAP_TIME}
    for i in range(L.N_FEATURES):
        if i not in skip:
            assert on.features[i] == off.features[i] or (
                np.isnan(on.features[i]) and np.isnan(off.features[i])), L.FEATURE_NAMES[i]
    assert math.isnan(off.feature("lyapunov"))
    assert on.feature("lyapunov") > 0.5        # an irregular walker (paper Fig. 4b)


def test_runtime_and_static_dimension_kernels_agree_bitwise():
    """The kernel compiled for a run-time state length (used for dimensions outside
    STATIC_DIMS, e.g. the multi-mode model) computes the same numbers as the unrolled one."""
    p = Params(10.0, 10.0, 1.0, 5.0)
    out = []
    for dim in (D.dim_token(4), ()):
        y = FULL.initial_state(p, InitialCondition("custom", x0=0.3, X0=1.0))
        samples = np.empty((501, 4))
        feats = np.zeros(L.N_FEATURES)
        ring = np.full((16, 5), np.nan)
        D.integrate_kernel(FULL.rhs, FULL.jvp, y, FULL.pack(p), 0.06,
                           options(50.0, 25.0, 1e-6, 1e-9, 0.1, 10**7, 0.0, True), samples,
                           feats[None], ring[None], 0, np.inf, dim)
        out.append((y, samples, feats, ring))
    for a, b in zip(*out):
        assert np.array_equal(a, b, equal_nan=True)


# ================================================================ failures never raise

@numba.njit(cache=True)
def blowup_rhs(y, p, out):
    """Test-only system (x, v): x' = v and v' = v^2 (p[0] = 0: v = v0/(1 - v0 t) reaches inf at
    t = 1/v0) or v' = NaN once x > p[1] (p[0] = 1)."""
    out[0] = y[1]
    if p[0] == 0.0:
        out[1] = y[1] * y[1]
    else:
        out[1] = math.nan if y[0] > p[1] else 0.0


@numba.njit(cache=True)
def blowup_jvp(y, p, v, out):
    out[0] = v[1]
    out[1] = 2.0 * y[1] * v[1] if p[0] == 0.0 else 0.0


def run_blowup(v0, mode=0.0, threshold=0.0, t_end=2.0, lyapunov=False):
    y = np.array([0.0, v0])
    feats = np.zeros(L.N_FEATURES)
    samples = np.full((int(t_end / 0.1) + 1, 2), np.nan)
    status = D.integrate(blowup_rhs, blowup_jvp, y, np.array([mode, threshold]), 0.1,
                         options(t_end, 0.0, 1e-6, 1e-9, 0.1, 10**6, 0.0, lyapunov), samples,
                         feats, np.full((4, 3), np.nan))
    return status, y, feats


def test_blowup_sets_status_and_does_not_raise():
    status, y, f = run_blowup(1.0)                   # v = 1/(1 - t): inf at t = 1
    assert status == f[L.STATUS] != L.STATUS_OK
    assert status in (L.STATUS_NONFINITE, L.STATUS_UNDERFLOW)
    assert 0.99 < f[L.T_FINAL] < 1.01        # stops at the singularity t = 1
    status, y, f = run_blowup(1.0, mode=1.0, threshold=0.5)    # x = t, NaN once x > 0.5
    assert status == L.STATUS_NONFINITE
    assert 0.49 < f[L.T_FINAL] <= 0.5
    status, y, f = run_blowup(1.0, mode=1.0, threshold=0.5, lyapunov=True)
    assert status == L.STATUS_NONFINITE
    status, y, f = run_blowup(-1.0)                  # v = -1/(1 + t): fine
    assert status == L.STATUS_OK and y[1] == pytest.approx(-1.0 / 3.0, rel=1e-5)


def test_batch_failures_stay_in_their_rows():
    v0 = np.array([-1.0, 1.0, 0.0, 2.0, 0.25, 4.0, -0.5, 0.4])   # blow-up at t = 1/v0 < 2
    Y = np.column_stack([np.zeros_like(v0), v0])
    P = np.tile([0.0, 0.0], (len(v0), 1))
    feats = np.zeros((len(v0), L.N_FEATURES))
    rings = np.full((len(v0), 4, 3), np.nan)
    integrate_batch(blowup_rhs, blowup_jvp, Y, P, np.full(len(v0), 0.1),
                    options(2.0, 0.0, 1e-6, 1e-9, 0.1, 10**6), feats, rings)
    bad = v0 > 0.5
    assert np.all(feats[bad, L.STATUS] != L.STATUS_OK)
    assert np.all(feats[~bad, L.STATUS] == L.STATUS_OK)
    for j in np.flatnonzero(~bad):       # good rows: the same numbers as on their own
        status, y, f = run_blowup(v0[j])
        assert np.array_equal(Y[j], y)
        assert np.array_equal(feats[j], f, equal_nan=True)


# ================================================================ determinism of batches

def batch_inputs(n=64, seed=7):
    """n mixed points: stationary and custom ICs over the paper's (sigma, r) plane."""
    rng = np.random.default_rng(seed)
    s = resolve_settings("default")
    P, Y0, H = [], [], []
    for j in range(n):
        p = Params(rng.uniform(2, 35), rng.uniform(1, 35), rng.choice([1.0, 0.6, 1.05]),
                   rng.choice([5.0, 1.55, 9.0]))
        ic = (InitialCondition("stationary") if j % 2 == 0
              else InitialCondition("custom", x0=rng.uniform(-1, 1), X0=rng.uniform(-3, 3)))
        y0 = FULL.initial_state(p, ic)
        P.append(FULL.pack(p))
        Y0.append(y0)
        H.append(max_step_for(FULL, p, y0, 200.0, s))
    return np.array(P), np.array(Y0), np.array(H), s


def test_batch_is_deterministic_across_threads_and_order(numba_threads):
    P, Y0, H, s = batch_inputs()
    kw = dict(t_end=200.0, t_window=100.0, settings=s, dt_out=0.1, lyapunov=True)
    with numba_threads(1):
        one = run_batch(FULL, P, Y0, H, **kw)
    with numba_threads(2):
        two = run_batch(FULL, P, Y0, H, **kw)
        perm = np.random.default_rng(3).permutation(len(P))
        shuffled = run_batch(FULL, P[perm], Y0[perm], H[perm], **kw)
    assert one.features.tobytes() == two.features.tobytes()
    assert one.final_state.tobytes() == two.final_state.tobytes()
    assert one.maxima.tobytes() == two.maxima.tobytes()
    assert one.features[perm].tobytes() == shuffled.features.tobytes()
    assert one.maxima[perm].tobytes() == shuffled.maxima.tobytes()
    assert np.all(one.features[:, L.STATUS] == L.STATUS_OK)


def test_batch_row_equals_the_single_trajectory():
    P, Y0, H, s = batch_inputs(n=6, seed=11)
    res = run_batch(FULL, P, Y0, H, t_end=100.0, t_window=50.0, settings=s, dt_out=0.1,
                    lyapunov=True)
    for j in range(len(P)):
        sigma, r, A, B = P[j]
        tr = trajectory(Params(sigma, r, A, B), "stationary", t_end=100.0, dt_out=0.1,
                        preset="default", lyapunov=True, y0=Y0[j], ring_size=res.maxima.shape[1])
        assert tr.h_max == H[j]
        assert np.array_equal(tr.final_state, res.final_state[j])
        assert np.array_equal(tr.features, res.features[j], equal_nan=True)


# ================================================================ slow variants

@pytest.mark.slow
def test_batch_determinism_full_length(numba_threads):
    """As the fast test, over the full t = 2000 of a sweep (~6 s on 2 cores)."""
    P, Y0, H, s = batch_inputs(n=64, seed=99)
    H = np.array([max_step_for(FULL, as_params(P[j]), Y0[j], 2000.0, s) for j in range(len(P))])
    kw = dict(t_end=2000.0, t_window=1000.0, settings=s, dt_out=0.1, lyapunov=True)
    with numba_threads(1):
        one = run_batch(FULL, P, Y0, H, **kw)
    with numba_threads(2):
        perm = np.random.default_rng(5).permutation(len(P))
        two = run_batch(FULL, P[perm], Y0[perm], H[perm], **kw)
    assert one.features[perm].tobytes() == two.features.tobytes()


@pytest.mark.parametrize("point, ic", [((10.0, 10.0, 1.0, 5.0), "walker"),
                                       ((8.0, 15.0, 1.0, 5.0), "custom"),
                                       ((10.0, 10.0, 0.0, 5.0), "walker")])
def test_displacement_checkpoints_match_scipy(point, ic):
    """x(t_k) - x(0) at the octave-spaced checkpoints (ensemble MSD), against DOP853 at 1e-12;
    the free walker (A = 0) also against its closed form x0 + sqrt(r-1) t."""
    params = Params(*point)
    ic = InitialCondition("custom", x0=0.3, X0=1.0) if ic == "custom" else InitialCondition(ic)
    y0 = FULL.initial_state(params, ic)
    t_end = 64.0
    times = np.array(L.checkpoint_times(t_end))
    assert times[-1] == t_end and np.allclose(times[1:] / times[:-1], 2.0)
    _, _, feats = run_kernel(params, y0, t_end, 1e-10, 1e-12,
                             max_step_for(FULL, params, y0, t_end, resolve_settings("reference")),
                             dt_out=t_end)
    got = feats[L.DISPLACEMENT:L.DISPLACEMENT + L.N_CHECKPOINTS]
    ref = scipy_reference(FULL, params, y0, np.concatenate([[0.0], times]))[1:, 0] - y0[0]
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - ref)) < 1e-7 * max(1.0, np.max(np.abs(ref)))
    if params.A == 0.0:
        assert np.allclose(got, math.sqrt(params.r - 1.0) * times, rtol=1e-9, atol=1e-9)
