"""The lane kernel (solvers/lanes.py) against the scalar kernel (solvers/dopri5.py).

Both evaluate the same expressions in the same order (the stage helpers, the controller and
the model's strided equations are shared, there is no fastmath), so a trajectory must come out
bitwise the same from either, whatever the lane count, block size, thread count or order of the
points. The 32 x 32 classification check of issue 5 is the same statement on classes.
"""

from __future__ import annotations

import re

import numba
import numpy as np
import pytest

from pilotwave.analysis.evaluate import RunConfig, exit_tolerance, features_from_batch, prepare
from pilotwave.analysis.periodicity import wavelength_of
from pilotwave.model import Params, get_model
from pilotwave.model.multimode import multimode_model
from pilotwave.simulation import DEFAULT_RING, run_batch
from pilotwave.solvers import layout as L
from pilotwave.solvers import lanes as LN
from pilotwave.solvers.batch import integrate_batch
from pilotwave.solvers.dopri5 import dim_token
from pilotwave.solvers.options import options
from pilotwave.solvers.presets import resolve_settings


def _grid(model, n=6):
    A, B = np.meshgrid(np.linspace(0.05, 2.0, n), np.linspace(0.2, 9.0, n), indexing="ij")
    A, B = A.ravel(), B.ravel()
    P = np.stack([np.full_like(A, 10.0), np.full_like(A, 10.0), A, B], 1)
    Y = np.zeros((A.size, model.dim))
    Y[:, 0] = np.pi / B
    Y[::5, 1] = 0.3         # some moving starts, so that not every lane starts at rest
    return P, Y, B


def _run(model, P, Y, B, *, kernel, lyapunov, exit_tol, lanes=LN.LANES, block=None,
         t_end=300.0, preset="default", order=None):
    s = resolve_settings(preset)
    order = np.arange(len(B)) if order is None else order
    F = np.zeros((len(B), L.N_FEATURES))
    R = np.full((len(B), 16, model.dim + 1), np.nan)
    Yk = Y[order].copy()
    integrate_batch(model.rhs, model.jvp, Yk, P[order].copy(), np.full(len(B), 0.1 * t_end),
                    options(t_end, 0.5 * t_end, s.rtol, s.atol, 0.1, 10**7, exit_tol, lyapunov),
                    F, R, 2 * np.pi / B[order], kernel=kernel, lanes=lanes, block=block)
    inv = np.argsort(order)
    return F[inv], R[inv], Yk[inv]


def _assert_same(a, b):
    for x, y, name in zip(a, b, ("features", "rings", "final states")):
        np.testing.assert_array_equal(x, y, err_msg=name)


@pytest.mark.parametrize("model_name", ["full", "lowmemory"])
@pytest.mark.parametrize("lyapunov,exit_tol", [(True, 0.0), (False, 0.0), (True, 1e-4)])
def test_lanes_bitwise_equal_to_scalar(model_name, lyapunov, exit_tol):
    model = get_model(model_name)
    P, Y, B = _grid(model)
    scalar = _run(model, P, Y, B, kernel="scalar", lyapunov=lyapunov, exit_tol=exit_tol)
    lanes = _run(model, P, Y, B, kernel="lanes", lyapunov=lyapunov, exit_tol=exit_tol)
    _assert_same(scalar, lanes)
    F = scalar[0]
    assert np.all(F[:, L.STATUS] == 0) and np.all(F[:, L.STEPS_ACCEPTED] > 100)
    if lyapunov and not exit_tol:
        assert np.all(np.isfinite(F[:, L.LYAPUNOV]))
    if exit_tol:    # the early exit did stop some trajectories (so that path is compared too)
        assert np.any(F[:, L.T_FINAL] < 300.0)


def test_lanes_independent_of_width_block_threads_and_order():
    model = get_model("full")
    P, Y, B = _grid(model, 7)
    ref = _run(model, P, Y, B, kernel="lanes", lyapunov=True, exit_tol=0.0)
    perm = np.random.default_rng(3).permutation(len(B))
    # (each lane count is a kernel of its own: about 70 s to compile, so two of them here)
    for lanes, block in ((4, 5), (16, 1000), (16, 16)):
        _assert_same(ref, _run(model, P, Y, B, kernel="lanes", lyapunov=True, exit_tol=0.0,
                               lanes=lanes, block=block, order=perm))
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _run(model, P, Y, B, kernel="lanes", lyapunov=True, exit_tol=0.0, block=8)
    finally:
        numba.set_num_threads(threads)
    _assert_same(ref, one)


