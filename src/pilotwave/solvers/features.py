"""What the Dormand-Prince kernels record while they integrate: window features, maxima of X,
displacement checkpoints, the early exit's period test and the Lyapunov sums.

Both kernels (one trajectory, ``dopri5.integrate_kernel``, and SIMD lanes, ``lanes``) call the
same functions here, so every feature is computed by one piece of code:

* ``features_start`` sets up a trajectory's accumulator ``acc`` (a float64 vector, indices
  ``ACC_*`` below: running extrema, sums, counters and the early exit's state) and takes the
  sample at t = 0;
* ``record_step`` takes one accepted step, given the continuous extension ``rc`` (5 x n
  coefficients) of the state on [t, t_new]: uniform samples, displacement checkpoints, the
  window start, step-end and interior extrema of X, the ring of maxima and the period test of
  the early exit; it returns True when the trajectory has settled and may stop;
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

# Indices of the accumulator vector (integers are stored exactly as float64).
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
def dense_value(r, th, i):
    """Component ``i`` of the continuous extension at theta in [0, 1]."""
    th1 = 1.0 - th
    return r[0, i] + th * (r[1, i] + th1 * (r[2, i] + th * (r[3, i] + th1 * r[4, i])))


@inlined
def dense_slope(r, th, i):
    """d/dtheta of component ``i`` of the continuous extension (times h: h * dy/dt)."""
    return (r[1, i] + r[2, i] * (1.0 - 2.0 * th) + r[3, i] * th * (2.0 - 3.0 * th)
            + r[4, i] * th * (2.0 - 6.0 * th + 4.0 * th * th))


@inlined
def dense_curvature(r, th, i):
    return (-2.0 * r[2, i] + r[3, i] * (2.0 - 6.0 * th)
            + r[4, i] * (2.0 - 12.0 * th + 12.0 * th * th))


@inlined
def slope_may_vanish(r, i):
    """False when the slope of component ``i`` provably keeps one sign on theta in [0, 1].

    The slope is c0 + c1 th + c2 th^2 + c3 th^3 with c0 = r1 + r2, c1 = 2 (r3 + r4 - r2),
    c2 = -3 r3 - 6 r4, c3 = 4 r4, so |slope(th) - c0| <= |c1| + |c2| + |c3| on [0, 1]. The
    margin 1e-12 (|r1| + ... + |r4|) covers the rounding of evaluating the slope (a few ulps of
    those magnitudes), so when this returns False the sign test below cannot find a sign
    change either: skipping it never changes the result.
    """
    r1 = r[1, i]
    r2 = r[2, i]
    r3 = r[3, i]
    r4 = r[4, i]
    bound = (abs(2.0 * (r3 + r4 - r2)) + abs(3.0 * r3 + 6.0 * r4) + abs(4.0 * r4)
             + 1e-12 * (abs(r1) + abs(r2) + abs(r3) + abs(r4)))
    return not abs(r1 + r2) > bound


@nb.njit(cache=True, error_model="numpy")
def slope_root(r, lo, hi, i):
    """Root of the slope of component ``i`` in [lo, hi] (given a sign change there):
    safeguarded Newton."""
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
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - th) <= 1e-15:
            return nxt
        th = nxt
    return th


@inlined
def slope_roots(r, lo, hi, roots, signs, o):
    """Roots of the slope of X (component 1) on [lo, hi]: sign changes on three
    sub-intervals, each refined by ``slope_root``; ``signs`` holds the slope's sign before the
    root (> 0: a maximum); they are written from index ``o`` on. Returns how many were found
    (0 to 3)."""
    cnt = 0
    a = lo
    sa = dense_slope(r, a, 1)
    for q in range(1, 4 if slope_may_vanish(r, 1) else 1):
        b = lo + (hi - lo) * q / 3.0
        sb = dense_slope(r, b, 1)
        if (sa > 0.0 and sb <= 0.0) or (sa < 0.0 and sb >= 0.0):
            roots[o + cnt] = slope_root(r, a, b, 1)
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
def last_return_close(DR, d, nd, p, tol):
    """True when the newest maximum's state (components other than x) in the detection ring
    ``DR[d]`` is within ``tol`` of the one p maxima before it: a necessary condition of
    ``settled_period``, at O(n) cost."""
    K = DR.shape[1]
    a = (nd - 1 - p) % K
    b = (nd - 1) % K
    for c in range(2, DR.shape[2]):
        if not abs(DR[d, b, c] - DR[d, a, c]) < tol * max(1.0, abs(DR[d, a, c])):
            return False
    return True


@nb.njit(cache=True, error_model="numpy")
def settled_period(DR, dd, nd, p, wavelength):
    """Largest relative return distance of the last EXIT_RING maxima (rows (t, x, X, ...) of
    the circular detection ring ``DR[dd]``, ``nd`` pushed so far) at period p: the state
    components other than x against max(1, |component|), the return time of every pair against
    their mean, and (half of) each x shift's distance from a whole number of potential
    wavelengths (when ``wavelength`` is finite: a periodic orbit of the lattice moves by whole
    wavelengths, a quasi-periodic one drifting against it does not) or else from the mean
    shift. Returns (distance, mean period, mean x shift)."""
    K = DR.shape[1]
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
    """Reset the accumulator ``acc[a]``, the feature vector ``FEATS[j]`` and the ring of maxima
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
        acc[a, c] = 0.0
    acc[a, ACC_T_CK] = math.ldexp(t_end, 1 - L.N_CHECKPOINTS)
    acc[a, ACC_X_START] = y[0]
    acc[a, ACC_X_W] = y[0]
    acc[a, ACC_XMIN] = np.inf
    acc[a, ACC_XMAX] = -np.inf
    acc[a, ACC_VMIN] = np.inf
    acc[a, ACC_VMAX] = -np.inf
    acc[a, ACC_ND_BIG] = -EXIT_RING
    acc[a, ACC_C_VMIN] = np.inf
    acc[a, ACC_C_VMAX] = -np.inf
    acc[a, ACC_C_XMIN] = np.inf
    acc[a, ACC_C_XMAX] = -np.inf
    acc[a, ACC_TANGENT_OK] = 1.0
    if t_window <= 0.0:
        acc[a, ACC_XMIN] = acc[a, ACC_XMAX] = y[0]
        acc[a, ACC_VMIN] = acc[a, ACC_VMAX] = y[1]
        acc[a, ACC_EARLY] = abs(y[1])
    n_grid = int(math.floor(t_end / dt_out * (1.0 + 1e-12))) + 1 if dt_out > 0.0 else 0
    acc[a, ACC_N_GRID] = n_grid
    if n_grid > 0:
        if samples.shape[0] > 0:
            for i in range(y.shape[0]):
                samples[0, i] = y[i]
        acc[a, ACC_SUM_RUN] += y[1]
        acc[a, ACC_CNT_RUN] += 1
        if t_window <= 0.0:
            acc[a, ACC_SUM_WIN] += y[1]
            acc[a, ACC_CNT_WIN] += 1
        acc[a, ACC_I_OUT] = 1


