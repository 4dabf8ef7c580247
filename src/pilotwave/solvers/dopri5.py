"""The Dormand-Prince 5(4) kernel: one trajectory, features computed while integrating.

This is the only integrator in pilotwave. It is the method of MATLAB's ode45 (the paper's
solver), implemented after Hairer, Norsett & Wanner, *Solving ODEs I*, Sec. II.4 and their
``dopri5.f``:

* FSAL, the embedded 4th-order error estimate, Hairer's RMS error norm with
  ``sc_i = atol + rtol * max(|y_i|, |y_new_i|)`` and the stabilised (PI, beta = 0.04) step
  controller with safety 0.9 and step-ratio limits [0.2, 10];
* the 4th-order continuous extension (dense output), used for the uniform output grid, the
  window start and the local extrema of the velocity; sampling never alters the step sequence;
* compensated (Kahan) summation of the state update, so that increments below half an ulp of
  ``x`` (a particle parked on a trough feels sin(fl(pi)) ~ 1.2e-16) are not lost, and of the
  time (uncompensated, t drifts by ~1e-9 over 1e5 steps to t = 2000, and so would every sample
  of a walker at speed 3, by 5e-9);
* optional variational equations (Jacobian-vector products at every stage) for the largest
  Lyapunov exponent, renormalised after every accepted step (Benettin et al.). The error norm
  covers the physical state only, so the step sequence is the same with or without them.

``rhs(y, p, out)`` and ``jvp(y, p, v, out)`` are numba functions passed in, so every model uses
this same code; ``rhs`` always sees an array of exactly the state's length (the tangent vector
has arrays of its own). Nothing here raises (numba's ``error_model="numpy"``: a division by
zero gives inf/NaN, as in IEEE arithmetic, instead of an exception): failures are reported
through the STATUS feature (a non-finite state, or a step-size underflow, ends that trajectory
only). ``integrate`` and ``batch.integrate_batch`` are the Python entry points; numba code may
call ``integrate_kernel`` directly, with ``dim_token(n)`` as the last argument.

Speed (benchmarks/RESULTS.md has the numbers and commands). The state dimension is a
compile-time constant: ``integrate_kernel`` takes a tuple of ``n`` zeros (``dim_token``) whose
length numba knows at compile time, so LLVM unrolls every loop over the state; the tangent
vector has its own arrays, so no array views are made per stage; the step controller uses one
log and one exp instead of a sqrt and two ``pow``; the search for interior extrema of X is
skipped when a bound proves the slope polynomial has no root in the step. Arithmetic is IEEE
(no fastmath).

Caching. Numba's on-disk cache only watches the source file of the cached function, which is
why the parallel batch loop is compiled here too (``integrate_batch_kernel``); it does not see
edits to ``layout.py``'s constants either (clear ``__pycache__`` after changing them). It keys
a compiled function by its argument types, and the type of a jitted function passed as an
argument (``rhs``, ``jvp``) contains a per-process random identity, so without help every new
process recompiles the kernel (~10-20 s) and the cache grows by one entry per process.
``integrate`` and ``batch.integrate_batch`` first give ``rhs`` and ``jvp`` a deterministic
identity (``stabilise_cache_identity``: module, name, the source file's mtime and size, a hash
of the bytecode), after which the cache hits. Like numba's own cache, it does not notice edits
to functions that ``rhs`` calls in other files.
"""

from __future__ import annotations

import hashlib
import inspect
import math
import os

import numba as nb
import numpy as np

from . import layout as L

# Butcher tableau of Dormand & Prince (1980).
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                           -5103.0 / 18656.0)
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
# Error coefficients: 5th-order weights minus the embedded 4th-order ones.
E1, E3, E4, E5, E6, E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                          22.0 / 525.0, -1.0 / 40.0)
# Dense-output coefficients of dopri5.f (Shampine's 4th-order continuous extension).
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0