def test_lanes_tight_tolerance_and_failures_match_scalar():
    """At the reference tolerance, and for rows that end in a failure status (a step budget
    too small, a non-finite start), the lanes report what the scalar kernel reports."""
    model = get_model("full")
    P, Y, B = _grid(model, 4)
    for preset in ("reference",):
        _assert_same(_run(model, P, Y, B, kernel="scalar", lyapunov=True, exit_tol=0.0,
                          preset=preset, t_end=100.0),
                     _run(model, P, Y, B, kernel="lanes", lyapunov=True, exit_tol=0.0,
                          preset=preset, t_end=100.0))
    s = resolve_settings("default")
    Y[3, 1] = np.inf
    out = {}
    for kernel in ("scalar", "lanes", "rows"):   # rows: what "auto" runs for < 16 rows
        F = np.zeros((len(B), L.N_FEATURES))
        R = np.full((len(B), 4, 5), np.nan)
        Yk = Y.copy()
        integrate_batch(model.rhs, model.jvp, Yk, P, np.full(len(B), 10.0),
                        options(100.0, 50.0, s.rtol, s.atol, 0.1, 500, 0.0, True), F, R,
                        kernel=kernel)
        out[kernel] = (F, R, Yk)
    _assert_same(out["scalar"], out["lanes"])
    _assert_same(out["scalar"], out["rows"])
    status = out["lanes"][0][:, L.STATUS]
    rest = np.delete(status, 3)
    assert status[3] == L.STATUS_NONFINITE
    assert set(rest) <= {L.STATUS_OK, L.STATUS_MAX_STEPS} and np.sum(rest == L.STATUS_MAX_STEPS) > 8


def test_lanes_classify_a_32x32_grid_as_the_scalar_kernel():
    """Issue 5's check: the (A, B) grid at sigma = r = 10 from rest, paper settings (t_end 2000,
    features and Lyapunov exponent): every class, flag and exponent the same."""
    A, B = np.meshgrid(np.linspace(0.05, 2.0, 32), np.linspace(0.1, 10.0, 32), indexing="ij")
    config = RunConfig()
    model, P, Y0, H, cols = prepare({"A": A.ravel(), "B": B.ravel(), "sigma": 10.0, "r": 10.0},
                                    config)
    out = {}
    for kernel in ("scalar", "lanes"):
        res = run_batch(model, P, Y0, H, t_end=config.t_end, t_window=config.t_window,
                        settings=config.settings, dt_out=config.dt_out, lyapunov=True,
                        ring_size=DEFAULT_RING, exit_tol=exit_tolerance(config),
                        wavelengths=wavelength_of(cols["B"]), kernel=kernel)
        out[kernel] = features_from_batch(res, cols["B"], config, model.dim)
    differ = np.flatnonzero(out["scalar"]["behavior"] != out["lanes"]["behavior"])
    assert differ.size == 0, [(A.ravel()[i], B.ravel()[i]) for i in differ]
    for name in ("flags", "lyapunov", "mean_velocity", "period", "steps_accepted"):
        np.testing.assert_array_equal(out["scalar"][name], out["lanes"][name], err_msg=name)
    assert len(np.unique(out["lanes"]["behavior"])) >= 3      # the grid is not trivial