@inlined
def record_step(acc, DR, a, rc, z, ynew, t, t_new, h, last, opts, samples, FEATS, RINGS, j,
                roots, signs, wavelength):
    """Record the accepted step from (t, z) to (t_new, ynew) of length h, with continuous
    extension ``rc``, into the accumulator ``acc[a]``, the features ``FEATS[j]`` and the ring
    ``RINGS[j]``; ``opts`` is the ``options.KernelOptions`` record. ``DR[a]`` (EXIT_RING, n + 1)
    is the early exit's ring of maxima (DR with 0 rows: no early exit); ``roots``/``signs`` (6,)
    are scratch. Returns True when the early exit's confirmation period is complete (the
    trajectory may stop after this step)."""
    t_end = opts.t_end
    t_window = opts.t_window
    dt_out = opts.dt_out
    n = z.shape[0]
    n_out = samples.shape[0]
    n_ring = RINGS.shape[1]
    t_half = t_window + 0.5 * (t_end - t_window)
    # uniform samples in (t, t_new]
    n_grid = int(acc[a, ACC_N_GRID])
    i_out = int(acc[a, ACC_I_OUT])
    xmin = acc[a, ACC_XMIN]
    xmax = acc[a, ACC_XMAX]
    vmin = acc[a, ACC_VMIN]
    vmax = acc[a, ACC_VMAX]
    while i_out < n_grid:
        ts = i_out * dt_out
        if ts > t_new:
            break
        th = (ts - t) / h
        if th < 0.0:
            th = 0.0
        if th > 1.0:
            th = 1.0
        if n_out > 0:
            for i in range(n):
                samples[i_out, i] = dense_value(rc, th, i)
            v = samples[i_out, 1]
            xs = samples[i_out, 0]
        else:
            v = dense_value(rc, th, 1)
            xs = dense_value(rc, th, 0)
        acc[a, ACC_SUM_RUN] += v
        acc[a, ACC_CNT_RUN] += 1
        if ts >= t_window:
            acc[a, ACC_SUM_WIN] += v
            acc[a, ACC_CNT_WIN] += 1
            xmin = min(xmin, xs)
            xmax = max(xmax, xs)
        i_out += 1
    acc[a, ACC_I_OUT] = i_out

    # displacement checkpoints in (t, t_new]
    i_ck = int(acc[a, ACC_I_CK])
    t_ck = acc[a, ACC_T_CK]
    while t_ck <= t_new and i_ck < L.N_CHECKPOINTS:
        th = min(1.0, max(0.0, (t_ck - t) / h))
        FEATS[j, L.DISPLACEMENT + i_ck] = dense_value(rc, th, 0) - acc[a, ACC_X_START]
        i_ck += 1
        t_ck *= 2.0         # exactly layout.checkpoint_time(i_ck, t_end)
    acc[a, ACC_I_CK] = i_ck
    acc[a, ACC_T_CK] = t_ck

    n_win = 0
    early = acc[a, ACC_EARLY]
    late = acc[a, ACC_LATE]
    if t_new > t_window:
        th0 = 0.0
        if t < t_window:
            # the window starts inside this step
            th0 = (t_window - t) / h
            x_w = dense_value(rc, th0, 0)
            acc[a, ACC_X_W] = x_w
            v0 = dense_value(rc, th0, 1)
            xmin = min(xmin, x_w)
            xmax = max(xmax, x_w)
            vmin = min(vmin, v0)
            vmax = max(vmax, v0)
            if t_window < t_half:
                early = max(early, abs(v0))
        xmin = min(xmin, ynew[0])
        xmax = max(xmax, ynew[0])
        vmin = min(vmin, ynew[1])
        vmax = max(vmax, ynew[1])
        if t_new <= t_half:
            early = max(early, abs(ynew[1]))
        else:
            late = max(late, abs(ynew[1]))
        # interior extrema of X: sign changes of the slope on 3 sub-intervals, skipped when
        # the slope cannot vanish on [0, 1] (see ``slope_may_vanish``)
        n_win = slope_roots(rc, th0, 1.0, roots, signs, 0)
        n_max = int(acc[a, ACC_N_MAX])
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
        acc[a, ACC_N_MAX] = n_max
    acc[a, ACC_XMIN] = xmin
    acc[a, ACC_XMAX] = xmax
    acc[a, ACC_VMIN] = vmin
    acc[a, ACC_VMAX] = vmax
    acc[a, ACC_EARLY] = early
    acc[a, ACC_LATE] = late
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
    # (a step that ends and starts with |X| far below the exit amplitude holds no maximum
    # that matters: a particle at rest costs no search)
    if t < t_window and (abs(z[1]) >= 0.1 * EXIT_MIN_AMPLITUDE
                         or abs(ynew[1]) >= 0.1 * EXIT_MIN_AMPLITUDE):
        n_pre = slope_roots(rc, 0.0, min(1.0, (t_window - t) / h), roots, signs, 3)
    confirming = acc[a, ACC_CONFIRMING] != 0.0
    nd = int(acc[a, ACC_ND])
    nd_big = int(acc[a, ACC_ND_BIG])
    for qq in range(n_pre + n_win):
        q = qq + 3 if qq < n_pre else qq - n_pre      # in time order
        th = roots[q]
        v = dense_value(rc, th, 1)
        if confirming:
            acc[a, ACC_C_VMIN] = min(acc[a, ACC_C_VMIN], v)
            acc[a, ACC_C_VMAX] = max(acc[a, ACC_C_VMAX], v)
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
                dist, T_p, s_p = settled_period(DR, d, nd, int(acc[a, ACC_C_P]), wavelength)
                if not dist < exit_tol:
                    confirming = False
                    acc[a, ACC_C_VMIN] = acc[a, ACC_C_XMIN] = np.inf
                    acc[a, ACC_C_VMAX] = acc[a, ACC_C_XMAX] = -np.inf
            elif nd >= EXIT_RING and te >= EXIT_FROM * t_window:
                for pp in range(1, EXIT_MAX_PERIOD + 1):
                    if not last_return_close(DR, d, nd, pp, exit_tol):
                        continue    # the cheap test first: chaotic orbits stop here
                    dist, T_p, s_p = settled_period(DR, d, nd, pp, wavelength)
                    if dist < exit_tol:
                        confirming = True
                        acc[a, ACC_C_T] = T_p
                        acc[a, ACC_C_SHIFT] = s_p
                        acc[a, ACC_C_P] = pp
                        acc[a, ACC_C_END] = te + T_p
                        for k in range(pp):   # the orbit's maxima of X
                            acc[a, ACC_C_VMAX] = max(acc[a, ACC_C_VMAX],
                                                  DR[d, (nd - 1 - k) % EXIT_RING, 2])
                        break
    acc[a, ACC_ND] = nd
    acc[a, ACC_ND_BIG] = nd_big
    acc[a, ACC_CONFIRMING] = 1.0 if confirming else 0.0
    if confirming:
        xt = ynew[0] - (acc[a, ACC_C_SHIFT] / acc[a, ACC_C_T]) * t_new
        acc[a, ACC_C_XMIN] = min(acc[a, ACC_C_XMIN], xt)
        acc[a, ACC_C_XMAX] = max(acc[a, ACC_C_XMAX], xt)
        acc[a, ACC_C_VMIN] = min(acc[a, ACC_C_VMIN], ynew[1])
        acc[a, ACC_C_VMAX] = max(acc[a, ACC_C_VMAX], ynew[1])
        if t_new >= acc[a, ACC_C_END] and not last:
            acc[a, ACC_EXITED] = 1.0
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
    x_w = acc[a, ACC_X_W]
    xmin = acc[a, ACC_XMIN]
    xmax = acc[a, ACC_XMAX]
    vmin = acc[a, ACC_VMIN]
    vmax = acc[a, ACC_VMAX]
    early = acc[a, ACC_EARLY]
    late = acc[a, ACC_LATE]
    n_max = int(acc[a, ACC_N_MAX])
    sum_win = acc[a, ACC_SUM_WIN]
    cnt_win = int(acc[a, ACC_CNT_WIN])
    sum_run = acc[a, ACC_SUM_RUN]
    cnt_run = int(acc[a, ACC_CNT_RUN])
    exited = acc[a, ACC_EXITED] != 0.0
    c_T = acc[a, ACC_C_T]
    c_shift = acc[a, ACC_C_SHIFT]
    if exited:
        i_out = int(acc[a, ACC_I_OUT])
        x_w, xmin, xmax, vmin, vmax, early, late, n_max, sum_win, cnt_win, sum_run, cnt_run = \
            complete_periodic(t, t_end, t_window, t_window + 0.5 * (t_end - t_window), x_last,
                              c_T, c_shift, int(acc[a, ACC_C_P]), acc[a, ACC_C_VMIN],
                              acc[a, ACC_C_VMAX], acc[a, ACC_C_XMIN], acc[a, ACC_C_XMAX], x_w, xmin,
                              xmax, vmin, vmax, early, late, n_max, sum_win, cnt_win, sum_run,
                              cnt_run, int(acc[a, ACC_N_GRID]) - i_out, dt_out, i_out)
        fill_ring(RINGS, j, n_max, DR, d, int(acc[a, ACC_ND]))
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
    FEATS[j, L.LYAP_TIME] = acc[a, ACC_LYAP_TIME]
    FEATS[j, L.MAX_ABS_X_LATE] = late
    if opts.with_lyapunov and acc[a, ACC_TANGENT_OK] != 0.0 and acc[a, ACC_LYAP_TIME] > 0.0:
        FEATS[j, L.LYAPUNOV] = acc[a, ACC_LYAP_SUM] / acc[a, ACC_LYAP_TIME]