SAFETY = 0.9
FAC_MIN = 0.2     # largest step decrease per step
FAC_MAX = 10.0    # largest step increase per step
BETA = 0.04       # Lund stabilisation of the controller (Hairer's default)
EXPO1 = 0.2 - BETA * 0.75
LOG_FACOLD_MIN = math.log(1e-4)   # Hairer's facold >= 1e-4, in logarithms


@nb.njit(cache=True, inline="always", error_model="numpy")
def dense_value(r, th, i):
    """Component ``i`` of the continuous extension at theta in [0, 1]."""
    th1 = 1.0 - th
    return r[0, i] + th * (r[1, i] + th1 * (r[2, i] + th * (r[3, i] + th1 * r[4, i])))


@nb.njit(cache=True, inline="always", error_model="numpy")
def dense_slope(r, th, i):
    """d/dtheta of component ``i`` of the continuous extension (times h: h * dy/dt)."""
    return (r[1, i] + r[2, i] * (1.0 - 2.0 * th) + r[3, i] * th * (2.0 - 3.0 * th)
            + r[4, i] * th * (2.0 - 6.0 * th + 4.0 * th * th))


@nb.njit(cache=True, inline="always", error_model="numpy")
def dense_curvature(r, th, i):
    return (-2.0 * r[2, i] + r[3, i] * (2.0 - 6.0 * th)
            + r[4, i] * (2.0 - 12.0 * th + 12.0 * th * th))


@nb.njit(cache=True, inline="always", error_model="numpy")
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


@nb.njit(cache=True, inline="always", error_model="numpy")
def slope_roots(r, lo, hi, roots, signs):
    """Roots of the slope of X (component 1) on [lo, hi]: sign changes on three
    sub-intervals, each refined by ``slope_root``; ``signs`` holds the slope's sign before the
    root (> 0: a maximum). Returns how many were found (0 to 3)."""
    cnt = 0
    a = lo
    sa = dense_slope(r, a, 1)
    for q in range(1, 4 if slope_may_vanish(r, 1) else 1):
        b = lo + (hi - lo) * q / 3.0
        sb = dense_slope(r, b, 1)
        if (sa > 0.0 and sb <= 0.0) or (sa < 0.0 and sb >= 0.0):
            roots[cnt] = slope_root(r, a, b, 1)
            signs[cnt] = sa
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


@nb.njit(cache=True, inline="always", error_model="numpy")
def last_return_close(dring, nd, p, tol):
    """True when the newest maximum's state (components other than x) is within ``tol`` of the
    one p maxima before it: a necessary condition of ``settled_period``, at O(n) cost."""
    K = dring.shape[0]
    a = dring[(nd - 1 - p) % K]
    b = dring[(nd - 1) % K]
    for c in range(2, dring.shape[1]):
        if not abs(b[c] - a[c]) < tol * max(1.0, abs(a[c])):
            return False
    return True


@nb.njit(cache=True, error_model="numpy")
def settled_period(dring, nd, p, wavelength):
    """Largest relative return distance of the last EXIT_RING maxima (rows (t, x, X, ...) of
    the circular ``dring``, ``nd`` pushed so far) at period p: the state components other than
    x against max(1, |component|), the return time of every pair against their mean, and (half
    of) each x shift's distance from a whole number of potential wavelengths (when
    ``wavelength`` is finite: a periodic orbit of the lattice moves by whole wavelengths, a
    quasi-periodic one drifting against it does not) or else from the mean shift. Returns
    (distance, mean period, mean x shift)."""
    K = dring.shape[0]
    w = dring.shape[1]
    start = nd % K
    m = K - p
    T = 0.0
    shift = 0.0
    for i in range(m):
        a = dring[(start + i) % K]
        b = dring[(start + i + p) % K]
        T += b[0] - a[0]
        shift += b[1] - a[1]
    T /= m
    shift /= m
    dist = 0.0
    for i in range(m):
        a = dring[(start + i) % K]
        b = dring[(start + i + p) % K]
        for c in range(2, w):
            dist = max(dist, abs(b[c] - a[c]) / max(1.0, abs(a[c])))
        # x carries the integrator's error relative to |x| (large for runaway walkers): every
        # shift is held to 2x the tolerance (a fifth of the classifier's return tolerance), as
        # whole wavelengths when the potential is periodic (the classifier's own measure)
        dx = b[1] - a[1]
        if math.isfinite(wavelength):
            d = dx / wavelength
            dist = max(dist, 0.5 * abs(d - round(d)))
        else:
            dist = max(dist, 0.5 * abs(dx - shift) / max(1.0, abs(shift)))
        dist = max(dist, abs((b[0] - a[0]) - T) / T)
    return dist, T, shift