def test_lane_loops_are_vectorised():
    """The generated code of the lane kernel: packed double-precision arithmetic (the lane loops
    vectorised) and no call to libm's sin (the equations' sine is inlined). Guards against the
    regressions measured while building it (a model function left as a call)."""
    model = get_model("full")
    N = 20
    Y = np.zeros((N, 4))
    Y[:, 0] = 1.0
    P = np.tile([10.0, 10.0, 1.0, 5.0], (N, 1))
    F = np.zeros((N, L.N_FEATURES))
    R = np.full((N, 4, 5), np.nan)
    args = (model.rhs, model.jvp, Y, P, np.full(N, 1.0),
            options(5.0, 2.5, 1e-3, 1e-6, 0.1, 10**6, 0.0, True), F, R, np.full(N, np.inf), 0,
            N, 1, dim_token(4), LN.lane_token(16), LN.model_token(LN.lane_kind(model.rhs)))
    # a fresh, uncached compile of the same code: a kernel loaded from numba's disk cache has
    # no assembly to inspect (the test must not depend on what earlier runs cached)
    block = numba.njit(error_model="numpy")(LN.integrate_block.py_func)
    block(*args)
    asm = block.inspect_asm(block.signatures[0])
    packed = len(re.findall(r"\bv\w+pd\s[^\n]*[yz]mm", asm))
    assert packed > 500, packed
    # the equations' sine in vector form: stages 2-7 evaluate rhs and jvp, 12 reductions of 17
    # FMAs each (220 packed FMAs measured with numba's IR inlining and with LLVM's, 2026-12-17)
    packed_fma = len(re.findall(r"\bvfn?m(?:add|sub)\w*pd\s[^\n]*[yz]mm", asm))
    assert packed_fma >= 12 * 17, packed_fma
    assert not re.search(r"\bsin\b", asm)
    # the tangent's renormalisation in vector form (its square root; it ran scalar until its
    # component loops were unrolled by hand, lanes._norm2)
    assert re.search(r"\bv?sqrtpd\b", asm)
    assert LN.lane_kind(get_model("full").rhs) == 1 and LN.lane_kind(get_model("lowmemory").rhs) == 2


def test_kernel_choice_errors():
    model = multimode_model("sin")
    Y = np.zeros((2, model.dim))
    P = np.tile(model.pack(Params(A=1.0, B=2.0, sigma=10.0, r=10.0)), (2, 1))
    F = np.zeros((2, L.N_FEATURES))
    R = np.full((2, 4, model.dim + 1), np.nan)
    OPTS = options(1.0, 0.5, 1e-3, 1e-6, 0.1, 1000)
    with pytest.raises(ValueError, match="LANE_MODELS"):
        integrate_batch(model.rhs, model.jvp, Y, P, np.ones(2), OPTS, F, R, kernel="lanes")
    with pytest.raises(ValueError, match="kernel"):
        integrate_batch(model.rhs, model.jvp, Y, P, np.ones(2), OPTS, F, R, kernel="simd")
    with pytest.raises(TypeError, match="KernelOptions"):
        integrate_batch(model.rhs, model.jvp, Y, P, np.ones(2), tuple(OPTS), F, R)
    with pytest.raises(ValueError, match="lanes"):
        LN.lane_token(0)


def test_lane_extremum_pretest_is_the_root_search_of_the_scalar_code():
    """``features.slope_has_roots`` (the lane kernel's test of whether a step holds an extremum
    of X, so needs the scalar ``record_events``) must say True exactly when ``slope_roots``
    finds a root: a False where a root exists would drop an extremum from the lane kernel's
    features. Random continuous extensions of every scale, with the slope's zeros placed on and
    near the sub-interval ends and coefficients down to round-off, on the whole step and on
    the part before the window."""
    from pilotwave.solvers import features as FT

    @numba.njit
    def both(R, lo, hi):
        roots = np.empty(6)
        signs = np.empty(6)
        out = np.empty((R.shape[0], 2), np.int64)
        for k in range(R.shape[0]):
            r = R[k]
            out[k, 0] = FT.slope_roots(r, lo[k], hi[k], roots, signs, 0, True)
            out[k, 1] = FT.slope_has_roots(r[1, 1], r[2, 1], r[3, 1], r[4, 1], lo[k], hi[k])
        return out

    rng = np.random.default_rng(7)
    m = 200_000
    R = rng.standard_normal((m, 5, 4)) * 10.0 ** rng.uniform(-17, 2, (m, 1, 1))
    # slopes that vanish at a sampled point (theta = 1/3, 2/3, 1) or at the start: exact zeros
    # of the sign test, the cases where "<=" and "<" differ
    zero_at = rng.choice([0.0, 1 / 3, 2 / 3, 1.0], m)
    tweak = rng.random(m) < 0.3
    th = zero_at[tweak]
    r = R[tweak]
    r[:, 1, 1] -= (r[:, 1, 1] + r[:, 2, 1] * (1 - 2 * th) + r[:, 3, 1] * th * (2 - 3 * th)
                   + r[:, 4, 1] * th * (2 - 6 * th + 4 * th * th))
    R[tweak] = r
    R[rng.random(m) < 0.05, 3:, 1] = 0.0        # quadratic and linear slopes
    lo = np.zeros(m)
    hi = np.where(rng.random(m) < 0.5, 1.0, rng.random(m))
    out = both(R, lo, hi)
    found = out[:, 0] > 0
    assert found.mean() > 0.2 and (~found).mean() > 0.2      # both outcomes are exercised
    np.testing.assert_array_equal(out[:, 1] != 0, found)


