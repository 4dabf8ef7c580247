"""What the Dormand-Prince kernels record while they integrate: window features, maxima of X,
displacement checkpoints, the early exit's period test and the Lyapunov sums.

Both kernels (one trajectory, ``dopri5.integrate_kernel``, and SIMD lanes, ``lanes``) call the
same functions here, so every feature is computed by one piece of code:

* ``features_start`` sets up a trajectory's accumulator ``acc`` (a float64 vector, indices
  ``ACC_*`` below: running extrema, sums, counters and the early exit's state) and takes the
  sample at t = 0;
* ``record_step`` takes one accepted step, given the continuous extension ``rc`` (5 x n
  coefficients) of the state on [t, t_new]: uniform samples (``record_samples``), then
  displacement checkpoints, the window start, step-end and interior extrema of X, the ring of
  maxima and the period test of the early exit (``record_events``); it returns True when the
  trajectory has settled and may stop. The lane kernel runs the pointwise parts of both
  (``take_sample``, ``step_end_extrema``, and ``needs_events``, which says when a step needs
  ``record_events`` at all) across its lanes;
* ``tangent_growth`` is the Lyapunov bookkeeping of a step (pointwise, so the lane kernel
  evaluates it across lanes);
* ``features_finish`` writes the feature vector (``layout``), completing the window from the
  periodic orbit after an early exit.

The step sequence never depends on anything here.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import layout as L
from ..numerics.explog import log
from ..numerics.jit import inlined

# Rows of the accumulator acc[:, a] (integers are stored exactly as float64; the lane kernel keeps
# it in rows of its buffer, so acc[c, l] for lanes l = 0..L-1 is contiguous).
ACC_I_OUT = 0          # next uniform sample index
ACC_N_GRID = 1         # number of uniform samples on [0, t_end]
ACC_I_CK = 2           # next displacement checkpoint, at time ACC_T_CK
ACC_T_CK = 3
ACC_X_START = 4        # x(0)
ACC_X_W = 5            # x(t_window)
ACC_XMIN = 6           # window extrema of x and X
ACC_XMAX = 7
ACC_VMIN = 8
ACC_VMAX = 9
ACC_EARLY = 10         # max |X| on the first and second halves of the window
ACC_LATE = 11
ACC_N_MAX = 12         # maxima of X on the window
ACC_SUM_RUN = 13       # sums and counts of the uniform samples of X (run and window)
ACC_CNT_RUN = 14
ACC_SUM_WIN = 15
ACC_CNT_WIN = 16
ACC_ND = 17            # early exit: maxima pushed into the detection ring
ACC_ND_BIG = 18        # index of the last of them with |X| >= EXIT_MIN_AMPLITUDE
ACC_CONFIRMING = 19    # a period was found; one more is integrated for its extrema
ACC_EXITED = 20
ACC_C_T = 21           # the orbit's period, x shift per period, maxima per period, end time
ACC_C_SHIFT = 22
ACC_C_P = 23
ACC_C_END = 24
ACC_C_VMIN = 25        # extrema of X and of x - v t over the confirmation period
ACC_C_VMAX = 26
ACC_C_XMIN = 27
ACC_C_XMAX = 28
ACC_LYAP_SUM = 29      # sum of log growth of the tangent vector on the window, and its span
ACC_LYAP_TIME = 30
ACC_TANGENT_OK = 31    # 0 once the tangent vector stopped being finite (no exponent)
N_ACC = 32

@inlined
def dense_at(c0, c1, c2, c3, c4, th):
    """The continuous extension with coefficients c0..c4 (one component) at theta in [0, 1]."""
    th1 = 1.0 - th
    return c0 + th * (c1 + th1 * (c2 + th * (c3 + th1 * c4)))


@inlined
def dense_value(r, th, i):
    """Component ``i`` of the continuous extension ``r`` (5 x n) at theta in [0, 1]."""
    return dense_at(r[0, i], r[1, i], r[2, i], r[3, i], r[4, i], th)


@inlined
def slope_at(r1, r2, r3, r4, th):
    """d/dtheta of the continuous extension with coefficients r0..r4 (one component)."""
    return (r1 + r2 * (1.0 - 2.0 * th) + r3 * th * (2.0 - 3.0 * th)
            + r4 * th * (2.0 - 6.0 * th + 4.0 * th * th))


@inlined
def dense_slope(r, th, i):
    """d/dtheta of component ``i`` of the continuous extension (times h: h * dy/dt)."""
    return slope_at(r[1, i], r[2, i], r[3, i], r[4, i], th)


@inlined
def dense_curvature(r, th, i):
    return (-2.0 * r[2, i] + r[3, i] * (2.0 - 6.0 * th)
            + r[4, i] * (2.0 - 12.0 * th + 12.0 * th * th))


@inlined
def slope_may_vanish_at(r1, r2, r3, r4):
    """False when the slope of a component with continuous-extension coefficients r0..r4
    provably keeps one sign on theta in [0, 1].

    The slope is c0 + c1 th + c2 th^2 + c3 th^3 with c0 = r1 + r2, c1 = 2 (r3 + r4 - r2),
    c2 = -3 r3 - 6 r4, c3 = 4 r4, so |slope(th) - c0| <= |c1| + |c2| + |c3| on [0, 1]. The
    margin 1e-12 (|r1| + ... + |r4|) covers the rounding of evaluating the slope (a few ulps of
    those magnitudes), so when this returns False the sign test below cannot find a sign
    change either: skipping it never changes the result.
    """
    bound = (abs(2.0 * (r3 + r4 - r2)) + abs(3.0 * r3 + 6.0 * r4) + abs(4.0 * r4)
             + 1e-12 * (abs(r1) + abs(r2) + abs(r3) + abs(r4)))
    return not abs(r1 + r2) > bound


@inlined
def slope_may_vanish(r, i):
    """``slope_may_vanish_at`` of component ``i`` of the continuous extension ``r``."""
    return slope_may_vanish_at(r[1, i], r[2, i], r[3, i], r[4, i])


@nb.njit(cache=True, error_model="numpy")
def slope_root(r, lo, hi, i):
    """Root of the slope of component ``i`` in [lo, hi] (given a sign change there): Newton's
    method, kept inside the bracket by bisection.

    A Newton step below 1e-15 ends it before the bracket is checked, and the root is clipped to
    the bracket: so close to the root the slope is round-off of either sign, and a tiny step
    that rounding put outside the bracket used to send the iteration back to the bracket's
    midpoint, again and again (on the explorer's map ~15 iterations per root instead of 5;
    benchmarks/RESULTS.md, "Extrema of X in five Newton steps")."""
    flo = dense_slope(r, lo, i)
    th = 0.5 * (lo + hi)
    for _ in range(60):
        f = dense_slope(r, th, i)
        if f == 0.0:
            return th
        if (f > 0.0) == (flo > 0.0):
            lo, flo = th, f
        else:
            hi = th
        d = dense_curvature(r, th, i)
        nxt = th - f / d if d != 0.0 else 0.5 * (lo + hi)
        if abs(nxt - th) <= 1e-15:
            return min(hi, max(lo, nxt))
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        th = nxt
    return th


@inlined
def changes_sign(sa, sb):
    """Whether the slope changes sign from ``sa`` to ``sb`` (the test of ``slope_roots``)."""
    return ((sa > 0.0) & (sb <= 0.0)) | ((sa < 0.0) & (sb >= 0.0))


@inlined
def slope_has_roots(r1, r2, r3, r4, lo, hi):
    """Whether ``slope_roots`` on [lo, hi] finds a root, for X's coefficients r1..r4: its
    pre-test and its sign tests, expression for expression, without refining (pointwise and
    branch-free, so the lane kernel evaluates it across lanes)."""
    may = slope_may_vanish_at(r1, r2, r3, r4)
    sa = slope_at(r1, r2, r3, r4, lo)
    found = False
    for q in range(1, 4):
        sb = slope_at(r1, r2, r3, r4, lo + (hi - lo) * q / 3.0)
        found = found | changes_sign(sa, sb)
        sa = sb
    return may & found


@inlined
def slope_roots(r, lo, hi, roots, signs, o, minima):
    """Roots of the slope of X (component 1) on [lo, hi]: sign changes on three
    sub-intervals, each refined by ``slope_root``; ``signs`` holds the slope's sign before the
    root (> 0: a maximum); they are written from index ``o`` on. With ``minima`` False a
    minimum is found but not refined (its root is NaN: a caller that needs only the maxima
    saves half the Newton iterations). Returns how many were found (0 to 3)."""
    cnt = 0
    a = lo
    sa = dense_slope(r, a, 1)
    for q in range(1, 4 if slope_may_vanish(r, 1) else 1):
        b = lo + (hi - lo) * q / 3.0
        sb = dense_slope(r, b, 1)
        if changes_sign(sa, sb):
            roots[o + cnt] = slope_root(r, a, b, 1) if minima or sa > 0.0 else np.nan
            signs[o + cnt] = sa
            cnt += 1
        a = b
        sa = sb
    return cnt


# Early exit (``exit_tol`` > 0): the last EXIT_RING maxima of X over the whole run are tested
# for a period p <= EXIT_MAX_PERIOD (so at least EXIT_RING / p - 1 >= 5 returns agree), from
# EXIT_FROM * t_window on.
EXIT_RING = 64
EXIT_MAX_PERIOD = 10
EXIT_FROM = 0.5
# No exit unless the maxima of X reach this: a trajectory still parked on a weakly unstable
# trough oscillates at round-off amplitude, and relative to max(1, |X|) such oscillations look
# periodic long before they grow (every unsteady orbit of this system has |X| ~ 0.1 or more).
EXIT_MIN_AMPLITUDE = 0.1


@inlined
def returns_close(new, old, tol):
    """The early exit's return test of one component: ``new`` within ``tol`` of ``old``,
    relative to max(1, |old|) (the one expression of ``last_return_close`` and
    ``any_maximum_returns``, so that the second is exactly the first's first test)."""
    return abs(new - old) < tol * max(1.0, abs(old))


@inlined
def last_return_close(DR, d, nd, p, tol):
    """True when the newest maximum's state (components other than x) in the detection ring
    ``DR[d]`` is within ``tol`` of the one p maxima before it: a necessary condition of
    ``settled_period``, at O(n) cost."""
    a = (nd - 1 - p) % EXIT_RING      # (DR.shape[1]; a constant, so no division)
    b = (nd - 1) % EXIT_RING
    for c in range(2, DR.shape[2]):
        if not returns_close(DR[d, b, c], DR[d, a, c], tol):
            return False
    return True


@inlined
def any_maximum_returns(DR, d, nd, tol):
    """Whether the newest maximum of X in the detection ring ``DR[d]`` is within ``tol`` of
    one of the EXIT_MAX_PERIOD before it: ``last_return_close``'s first test for every period
    at once, branch-free (a chaotic orbit, whose maxima do not return, costs no more)."""
    vb = DR[d, (nd - 1) % EXIT_RING, 2]
    n_close = 0
    for p in range(1, EXIT_MAX_PERIOD + 1):
        n_close += 1 if returns_close(vb, DR[d, (nd - 1 - p) % EXIT_RING, 2], tol) else 0
    return n_close > 0


@nb.njit(cache=True, error_model="numpy")
def settled_period(DR, dd, nd, p, wavelength):
    """Largest relative return distance of the last EXIT_RING maxima (rows (t, x, X, ...) of
    the circular detection ring ``DR[dd]``, ``nd`` pushed so far) at period p: the state
    components other than x against max(1, |component|), the return time of every pair against
    their mean, and (half of) each x shift's distance from a whole number of potential
    wavelengths (when ``wavelength`` is finite: a periodic orbit of the lattice moves by whole
    wavelengths, a quasi-periodic one drifting against it does not) or else from the mean
    shift. Returns (distance, mean period, mean x shift)."""
    K = EXIT_RING        # DR.shape[1] (a constant: no division in the loops below)
    w = DR.shape[2]
    start = nd % K
    m = K - p
    T = 0.0
    shift = 0.0
    for i in range(m):
        a = (start + i) % K
        b = (start + i + p) % K
        T += DR[dd, b, 0] - DR[dd, a, 0]
        shift += DR[dd, b, 1] - DR[dd, a, 1]
    T /= m
    shift /= m
    dist = 0.0
    for i in range(m):
        a = (start + i) % K
        b = (start + i + p) % K
        for c in range(2, w):
            dist = max(dist, abs(DR[dd, b, c] - DR[dd, a, c]) / max(1.0, abs(DR[dd, a, c])))
        # x carries the integrator's error relative to |x| (large for runaway walkers): every
        # shift is held to 2x the tolerance (a fifth of the classifier's return tolerance), as
        # whole wavelengths when the potential is periodic (the classifier's own measure)
        dx = DR[dd, b, 1] - DR[dd, a, 1]
        if math.isfinite(wavelength):
            d = dx / wavelength
            dist = max(dist, 0.5 * abs(d - round(d)))
        else:
            dist = max(dist, 0.5 * abs(dx - shift) / max(1.0, abs(shift)))
        dist = max(dist, abs((DR[dd, b, 0] - DR[dd, a, 0]) - T) / T)
    return dist, T, shift



@nb.njit(cache=True, error_model="numpy")
def complete_periodic(ts, t_end, t_window, t_half, x_s, T, shift, p, c_vmin, c_vmax, c_xmin,
                      c_xmax, x_w, xmin, xmax, vmin, vmax, max_abs_early, max_abs_late, n_max,
                      sum_win, cnt_win, sum_run, cnt_run, n_rest, dt_out, i_out):
    """Window features of a run stopped at ``ts`` on a periodic orbit, completed up to t_end.

    The orbit: period T, x shift per period ``shift`` (velocity v = shift/T), p maxima per
    period, extrema of X (c_vmin, c_vmax) and of x - v t (c_xmin, c_xmax) over its last period.
    The part of the window after ``ts`` gets those extrema (x moved on by v), v as the mean of
    X at every remaining sample, and p maxima per period.
    """
    v = shift / T
    pabs = max(abs(c_vmin), abs(c_vmax))
    if ts <= t_window:       # none of the window was integrated
        x_w = x_s + v * (t_window - ts)
        xmin = c_xmin + min(v * t_window, v * t_end)
        xmax = c_xmax + max(v * t_window, v * t_end)
        vmin = c_vmin
        vmax = c_vmax
        max_abs_early = pabs if t_window < t_half else 0.0
        max_abs_late = pabs
        n_max = int(round(p * (t_end - t_window) / T))
    else:
        xmin = min(xmin, c_xmin + min(v * ts, v * t_end))
        xmax = max(xmax, c_xmax + max(v * ts, v * t_end))
        vmin = min(vmin, c_vmin)
        vmax = max(vmax, c_vmax)
        if ts < t_half:
            max_abs_early = max(max_abs_early, pabs)
        max_abs_late = max(max_abs_late, pabs)
        n_max = n_max + int(round(p * (t_end - ts) / T))
    for k in range(n_rest):
        if (i_out + k) * dt_out >= t_window:
            sum_win += v
            cnt_win += 1
        sum_run += v
        cnt_run += 1
    return (x_w, xmin, xmax, vmin, vmax, max_abs_early, max_abs_late, n_max, sum_win,
            cnt_win, sum_run, cnt_run)


@nb.njit(cache=True, error_model="numpy")
def fill_ring(RINGS, j, n_max, DR, d, nd):
    """The window ring ``RINGS[j]``, as the period test reads it for ``n_max`` maxima, from the
    last maxima of the detection ring ``DR[d]`` (the periodic orbit's)."""
    K = RINGS.shape[1]
    KD = DR.shape[1]
    M = min(K, KD, nd, n_max)
    RINGS[j, :, :] = np.nan
    for i in range(M):
        src = (nd - M + i) % KD
        dst = (n_max - M + i) % K
        for c in range(RINGS.shape[2]):
            RINGS[j, dst, c] = DR[d, src, c]



@nb.njit(cache=True, error_model="numpy")
def features_start(acc, a, FEATS, j, RINGS, samples, y, opts):
    """Reset the accumulator ``acc[:, a]`` (rows ``ACC_*``, one column per trajectory in
    flight), the feature vector ``FEATS[j]`` and the ring of maxima
    ``RINGS[j]`` of a trajectory starting at ``y`` (t = 0), and take the sample at t = 0 (into
    ``samples`` when it has rows); ``opts`` is the ``options.KernelOptions`` record. (Rows are
    addressed by index, not passed as views: a view costs two atomic reference-count updates,
    which add up at one call per step.)"""
    t_end = opts.t_end
    t_window = opts.t_window
    dt_out = opts.dt_out
    for c in range(FEATS.shape[1]):
        FEATS[j, c] = 0.0
    FEATS[j, L.LYAPUNOV] = np.nan
    for k in range(L.N_CHECKPOINTS):
        FEATS[j, L.DISPLACEMENT + k] = np.nan
    if RINGS.shape[1] > 0:
        RINGS[j, :, :] = np.nan
    for c in range(N_ACC):
        acc[c, a] = 0.0
    acc[ACC_T_CK, a] = math.ldexp(t_end, 1 - L.N_CHECKPOINTS)
    acc[ACC_X_START, a] = y[0]
    acc[ACC_X_W, a] = y[0]
    acc[ACC_XMIN, a] = np.inf
    acc[ACC_XMAX, a] = -np.inf
    acc[ACC_VMIN, a] = np.inf
    acc[ACC_VMAX, a] = -np.inf
    acc[ACC_ND_BIG, a] = -EXIT_RING
    acc[ACC_C_VMIN, a] = np.inf
    acc[ACC_C_VMAX, a] = -np.inf
    acc[ACC_C_XMIN, a] = np.inf
    acc[ACC_C_XMAX, a] = -np.inf
    acc[ACC_TANGENT_OK, a] = 1.0
    if t_window <= 0.0:
        acc[ACC_XMIN, a] = acc[ACC_XMAX, a] = y[0]
        acc[ACC_VMIN, a] = acc[ACC_VMAX, a] = y[1]
        acc[ACC_EARLY, a] = abs(y[1])
    n_grid = int(math.floor(t_end / dt_out * (1.0 + 1e-12))) + 1 if dt_out > 0.0 else 0
    acc[ACC_N_GRID, a] = n_grid
    if n_grid > 0:
        if samples.shape[0] > 0:
            for i in range(y.shape[0]):
                samples[0, i] = y[i]
        acc[ACC_SUM_RUN, a] += y[1]
        acc[ACC_CNT_RUN, a] += 1
        if t_window <= 0.0:
            acc[ACC_SUM_WIN, a] += y[1]
            acc[ACC_CNT_WIN, a] += 1
        acc[ACC_I_OUT, a] = 1


@inlined
def sample_theta(ts, t, h):
    """The step fraction of sample time ``ts`` in the step [t, t + h], clipped to [0, 1]."""
    th = (ts - t) / h
    th = 0.0 if th < 0.0 else th
    return 1.0 if th > 1.0 else th


@inlined
def sample_due(i_out, n_grid, dt_out, t_new):
    """Whether uniform sample ``i_out`` (of ``n_grid``) falls in the step ending at ``t_new``."""
    return (i_out < n_grid) & (not i_out * dt_out > t_new)


@inlined
def take_sample(ts, v, xs, t_window, sum_run, cnt_run, sum_win, cnt_win, xmin, xmax):
    """The sums and window extrema after the uniform sample (X, x) = (v, xs) at time ``ts``
    (pointwise: the lane kernel takes the samples of all its lanes with it, in lanes)."""
    win = ts >= t_window
    return (sum_run + v, cnt_run + 1.0, sum_win + v if win else sum_win,
            cnt_win + 1.0 if win else cnt_win, min(xmin, xs) if win else xmin,
            max(xmax, xs) if win else xmax)


@inlined
def record_samples(acc, a, rc, t, t_new, h, opts, samples):
    """The uniform samples in (t, t_new] of the accepted step [t, t + h] with continuous
    extension ``rc``: their sums and window extrema into ``acc[:, a]`` (and their states into
    ``samples`` when it has rows). The first part of ``record_step``."""
    n = rc.shape[1]
    n_out = samples.shape[0]
    n_grid = acc[ACC_N_GRID, a]
    i_out = acc[ACC_I_OUT, a]
    sum_run = acc[ACC_SUM_RUN, a]
    cnt_run = acc[ACC_CNT_RUN, a]
    sum_win = acc[ACC_SUM_WIN, a]
    cnt_win = acc[ACC_CNT_WIN, a]
    xmin = acc[ACC_XMIN, a]
    xmax = acc[ACC_XMAX, a]
    while sample_due(i_out, n_grid, opts.dt_out, t_new):
        ts = i_out * opts.dt_out
        th = sample_theta(ts, t, h)
        v = dense_value(rc, th, 1)
        xs = dense_value(rc, th, 0)
        if n_out > 0:
            for i in range(n):
                samples[int(i_out), i] = dense_value(rc, th, i)
        sum_run, cnt_run, sum_win, cnt_win, xmin, xmax = take_sample(
            ts, v, xs, opts.t_window, sum_run, cnt_run, sum_win, cnt_win, xmin, xmax)
        i_out += 1.0
    acc[ACC_I_OUT, a] = i_out
    acc[ACC_SUM_RUN, a] = sum_run
    acc[ACC_CNT_RUN, a] = cnt_run
    acc[ACC_SUM_WIN, a] = sum_win
    acc[ACC_CNT_WIN, a] = cnt_win
    acc[ACC_XMIN, a] = xmin
    acc[ACC_XMAX, a] = xmax


@inlined
def record_step(acc, DR, a, rc, z, ynew, t, t_new, h, last, opts, samples, FEATS, RINGS, j,
                roots, signs, wavelength):
    """Record the accepted step from (t, z) to (t_new, ynew) of length h, with continuous
    extension ``rc``, into the accumulator ``acc[:, a]``, the features ``FEATS[j]`` and the ring
    ``RINGS[j]``; ``opts`` is the ``options.KernelOptions`` record. ``DR[a]`` (EXIT_RING, n + 1)
    is the early exit's ring of maxima (DR with 0 rows: no early exit); ``roots``/``signs`` (6,)
    are scratch. Returns True when the early exit's confirmation period is complete (the
    trajectory may stop after this step). It is ``record_samples`` then ``record_events``."""
    record_samples(acc, a, rc, t, t_new, h, opts, samples)
    return record_events(acc, DR, a, rc, z, ynew, t, t_new, h, last, opts, FEATS, RINGS, j,
                         roots, signs, wavelength)


@inlined
def extremum_range(t, h, t_window):
    """The end (in step fractions, from 0) of the part of the step [t, t + h] that
    ``record_events`` searches for extrema of X when the window does not start inside it: all
    of it in the window, up to the window before it (the early exit's search)."""
    return 1.0 if not t < t_window else min(1.0, (t_window - t) / h)


@inlined
def needs_events(t_ck, i_ck, confirming, t, t_new, t_window, extremum, detect, v_start,
                 v_new):
    """Whether ``record_events`` of an accepted step [t, t_new] has more to do than
    ``step_end_extrema``: a displacement checkpoint (the next at ``t_ck``, index ``i_ck``), the
    window's start, an extremum of X inside the step (``extremum``: ``slope_has_roots`` on
    [0, ``extremum_range``]), or the early exit's search before the window (X = v_start, v_new
    at the step's ends) or its confirmation period (``confirming``; ``detect``: an early exit
    is on). Pointwise, so the lane kernel evaluates it across lanes; when it is False,
    ``step_end_extrema`` gives what ``record_events`` would, to the bit."""
    checkpoint = (t_ck <= t_new) & (i_ck < L.N_CHECKPOINTS)
    window = (t_new > t_window) & ((t < t_window) | extremum)
    amplitude = ((abs(v_start) >= 0.1 * EXIT_MIN_AMPLITUDE)
                 | (abs(v_new) >= 0.1 * EXIT_MIN_AMPLITUDE))
    search = detect & (confirming | ((t < t_window) & extremum & amplitude))
    return checkpoint | window | search


@inlined
def step_end_extrema(t_new, t_window, t_half, x_new, v_new, xmin, xmax, vmin, vmax, early,
                     late):
    """The window extrema after a step ending at (t_new, x_new, X = v_new) with nothing inside
    it (pointwise: ``record_events`` does this, and the lane kernel does it in lanes)."""
    if t_new > t_window:
        xmin = min(xmin, x_new)
        xmax = max(xmax, x_new)
        vmin = min(vmin, v_new)
        vmax = max(vmax, v_new)
        if t_new <= t_half:
            early = max(early, abs(v_new))
        else:
            late = max(late, abs(v_new))
    return xmin, xmax, vmin, vmax, early, late


@inlined
def record_events(acc, DR, a, rc, z, ynew, t, t_new, h, last, opts, FEATS, RINGS, j, roots,
                  signs, wavelength):
    """Everything of ``record_step`` after the samples: displacement checkpoints, the window
    start, step-end and interior extrema of X, the ring of maxima and the early exit."""
    t_end = opts.t_end
    t_window = opts.t_window
    n = z.shape[0]
    n_ring = RINGS.shape[1]
    t_half = t_window + 0.5 * (t_end - t_window)
    xmin = acc[ACC_XMIN, a]
    xmax = acc[ACC_XMAX, a]
    vmin = acc[ACC_VMIN, a]
    vmax = acc[ACC_VMAX, a]

    # displacement checkpoints in (t, t_new]
    i_ck = int(acc[ACC_I_CK, a])
    t_ck = acc[ACC_T_CK, a]
    while t_ck <= t_new and i_ck < L.N_CHECKPOINTS:
        th = min(1.0, max(0.0, (t_ck - t) / h))
        FEATS[j, L.DISPLACEMENT + i_ck] = dense_value(rc, th, 0) - acc[ACC_X_START, a]
        i_ck += 1
        t_ck *= 2.0         # exactly layout.checkpoint_time(i_ck, t_end)
    acc[ACC_I_CK, a] = i_ck
    acc[ACC_T_CK, a] = t_ck

    n_win = 0
    early = acc[ACC_EARLY, a]
    late = acc[ACC_LATE, a]
    if t_new > t_window:
        th0 = 0.0
        if t < t_window:
            # the window starts inside this step
            th0 = (t_window - t) / h
            x_w = dense_value(rc, th0, 0)
            acc[ACC_X_W, a] = x_w
            v0 = dense_value(rc, th0, 1)
            xmin = min(xmin, x_w)
            xmax = max(xmax, x_w)
            vmin = min(vmin, v0)
            vmax = max(vmax, v0)
            if t_window < t_half:
                early = max(early, abs(v0))
        xmin, xmax, vmin, vmax, early, late = step_end_extrema(
            t_new, t_window, t_half, ynew[0], ynew[1], xmin, xmax, vmin, vmax, early, late)
        # interior extrema of X: sign changes of the slope on 3 sub-intervals, skipped when
        # the slope cannot vanish on [0, 1] (see ``slope_may_vanish``)
        n_win = slope_roots(rc, th0, 1.0, roots, signs, 0, True)
        n_max = int(acc[ACC_N_MAX, a])
        for q in range(n_win):
            th = roots[q]
            v = dense_value(rc, th, 1)
            vmin = min(vmin, v)
            vmax = max(vmax, v)
            te = t + th * h
            if te <= t_half:
                early = max(early, abs(v))
            else:
                late = max(late, abs(v))
            if signs[q] > 0.0:      # a maximum
                if n_ring > 0:
                    row = n_max % n_ring
                    RINGS[j, row, 0] = te
                    for i in range(n):
                        RINGS[j, row, 1 + i] = dense_value(rc, th, i)
                n_max += 1
        acc[ACC_N_MAX, a] = n_max
    acc[ACC_XMIN, a] = xmin
    acc[ACC_XMAX, a] = xmax
    acc[ACC_VMIN, a] = vmin
    acc[ACC_VMAX, a] = vmax
    acc[ACC_EARLY, a] = early
    acc[ACC_LATE, a] = late
    if DR.shape[1] == 0:
        return False
    return detect_period(acc, DR, a, rc, z, ynew, t, t_new, h, last, t_window, roots, signs,
                         n_win, opts.exit_tol, wavelength)


@nb.njit(cache=True, error_model="numpy")
def detect_period(acc, DR, a, rc, z, ynew, t, t_new, h, last, t_window, roots, signs, n_win,
                  exit_tol, wavelength):
    """The early exit's part of ``record_step``: maxima of the whole run into the detection
    ring ``DR[a]`` (before the window searched here, in the window the ``n_win`` roots found by
    the caller), the period test on them and the confirmation period. Returns True when the
    confirmation period is complete."""
    n = z.shape[0]
    d = a
    n_pre = 0
    confirming = acc[ACC_CONFIRMING, a] != 0.0
    pre_end = extremum_range(t, h, t_window)
    # (a step that ends and starts with |X| far below the exit amplitude holds no maximum
    # that matters: a particle at rest costs no search). Before the window the minima matter
    # only while a period is confirmed: they are refined then, and not otherwise.
    if t < t_window and (abs(z[1]) >= 0.1 * EXIT_MIN_AMPLITUDE
                         or abs(ynew[1]) >= 0.1 * EXIT_MIN_AMPLITUDE):
        n_pre = slope_roots(rc, 0.0, pre_end, roots, signs, 3, confirming)
    minima = confirming
    nd = int(acc[ACC_ND, a])
    nd_big = int(acc[ACC_ND_BIG, a])
    for qq in range(n_pre + n_win):
        q = qq + 3 if qq < n_pre else qq - n_pre      # in time order
        if confirming and not minima and qq < n_pre:
            # a period was found at an earlier maximum of this step: its later minima count
            # (the maxima come out of the same refinement bit for bit)
            slope_roots(rc, 0.0, pre_end, roots, signs, 3, True)
            minima = True
        th = roots[q]
        v = dense_value(rc, th, 1)
        if confirming:
            acc[ACC_C_VMIN, a] = min(acc[ACC_C_VMIN, a], v)
            acc[ACC_C_VMAX, a] = max(acc[ACC_C_VMAX, a], v)
        if signs[q] > 0.0:
            row = nd % EXIT_RING
            te = t + th * h
            DR[d, row, 0] = te
            for i in range(n):
                DR[d, row, 1 + i] = dense_value(rc, th, i)
            if abs(DR[d, row, 2]) >= EXIT_MIN_AMPLITUDE:
                nd_big = nd
            nd += 1
            if nd - nd_big > EXIT_RING:
                pass        # no maximum of the ring reaches EXIT_MIN_AMPLITUDE: no test
            elif confirming:  # every maximum of the confirmation period must agree too
                dist, T_p, s_p = settled_period(DR, d, nd, int(acc[ACC_C_P, a]), wavelength)
                if not dist < exit_tol:
                    confirming = False
                    acc[ACC_C_VMIN, a] = acc[ACC_C_XMIN, a] = np.inf
                    acc[ACC_C_VMAX, a] = acc[ACC_C_XMAX, a] = -np.inf
            elif nd >= EXIT_RING and te >= EXIT_FROM * t_window and any_maximum_returns(
                    DR, d, nd, exit_tol):
                for pp in range(1, EXIT_MAX_PERIOD + 1):
                    if not last_return_close(DR, d, nd, pp, exit_tol):
                        continue    # the cheap test first: chaotic orbits stop here
                    dist, T_p, s_p = settled_period(DR, d, nd, pp, wavelength)
                    if dist < exit_tol:
                        confirming = True
                        acc[ACC_C_T, a] = T_p
                        acc[ACC_C_SHIFT, a] = s_p
                        acc[ACC_C_P, a] = pp
                        acc[ACC_C_END, a] = te + T_p
                        for k in range(pp):   # the orbit's maxima of X
                            acc[ACC_C_VMAX, a] = max(acc[ACC_C_VMAX, a],
                                                  DR[d, (nd - 1 - k) % EXIT_RING, 2])
                        break
    acc[ACC_ND, a] = nd
    acc[ACC_ND_BIG, a] = nd_big
    acc[ACC_CONFIRMING, a] = 1.0 if confirming else 0.0
    if confirming:
        xt = ynew[0] - (acc[ACC_C_SHIFT, a] / acc[ACC_C_T, a]) * t_new
        acc[ACC_C_XMIN, a] = min(acc[ACC_C_XMIN, a], xt)
        acc[ACC_C_XMAX, a] = max(acc[ACC_C_XMAX, a], xt)
        acc[ACC_C_VMIN, a] = min(acc[ACC_C_VMIN, a], ynew[1])
        acc[ACC_C_VMAX, a] = max(acc[ACC_C_VMAX, a], ynew[1])
        if t_new >= acc[ACC_C_END, a] and not last:
            acc[ACC_EXITED, a] = 1.0
            return True
    return False


@inlined
def tangent_growth(nrm, t, t_new, h, t_window, lsum, ltime, ok):
    """The Lyapunov bookkeeping of an accepted step (Benettin et al.), branch-free: the tangent
    vector grew to norm ``nrm`` over [t, t_new]; its log growth is counted for the part of the
    step inside the window. Returns (lsum, ltime, ok, scale): ``scale`` renormalises the tangent
    vector and its FSAL derivative (1 once the tangent vector stopped being finite: from then
    on no exponent is reported)."""
    good = ok and nrm > 0.0 and nrm - nrm == 0.0
    inside = good and t_new > t_window
    span = t_new - max(t, t_window)
    lsum = lsum + log(nrm) * (span / h) if inside else lsum
    ltime = ltime + span if inside else ltime
    scale = 1.0 / nrm if good else 1.0
    return lsum, ltime, good, scale


@nb.njit(cache=True, error_model="numpy")
def features_finish(acc, DR, a, FEATS, j, RINGS, x_last, status, accepted, rejected, t, opts):
    """Write the feature vector ``FEATS[j]`` of a trajectory that ended at time ``t`` at
    position ``x_last`` (after an early exit, its window features and ring ``RINGS[j]`` are
    completed from the orbit in the detection ring ``DR[a]``)."""
    t_end = opts.t_end
    t_window = opts.t_window
    dt_out = opts.dt_out
    d = a
    x_w = acc[ACC_X_W, a]
    xmin = acc[ACC_XMIN, a]
    xmax = acc[ACC_XMAX, a]
    vmin = acc[ACC_VMIN, a]
    vmax = acc[ACC_VMAX, a]
    early = acc[ACC_EARLY, a]
    late = acc[ACC_LATE, a]
    n_max = int(acc[ACC_N_MAX, a])
    sum_win = acc[ACC_SUM_WIN, a]
    cnt_win = int(acc[ACC_CNT_WIN, a])
    sum_run = acc[ACC_SUM_RUN, a]
    cnt_run = int(acc[ACC_CNT_RUN, a])
    exited = acc[ACC_EXITED, a] != 0.0
    c_T = acc[ACC_C_T, a]
    c_shift = acc[ACC_C_SHIFT, a]
    if exited:
        i_out = int(acc[ACC_I_OUT, a])
        x_w, xmin, xmax, vmin, vmax, early, late, n_max, sum_win, cnt_win, sum_run, cnt_run = \
            complete_periodic(t, t_end, t_window, t_window + 0.5 * (t_end - t_window), x_last,
                              c_T, c_shift, int(acc[ACC_C_P, a]), acc[ACC_C_VMIN, a],
                              acc[ACC_C_VMAX, a], acc[ACC_C_XMIN, a], acc[ACC_C_XMAX, a], x_w, xmin,
                              xmax, vmin, vmax, early, late, n_max, sum_win, cnt_win, sum_run,
                              cnt_run, int(acc[ACC_N_GRID, a]) - i_out, dt_out, i_out)
        fill_ring(RINGS, j, n_max, DR, d, int(acc[ACC_ND, a]))
    FEATS[j, L.STATUS] = status
    FEATS[j, L.STEPS_ACCEPTED] = accepted
    FEATS[j, L.STEPS_REJECTED] = rejected
    FEATS[j, L.T_FINAL] = t
    FEATS[j, L.X_WINDOW_START] = x_w
    x_end = x_last + (c_shift / c_T) * (t_end - t) if exited else x_last
    FEATS[j, L.X_FINAL] = x_end
    span = (t_end if exited else t) - t_window
    FEATS[j, L.MEAN_VELOCITY] = (x_end - x_w) / span if span > 0.0 else np.nan
    FEATS[j, L.SAMPLE_MEAN_WINDOW] = sum_win / cnt_win if cnt_win > 0 else np.nan
    FEATS[j, L.SAMPLE_MEAN_RUN] = sum_run / cnt_run if cnt_run > 0 else np.nan
    FEATS[j, L.MAX_ABS_X] = max(abs(vmin), abs(vmax))
    FEATS[j, L.X_MIN] = xmin
    FEATS[j, L.X_MAX] = xmax
    FEATS[j, L.V_MIN] = vmin
    FEATS[j, L.V_MAX] = vmax
    FEATS[j, L.N_MAXIMA] = n_max
    FEATS[j, L.MAX_ABS_X_EARLY] = early
    FEATS[j, L.LYAP_TIME] = acc[ACC_LYAP_TIME, a]
    FEATS[j, L.MAX_ABS_X_LATE] = late
    if opts.with_lyapunov and acc[ACC_TANGENT_OK, a] != 0.0 and acc[ACC_LYAP_TIME, a] > 0.0:
        FEATS[j, L.LYAPUNOV] = acc[ACC_LYAP_SUM, a] / acc[ACC_LYAP_TIME, a]