@nb.njit(cache=True, error_model="numpy")
def initial_step(rhs, y0, p, f0, rtol, atol, h_max, work, fwork):
    """Hairer's starting step size (``hinit`` of dopri5.f)."""
    n = y0.shape[0]
    dnf = 0.0
    dny = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y0[i])
        dnf += (f0[i] / sk) ** 2
        dny += (y0[i] / sk) ** 2
    if dnf <= 1e-10 or dny <= 1e-10:
        h = 1e-6
    else:
        h = 0.01 * math.sqrt(dny / dnf)
    h = min(h, h_max)
    for i in range(n):
        work[i] = y0[i] + h * f0[i]
    rhs(work, p, fwork)
    der2 = 0.0
    for i in range(n):
        sk = atol + rtol * abs(y0[i])
        der2 += ((fwork[i] - f0[i]) / sk) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    if der12 <= 1e-15:
        h1 = max(1e-6, h * 1e-3)
    else:
        h1 = (0.01 / der12) ** 0.2
    return min(100.0 * h, h1, h_max)


@nb.njit(cache=True, error_model="numpy")
def integrate_kernel(rhs, jvp, y, p, t_end, t_window, rtol, atol, h_max, dt_out, max_steps,
                     with_lyapunov, samples, feats, ring, exit_tol, wavelength, dim):
    """Integrate ``y`` (in place, the final state) from t = 0 to ``t_end``.

    samples : (n_out, n) array filled with the state at t_i = i * dt_out (n_out may be 0)
    feats   : (N_FEATURES,) feature vector, see ``layout``
    ring    : (K, n + 1) ring buffer of the last K local maxima of X on the window, rows
              (t, y...) with x unwrapped; feats[N_MAXIMA] counts all maxima found
    exit_tol: > 0 switches the early exit on (only without samples): once the last EXIT_RING
              maxima repeat with period p to ``exit_tol`` (``settled_period``), one more period
              is integrated for the orbit's extrema, and the window features are completed
              from the periodic orbit (``complete_periodic``); feats[T_FINAL] is then the exit
              time. 0: integrate to t_end (the results do not depend on this code)
    wavelength: the potential's period 2 pi/B (inf: none), for the early exit's shift test
    dim     : ``dim_token(n)``: a tuple of n zeros, whose length is a compile-time constant so
              that every loop over the state is unrolled, or the empty tuple, for a state
              length known only at run time (one compiled kernel for all such lengths)
    """
    n = len(dim) if len(dim) > 0 else y.shape[0]
    # stage derivatives of the state (k) and of the tangent vector (v); the tangent arrays
    # are only touched with the variational equations on
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    v1 = np.empty(n)
    v2 = np.empty(n)
    v3 = np.empty(n)
    v4 = np.empty(n)
    v5 = np.empty(n)
    v6 = np.empty(n)
    v7 = np.empty(n)
    ys = np.empty(n)            # stage state
    vs = np.empty(n)            # stage tangent
    ynew = np.empty(n)
    vnew = np.empty(n)
    z = np.empty(n)             # current state
    zv = np.empty(n)            # current tangent vector
    comp = np.zeros(n)          # Kahan compensation of the state
    dcomp = np.empty(n)         # compensated increment of the current step
    rc = np.empty((5, n))       # continuous-extension coefficients of the state
    for i in range(n):
        z[i] = y[i]
        zv[i] = 1.0 / math.sqrt(n)

    for j in range(feats.shape[0]):
        feats[j] = 0.0
    feats[L.LYAPUNOV] = np.nan
    for k in range(L.N_CHECKPOINTS):
        feats[L.DISPLACEMENT + k] = np.nan
    x_start = y[0]
    i_ck = 0                    # next displacement checkpoint, at time t_ck
    t_ck = math.ldexp(t_end, 1 - L.N_CHECKPOINTS)
    n_out = samples.shape[0]
    n_ring = ring.shape[0]
    if n_ring > 0:
        ring[:, :] = np.nan
    roots = np.empty(6)         # slope roots of X in a step: [0, 3) window part, [3, 6) before
    signs = np.empty(6)
    n_win = 0
    detect = exit_tol > 0.0 and n_out == 0
    dring = np.empty((EXIT_RING if detect else 0, n + 1))
    nd = 0                      # maxima pushed into dring
    nd_big = -EXIT_RING         # index of the last of them with |X| >= EXIT_MIN_AMPLITUDE
    confirming = False          # a period was found; integrating one more for its extrema
    exited = False
    c_T = 0.0                   # the orbit's period, x shift per period, maxima per period
    c_shift = 0.0
    c_p = 0
    c_end = 0.0
    c_vmin = np.inf             # extrema of X and of x - v t over the confirmation period
    c_vmax = -np.inf
    c_xmin = np.inf
    c_xmax = -np.inf

    # window statistics
    vmin = np.inf
    vmax = -np.inf
    xmin = np.inf
    xmax = -np.inf
    max_abs_early = 0.0
    max_abs_late = 0.0
    t_half = t_window + 0.5 * (t_end - t_window)
    n_max = 0
    lyap_sum = 0.0
    lyap_time = 0.0
    sum_run = 0.0
    cnt_run = 0
    sum_win = 0.0
    cnt_win = 0
    x_w = y[0]
    if t_window <= 0.0:
        xmin = xmax = y[0]
        vmin = vmax = y[1]
        max_abs_early = abs(y[1])

    # first sample at t = 0
    n_grid = int(math.floor(t_end / dt_out * (1.0 + 1e-12))) + 1 if dt_out > 0.0 else 0
    i_out = 0
    if n_grid > 0:
        if n_out > 0:
            for i in range(n):
                samples[0, i] = y[i]
        sum_run += y[1]
        cnt_run += 1
        if t_window <= 0.0:
            sum_win += y[1]
            cnt_win += 1
        i_out = 1

    # FSAL derivative at the start
    rhs(z, p, k1)
    if with_lyapunov:
        jvp(z, p, zv, v1)

    h = initial_step(rhs, z, p, k1, rtol, atol, h_max, ys, k2)
    t = 0.0
    tcomp = 0.0      # Kahan compensation of t: sample times do not drift over 1e5 steps
    status = L.STATUS_OK
    accepted = 0
    rejected = 0
    lfacold = LOG_FACOLD_MIN  # log of Hairer's facold, max(err_previous, 1e-4)
    last_rejected = False
    last_nonfinite = False
    tangent_ok = True
    done = t_end <= 0.0

    while not done:
        if accepted + rejected >= max_steps:
            status = L.STATUS_MAX_STEPS
            break
        # step-size underflow: h below 16 ulp of t (of min(1, t_end) at the start), or h = 0/NaN
        if not h > 16.0 * 2.220446049250313e-16 * max(abs(t), min(1.0, t_end)):
            status = L.STATUS_NONFINITE if last_nonfinite else L.STATUS_UNDERFLOW
            break
        last = False
        if t + h >= t_end:
            h = (t_end - t) + tcomp     # the time still to go (t - tcomp is the exact sum)
            last = True

        # ---- the seven stages (the 7th is the FSAL derivative at the new point)
        for i in range(n):
            ys[i] = z[i] + h * A21 * k1[i]
        rhs(ys, p, k2)
        if with_lyapunov:
            for i in range(n):
                vs[i] = zv[i] + h * A21 * v1[i]
            jvp(ys, p, vs, v2)
        for i in range(n):
            ys[i] = z[i] + h * (A31 * k1[i] + A32 * k2[i])
        rhs(ys, p, k3)
        if with_lyapunov:
            for i in range(n):
                vs[i] = zv[i] + h * (A31 * v1[i] + A32 * v2[i])
            jvp(ys, p, vs, v3)
        for i in range(n):
            ys[i] = z[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        rhs(ys, p, k4)
        if with_lyapunov:
            for i in range(n):
                vs[i] = zv[i] + h * (A41 * v1[i] + A42 * v2[i] + A43 * v3[i])
            jvp(ys, p, vs, v4)
        for i in range(n):
            ys[i] = z[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        rhs(ys, p, k5)
        if with_lyapunov:
            for i in range(n):
                vs[i] = zv[i] + h * (A51 * v1[i] + A52 * v2[i] + A53 * v3[i] + A54 * v4[i])
            jvp(ys, p, vs, v5)
        for i in range(n):
            ys[i] = z[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                + A65 * k5[i])
        rhs(ys, p, k6)
        if with_lyapunov:
            for i in range(n):
                vs[i] = zv[i] + h * (A61 * v1[i] + A62 * v2[i] + A63 * v3[i] + A64 * v4[i]
                                     + A65 * v5[i])
            jvp(ys, p, vs, v6)
        # 5th-order solution; the state part with compensated summation
        for i in range(n):
            inc = h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
            dcomp[i] = inc - comp[i]
            ynew[i] = z[i] + dcomp[i]
        rhs(ynew, p, k7)
        if with_lyapunov:
            for i in range(n):
                vnew[i] = zv[i] + h * (B1 * v1[i] + B3 * v3[i] + B4 * v4[i] + B5 * v5[i]
                                       + B6 * v6[i])
            jvp(ynew, p, vnew, v7)

        # ---- error estimate on the physical state
        esum = 0.0
        for i in range(n):
            sk = atol + rtol * max(abs(z[i]), abs(ynew[i]))
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                     + E7 * k7[i])
            # 0 * ynew is +-0 for a finite state and NaN otherwise: esum stays bitwise the same
            # unless the new state is not finite
            esum += (e / sk) ** 2 + 0.0 * ynew[i]
        err2 = esum / n         # the squared RMS error norm (Hairer's err**2)

        if not math.isfinite(err2):
            # non-finite state in a stage: shrink hard and retry; if that ends in a step-size
            # underflow the trajectory is reported as non-finite
            rejected += 1
            last_rejected = True
            last_nonfinite = True
            h *= FAC_MIN
            continue
        last_nonfinite = False

        # Hairer's controller, fac = err^EXPO1 / facold^BETA, as one exp of logarithms: one
        # log and one exp per step instead of a sqrt and two pow (-30 ns; the same values to
        # round-off)
        lerr = 0.5 * math.log(err2)
        if err2 > 1.0:
            rejected += 1
            last_rejected = True
            h = h / min(1.0 / FAC_MIN, math.exp(EXPO1 * lerr) / SAFETY)
            continue
        fac = math.exp(EXPO1 * lerr - BETA * lfacold)
        fac = max(1.0 / FAC_MAX, min(1.0 / FAC_MIN, fac / SAFETY))
        h_new = h / fac

        # ---- accepted: continuous extension of the state
        lfacold = max(lerr, LOG_FACOLD_MIN)
        accepted += 1
        if last:
            t_new = t_end
        else:
            dt_c = h - tcomp
            t_new = t + dt_c
            tcomp = (t_new - t) - dt_c
        for i in range(n):
            comp[i] = (ynew[i] - z[i]) - dcomp[i]
            rc[0, i] = z[i]
            dy = ynew[i] - z[i]
            rc[1, i] = dy
            bspl = h * k1[i] - dy
            rc[2, i] = bspl
            rc[3, i] = dy - h * k7[i] - bspl
            rc[4, i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i]
                            + D7 * k7[i])

        # uniform samples in (t, t_new]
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
            sum_run += v
            cnt_run += 1
            if ts >= t_window:
                sum_win += v
                cnt_win += 1
                xmin = min(xmin, xs)
                xmax = max(xmax, xs)
            i_out += 1

        # displacement checkpoints in (t, t_new]
        while t_ck <= t_new and i_ck < L.N_CHECKPOINTS:
            th = min(1.0, max(0.0, (t_ck - t) / h))
            feats[L.DISPLACEMENT + i_ck] = dense_value(rc, th, 0) - x_start
            i_ck += 1
            t_ck *= 2.0         # exactly layout.checkpoint_time(i_ck, t_end)

        n_win = 0
        if t_new > t_window:
            th0 = 0.0
            if t < t_window:
                # the window starts inside this step
                th0 = (t_window - t) / h
                x_w = dense_value(rc, th0, 0)
                v0 = dense_value(rc, th0, 1)
                xmin = min(xmin, x_w)
                xmax = max(xmax, x_w)
                vmin = min(vmin, v0)
                vmax = max(vmax, v0)
                if t_window < t_half:
                    max_abs_early = max(max_abs_early, abs(v0))
            xmin = min(xmin, ynew[0])
            xmax = max(xmax, ynew[0])
            vmin = min(vmin, ynew[1])
            vmax = max(vmax, ynew[1])
            if t_new <= t_half:
                max_abs_early = max(max_abs_early, abs(ynew[1]))
            else:
                max_abs_late = max(max_abs_late, abs(ynew[1]))
            # interior extrema of X: sign changes of the slope on 3 sub-intervals, skipped
            # when the slope cannot vanish on [0, 1] (see ``slope_may_vanish``)
            n_win = slope_roots(rc, th0, 1.0, roots, signs)
            for q in range(n_win):
                th = roots[q]
                v = dense_value(rc, th, 1)
                vmin = min(vmin, v)
                vmax = max(vmax, v)
                te = t + th * h
                if te <= t_half:
                    max_abs_early = max(max_abs_early, abs(v))
                else:
                    max_abs_late = max(max_abs_late, abs(v))
                if signs[q] > 0.0 and n_ring > 0:  # a maximum
                    row = n_max % n_ring
                    ring[row, 0] = te
                    for i in range(n):
                        ring[row, 1 + i] = dense_value(rc, th, i)
                if signs[q] > 0.0:
                    n_max += 1

        if detect:
            # maxima of the whole run into the detection ring (before the window: searched
            # here; in the window: the roots found above), and the period test on them
            n_pre = 0
            # (a step that ends and starts with |X| far below the exit amplitude holds no
            # maximum that matters: a particle at rest costs no search)
            if t < t_window and (abs(z[1]) >= 0.1 * EXIT_MIN_AMPLITUDE
                                 or abs(ynew[1]) >= 0.1 * EXIT_MIN_AMPLITUDE):
                n_pre = slope_roots(rc, 0.0, min(1.0, (t_window - t) / h), roots[3:], signs[3:])
            for qq in range(n_pre + n_win):
                q = qq + 3 if qq < n_pre else qq - n_pre      # in time order
                th = roots[q]
                v = dense_value(rc, th, 1)
                if confirming:
                    c_vmin = min(c_vmin, v)
                    c_vmax = max(c_vmax, v)
                if signs[q] > 0.0:
                    row = nd % EXIT_RING
                    te = t + th * h
                    dring[row, 0] = te
                    for i in range(n):
                        dring[row, 1 + i] = dense_value(rc, th, i)
                    if abs(dring[row, 2]) >= EXIT_MIN_AMPLITUDE:
                        nd_big = nd
                    nd += 1
                    if nd - nd_big > EXIT_RING:
                        pass        # no maximum of the ring reaches EXIT_MIN_AMPLITUDE: no test
                    elif confirming:  # every maximum of the confirmation period must agree too
                        dist, T_p, s_p = settled_period(dring, nd, c_p, wavelength)
                        if not dist < exit_tol:
                            confirming = False
                            c_vmin = c_xmin = np.inf
                            c_vmax = c_xmax = -np.inf
                    elif nd >= EXIT_RING and te >= EXIT_FROM * t_window:
                        for pp in range(1, EXIT_MAX_PERIOD + 1):
                            if not last_return_close(dring, nd, pp, exit_tol):
                                continue    # the cheap test first: chaotic orbits stop here
                            dist, T_p, s_p = settled_period(dring, nd, pp, wavelength)
                            if dist < exit_tol:
                                confirming = True
                                c_T = T_p
                                c_shift = s_p
                                c_p = pp
                                c_end = te + T_p
                                for k in range(pp):   # the orbit's maxima of X
                                    c_vmax = max(c_vmax, dring[(nd - 1 - k) % EXIT_RING, 2])
                                break
            if confirming:
                xt = ynew[0] - (c_shift / c_T) * t_new
                c_xmin = min(c_xmin, xt)
                c_xmax = max(c_xmax, xt)
                c_vmin = min(c_vmin, ynew[1])
                c_vmax = max(c_vmax, ynew[1])
                if t_new >= c_end and not last:
                    exited = True

        # ---- advance (FSAL) and renormalise the tangent vector
        for i in range(n):
            z[i] = ynew[i]
            k1[i] = k7[i]
        if with_lyapunov:
            nrm = 0.0
            for i in range(n):
                zv[i] = vnew[i]
                v1[i] = v7[i]
                nrm += zv[i] * zv[i]
            nrm = math.sqrt(nrm)
            if not (nrm > 0.0 and math.isfinite(nrm)):
                tangent_ok = False      # no exponent is reported (NaN)
            elif tangent_ok:
                if t_new > t_window:
                    span = t_new - max(t, t_window)
                    # log growth over the step, counted for the part inside the window
                    lyap_sum += math.log(nrm) * (span / h)
                    lyap_time += span
                inv = 1.0 / nrm
                for i in range(n):
                    zv[i] *= inv
                    v1[i] *= inv
        t = t_new
        if last or exited:
            done = True
        else:
            if last_rejected:
                h_new = min(h_new, h)
            last_rejected = False
            h = min(h_new, h_max)

    if exited:
        x_w, xmin, xmax, vmin, vmax, max_abs_early, max_abs_late, n_max, sum_win, cnt_win, \
            sum_run, cnt_run = complete_periodic(
                t, t_end, t_window, t_half, z[0], c_T, c_shift, c_p, c_vmin, c_vmax, c_xmin,
                c_xmax, x_w, xmin, xmax, vmin, vmax, max_abs_early, max_abs_late, n_max,
                sum_win, cnt_win, sum_run, cnt_run, n_grid - i_out, dt_out, i_out)
        fill_ring(ring, n_max, dring, nd)
    for i in range(n):
        y[i] = z[i]
    feats[L.STATUS] = status
    feats[L.STEPS_ACCEPTED] = accepted
    feats[L.STEPS_REJECTED] = rejected
    feats[L.T_FINAL] = t
    feats[L.X_WINDOW_START] = x_w
    x_end = z[0] + (c_shift / c_T) * (t_end - t) if exited else z[0]
    feats[L.X_FINAL] = x_end
    span = (t_end if exited else t) - t_window
    feats[L.MEAN_VELOCITY] = (x_end - x_w) / span if span > 0.0 else np.nan
    feats[L.SAMPLE_MEAN_WINDOW] = sum_win / cnt_win if cnt_win > 0 else np.nan
    feats[L.SAMPLE_MEAN_RUN] = sum_run / cnt_run if cnt_run > 0 else np.nan
    feats[L.MAX_ABS_X] = max(abs(vmin), abs(vmax))
    feats[L.X_MIN] = xmin
    feats[L.X_MAX] = xmax
    feats[L.V_MIN] = vmin
    feats[L.V_MAX] = vmax
    feats[L.N_MAXIMA] = n_max
    feats[L.MAX_ABS_X_EARLY] = max_abs_early
    feats[L.LYAP_TIME] = lyap_time
    feats[L.MAX_ABS_X_LATE] = max_abs_late
    if with_lyapunov and tangent_ok and lyap_time > 0.0:
        feats[L.LYAPUNOV] = lyap_sum / lyap_time
    return status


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
def fill_ring(ring, n_max, dring, nd):
    """The window ring, as the period test reads it for ``n_max`` maxima, from the last maxima
    of the detection ring (the periodic orbit's)."""
    K = ring.shape[0]
    KD = dring.shape[0]
    M = min(K, KD, nd, n_max)
    ring[:, :] = np.nan
    for i in range(M):
        src = dring[(nd - M + i) % KD]
        dst = (n_max - M + i) % K
        for c in range(ring.shape[1]):
            ring[dst, c] = src[c]