def test_extrema_of_X_are_the_roots_of_the_slope_polynomial():
    """``features.slope_roots`` against numpy's roots of the same cubic (the slope of the
    continuous extension, in theta): every root that numpy finds in [0, 1] with a sign change
    is found to 1e-12 (well-separated roots), inside its sub-interval, with the slope's sign
    before it; with ``minima`` False the maxima are the same bits and the minima NaN. (The
    refinement stops after a Newton step below 1e-15 even where rounding puts that step just
    outside the bracket, clipped to the bracket: hence the sub-interval check.)"""
    from pilotwave.solvers import features as FT

    @numba.njit
    def search(R, minima):
        roots = np.empty((R.shape[0], 3))
        signs = np.empty((R.shape[0], 3))
        cnt = np.empty(R.shape[0], np.int64)
        rr = np.empty(6)
        ss = np.empty(6)
        for k in range(R.shape[0]):
            cnt[k] = FT.slope_roots(R[k], 0.0, 1.0, rr, ss, 0, minima)
            for q in range(cnt[k]):
                roots[k, q] = rr[q]
                signs[k, q] = ss[q]
        return cnt, roots, signs

    rng = np.random.default_rng(11)
    m = 20_000
    R = np.zeros((m, 5, 4))
    # slopes with prescribed roots: s(th) = c (th - a)(th - b)(th - e), as the coefficients
    # r1..r4 of ``features.slope_at`` (c0 = r1 + r2, c1 = 2 (r3 + r4 - r2), c2 = -3 r3 - 6 r4,
    # c3 = 4 r4), at scales from 1e-6 to 1e2
    z = np.sort(rng.uniform(-0.5, 1.5, (m, 3)), axis=1)
    c = rng.choice([-1.0, 1.0], m) * 10.0 ** rng.uniform(-6, 2, m)
    c3 = c
    c2 = -c * z.sum(1)
    c1 = c * (z[:, 0] * z[:, 1] + z[:, 0] * z[:, 2] + z[:, 1] * z[:, 2])
    c0 = -c * z.prod(1)
    r4 = c3 / 4
    r3 = -(c2 + 6 * r4) / 3
    r2 = r3 + r4 - c1 / 2
    r1 = c0 - r2
    R[:, 1, 1], R[:, 2, 1], R[:, 3, 1], R[:, 4, 1] = r1, r2, r3, r4
    cnt, roots, signs = search(R, True)
    cnt_max, roots_max, _ = search(R, False)
    np.testing.assert_array_equal(cnt, cnt_max)
    checked = 0
    for k in range(m):
        want = [a for a in z[k] if 0.0 < a < 1.0]
        # the search tests the slope's sign at the ends of three sub-intervals: two roots in
        # one of them, or a root within 1e-3 of an end, are beyond its resolution
        thirds = np.floor(np.array(want) * 3.0)
        ends = np.abs(np.subtract.outer(want, [0.0, 1 / 3, 2 / 3, 1.0]))
        if len(want) and (len(set(thirds)) < len(want) or ends.min() < 1e-3):
            continue
        assert cnt[k] == len(want), (k, want, roots[k, :cnt[k]])
        for q in range(cnt[k]):
            th = roots[k, q]
            assert abs(th - want[q]) < 1e-12, (k, th, want[q])
            assert 0.0 <= th <= 1.0 and np.floor(th * 3.0) == thirds[q], (k, th, want)
            s_before = np.polyval([c3[k], c2[k], c1[k], c0[k]], th - 1e-6)
            assert np.sign(signs[k, q]) == np.sign(s_before)
            if signs[k, q] > 0:
                assert roots_max[k, q] == th
            else:
                assert np.isnan(roots_max[k, q])
            checked += 1
    assert checked > 0.5 * m