@nb.njit(cache=True, parallel=True, error_model="numpy")
def integrate_batch_kernel(rhs, jvp, Y, P, t_end, t_window, rtol, atol, H_MAX, dt_out,
                           max_steps, with_lyapunov, FEATS, RINGS, exit_tol, WL, dim):
    """``integrate_kernel`` for every row of ``Y`` in a ``prange`` loop (``batch.integrate_batch``).

    It lives in this file, not in batch.py, because numba's cache only watches the source file
    of the function it caches: compiled in batch.py, an edit here would leave a stale batch
    kernel (with the old integration code inlined) in the cache.
    """
    n = Y.shape[1]
    for j in nb.prange(Y.shape[0]):
        samples = np.empty((0, n))
        integrate_kernel(rhs, jvp, Y[j], P[j], t_end, t_window, rtol, atol, H_MAX[j], dt_out,
                         max_steps, with_lyapunov, samples, FEATS[j], RINGS[j], exit_tol, WL[j],
                         dim)


# State lengths compiled with a constant dimension (the paper's two models). Every other length
# (e.g. the multi-mode model's 2 + 2M) shares one kernel with a run-time length, ~25% slower.
STATIC_DIMS = (2, 4)


def dim_token(n):
    """The dimension argument of ``integrate_kernel``: ``n`` zeros for a compile-time length
    (n in ``STATIC_DIMS``), else the empty tuple (length read from the state at run time)."""
    n = int(n)
    return (0.0,) * n if n in STATIC_DIMS else ()


def integrate(rhs, jvp, y, p, t_end, t_window, rtol, atol, h_max, dt_out, max_steps,
              with_lyapunov, samples, feats, ring):
    """Integrate one trajectory (Python entry point of ``integrate_kernel``, same arguments
    less ``dim``); returns the status code."""
    if y.ndim != 1 or y.shape[0] < 2:
        raise ValueError("the state must be a vector (x, velocity, ...) of length >= 2")
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    return integrate_kernel(rhs, jvp, y, p, t_end, t_window, rtol, atol, h_max, dt_out,
                            max_steps, with_lyapunov, samples, feats, ring, 0.0, np.inf,
                            dim_token(y.shape[0]))


def stabilise_cache_identity(fn):
    """Give the jitted function ``fn`` a deterministic numba identity, so that kernels compiled
    for it are found in numba's on-disk cache by later processes (see the module docstring).

    Left alone (the kernel still works, it is only recompiled per process): functions that
    already have an identity, closures and local functions (two of them can share a name),
    functions without a source file, and any numba version without this internal hook.
    """
    try:
        if getattr(fn, "_MemoMixin__uuid", "") is not None:
            return
        py = fn.py_func
        if py.__closure__ is not None or "<locals>" in py.__qualname__:
            return
        path = inspect.getsourcefile(py)
        if path is None:
            return
        st = os.stat(path)
        code = py.__code__
        digest = hashlib.sha256(code.co_code + repr(code.co_consts).encode()
                                + repr(code.co_names).encode()).hexdigest()[:20]
        fn._set_uuid(f"pilotwave-stable:{py.__module__}.{py.__qualname__}:"
                     f"{st.st_mtime_ns}:{st.st_size}:{digest}")
    except Exception:  # pragma: no cover - a numba without the hook: recompile per process
        return
