"""The Dormand-Prince 5(4) kernel: one trajectory, features computed while integrating, and
the arithmetic of a step that the lane kernel (``lanes``) shares with it.

This is the only integration method in pilotwave. It is the method of MATLAB's ode45 (the paper's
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
call ``integrate_kernel`` directly, with ``dim_token(n)`` as the last argument. Every expression
of a step is a pointwise helper here (``stage2``..``stage6``, ``increment``, ``error_term``,
``dense_coefficients``, ``control``, ``step_stop``) and what is recorded per accepted step lives
in ``features``, so that the lane kernel, which calls the same helpers, gives bitwise the same
results. The sine of the models and the controller's log and exp are ``sincos``/``explog``
(vectorisable, at most 1 ulp from glibc).

Speed (benchmarks/RESULTS.md has the numbers and commands). The state dimension is a
compile-time constant: ``integrate_kernel`` takes a tuple of ``n`` zeros (``dim_token``) whose
length numba knows at compile time, so LLVM unrolls every loop over the state; the tangent
vector has its own arrays, so no array views are made per stage; the step controller uses one
log and one exp instead of a sqrt and two ``pow``; the search for interior extrema of X is
skipped when a bound proves the slope polynomial has no root in the step. Arithmetic is IEEE
(no fastmath).

Caching. Numba's on-disk cache only watches the source file of the cached function (not
``features``, ``sincos``, ``explog`` or ``layout``'s constants, which are compiled in):
``solvers.cache`` stamps every cached kernel with a hash of all sources of ``numerics``,
``solvers`` and ``model``. Numba keys a compiled function by its argument types, and the type of a jitted
function passed as an argument (``rhs``, ``jvp``) contains a per-process random identity, so
without help every new process recompiles the kernel (~10-20 s) and the cache grows by one
entry per process. ``integrate`` and ``batch.integrate_batch`` first give ``rhs`` and ``jvp`` a
deterministic identity (``cache.stabilise_cache_identity``: module, name, a hash of the source file's
contents and of the bytecode; not the file's time, so that reinstalling the same sources, which
rewrites the files, keeps every compiled kernel), after which the cache hits.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import features as F
from . import layout as L
from .cache import stabilise_cache_identity
from ..numerics.borrow import borrowed
from ..numerics.explog import exp, log
from ..numerics.jit import inlined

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

INV_FAC_MIN = 1.0 / FAC_MIN
INV_FAC_MAX = 1.0 / FAC_MAX
EPS16 = 16.0 * 2.220446049250313e-16   # step-size underflow: h below 16 ulp of t

# ---- The arithmetic of a step, one component at a time. Both kernels (this one and the lane
# kernel, ``lanes``) evaluate exactly these expressions, so they give bitwise the same results.


@inlined
def stage2(z, h, k1):
    return z + h * A21 * k1


@inlined
def stage3(z, h, k1, k2):
    return z + h * (A31 * k1 + A32 * k2)


@inlined
def stage4(z, h, k1, k2, k3):
    return z + h * (A41 * k1 + A42 * k2 + A43 * k3)


@inlined
def stage5(z, h, k1, k2, k3, k4):
    return z + h * (A51 * k1 + A52 * k2 + A53 * k3 + A54 * k4)


@inlined
def stage6(z, h, k1, k2, k3, k4, k5):
    return z + h * (A61 * k1 + A62 * k2 + A63 * k3 + A64 * k4 + A65 * k5)


@inlined
def increment(h, k1, k3, k4, k5, k6):
    """The 5th-order increment of one component (y_new = z + increment)."""
    return h * (B1 * k1 + B3 * k3 + B4 * k4 + B5 * k5 + B6 * k6)


@inlined
def error_term(z, ynew, h, k1, k3, k4, k5, k6, k7, rtol, atol):
    """One component's term of the squared RMS error norm (Hairer's). The 0 * ynew is +-0 for a
    finite state and NaN otherwise: the sum stays bitwise the same unless ynew is not finite."""
    sk = atol + rtol * max(abs(z), abs(ynew))
    e = h * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7)
    return (e / sk) ** 2 + 0.0 * ynew


@inlined
def dense_coefficients(z, ynew, h, k1, k3, k4, k5, k6, k7):
    """The five coefficients of one component's continuous extension (``features.dense_value``)."""
    dy = ynew - z
    bspl = h * k1 - dy
    return (z, dy, bspl, dy - h * k7 - bspl,
            h * (D1 * k1 + D3 * k3 + D4 * k4 + D5 * k5 + D6 * k6 + D7 * k7))


@inlined
def control(err2, lfacold, h):
    """Hairer's PI controller, branch-free: from the squared error norm ``err2`` of a step of
    length h, returns (accepted, non-finite, next step, next log facold).

    fac = err^EXPO1 / facold^BETA is one exp of logarithms (one log and one exp instead of a
    sqrt and two pow). A rejected step shrinks by min(1/FAC_MIN, err^EXPO1 / SAFETY) (Hairer's
    rule; the lower clip is then inactive, so both cases share one formula); a non-finite error
    (a stage left the finite numbers) shrinks it by FAC_MIN.
    """
    finite = err2 - err2 == 0.0
    accept = finite and not err2 > 1.0
    lerr = 0.5 * log(err2)
    ex = exp(EXPO1 * lerr - (BETA * lfacold if accept else 0.0))
    h_next = h / max(INV_FAC_MAX, min(INV_FAC_MIN, ex / SAFETY)) if finite else h * FAC_MIN
    return accept, not finite, h_next, (max(lerr, LOG_FACOLD_MIN) if accept else lfacold)


@inlined
def all_finite(y):
    """True when every component of the vector ``y`` is finite (a start whose state or
    derivative is not ends as STATUS_NONFINITE, not as a step-size underflow)."""
    ok = True
    for i in range(y.shape[0]):
        ok = ok and y[i] - y[i] == 0.0
    return ok


@inlined
def step_stop(t, h, t_end, steps, max_steps, last_nonfinite):
    """The status that ends a trajectory before its next attempt (STATUS_OK: go on): the step
    budget, or a step-size underflow (h below 16 ulp of t, of min(1, t_end) at the start, or h
    = 0/NaN), reported as non-finite when the last attempt was."""
    if steps >= max_steps:
        return L.STATUS_MAX_STEPS
    if not h > EPS16 * max(abs(t), min(1.0, t_end)):
        return L.STATUS_NONFINITE if last_nonfinite else L.STATUS_UNDERFLOW
    return L.STATUS_OK


# ---- The tail of an attempted step (accept/reject tallies, the Kahan-compensated time and state,
# the next step size), shared by both kernels like the stages above.


@inlined
def tally(live, ok, n_acc, n_rej):
    """(accepted, rejected, new counts) of an attempt that the controller judged ``ok``;
    a lane that is not ``live`` counts as neither."""
    accept = live and ok
    reject = live and not ok
    return accept, reject, n_acc + (1.0 if accept else 0.0), n_rej + (1.0 if reject else 0.0)


@inlined
def advance_time(t, tcomp, h, last, t_end):
    """(t_new, its Kahan compensation) after an accepted step of length h from t: t_end
    exactly on the last step (t - tcomp is the exact sum of the steps)."""
    dt_c = h - tcomp
    t_new = t + dt_c
    return (t_end, tcomp) if last else (t_new, (t_new - t) - dt_c)


@inlined
def compensation(z, ynew, dcomp):
    """The Kahan compensation of one state component after the step z -> ynew whose
    compensated increment was ``dcomp`` (what the addition lost)."""
    return (ynew - z) - dcomp


@inlined
def next_step(h_next, h, last_rejected, h_max):
    """The step after an accepted one: the controller's proposal, no longer than the accepted
    step when the attempt before it was rejected (Hairer), and at most h_max."""
    return min(min(h_next, h) if last_rejected else h_next, h_max)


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


@nb.njit(cache=True, nogil=True, error_model="numpy")
def integrate_kernel(rhs, jvp, y, p, h_max, opts, samples, FEATS, RINGS, j, wavelength, dim):
    """Integrate ``y`` (in place, the final state) from t = 0 to ``opts.t_end``, with
    parameters ``p`` and steps no longer than ``h_max``.

    opts    : the ``options.KernelOptions`` record (tolerances, times, step budget, flags)
    samples : (n_out, n) array filled with the state at t_i = i * dt_out (n_out may be 0)
    FEATS   : (., N_FEATURES) feature vectors (``layout``), of which row j is this trajectory's
    RINGS   : (., K, n + 1) ring buffers of the last K local maxima of X on the window, rows
              (t, y...) with x unwrapped, row j this trajectory's; FEATS[j, N_MAXIMA] counts
              all maxima found
    opts.exit_tol > 0 switches the early exit on (only without samples): once the last
              EXIT_RING maxima repeat with period p to ``exit_tol``
              (``features.settled_period``), one more period is integrated for the orbit's
              extrema, and the window features are completed from the periodic orbit
              (``features.complete_periodic``); feats[T_FINAL] is then the exit time. 0:
              integrate to t_end (the results do not depend on this code)
    wavelength: the potential's period 2 pi/B (inf: none), for the early exit's shift test
    dim     : ``dim_token(n)``: a tuple of n zeros, whose length is a compile-time constant so
              that every loop over the state is unrolled, or the empty tuple, for a state
              length known only at run time (one compiled kernel for all such lengths)
    """
    n = len(dim) if len(dim) > 0 else y.shape[0]
    t_end = opts.t_end
    rtol = opts.rtol
    atol = opts.atol
    with_lyapunov = opts.with_lyapunov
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
    acc = np.empty((F.N_ACC, 1))
    F.features_start(acc, 0, FEATS, j, RINGS, samples, y, opts)
    roots = np.empty(6)         # slope roots of X in a step: [0, 3) window part, [3, 6) before
    signs = np.empty(6)
    detect = opts.exit_tol > 0.0 and samples.shape[0] == 0
    dring = np.empty((1, F.EXIT_RING if detect else 0, n + 1))
    lyap_sum = 0.0
    lyap_time = 0.0
    tangent_ok = True
    # the arrays of the per-step feature call, without reference counts (see ``borrow``)
    acc_b, FEATS_b, RINGS_b, dring_b, z_b, ynew_b, rc_b, roots_b, signs_b, samples_b = (
        borrowed(acc), borrowed(FEATS), borrowed(RINGS), borrowed(dring), borrowed(z),
        borrowed(ynew), borrowed(rc), borrowed(roots), borrowed(signs), borrowed(samples))

    # FSAL derivative at the start
    rhs(z, p, k1)
    if with_lyapunov:
        jvp(z, p, zv, v1)

    h = initial_step(rhs, z, p, k1, rtol, atol, h_max, ys, k2)
    t = 0.0
    tcomp = 0.0      # Kahan compensation of t: sample times do not drift over 1e5 steps
    status = L.STATUS_OK
    accepted = 0.0
    rejected = 0.0
    lfacold = LOG_FACOLD_MIN  # log of Hairer's facold, max(err_previous, 1e-4)
    last_rejected = False
    last_nonfinite = not (all_finite(z) and all_finite(k1))    # a start that is not finite
    done = t_end <= 0.0

    while not done:
        status = step_stop(t, h, t_end, accepted + rejected, opts.max_steps, last_nonfinite)
        if status != L.STATUS_OK:
            break
        last = False
        if t + h >= t_end:
            h = (t_end - t) + tcomp     # the time still to go (t - tcomp is the exact sum)
            last = True

        # ---- the seven stages (the 7th is the FSAL derivative at the new point)
        for i in range(n):
            ys[i] = stage2(z[i], h, k1[i])
        rhs(ys, p, k2)
        if with_lyapunov:
            for i in range(n):
                vs[i] = stage2(zv[i], h, v1[i])
            jvp(ys, p, vs, v2)
        for i in range(n):
            ys[i] = stage3(z[i], h, k1[i], k2[i])
        rhs(ys, p, k3)
        if with_lyapunov:
            for i in range(n):
                vs[i] = stage3(zv[i], h, v1[i], v2[i])
            jvp(ys, p, vs, v3)
        for i in range(n):
            ys[i] = stage4(z[i], h, k1[i], k2[i], k3[i])
        rhs(ys, p, k4)
        if with_lyapunov:
            for i in range(n):
                vs[i] = stage4(zv[i], h, v1[i], v2[i], v3[i])
            jvp(ys, p, vs, v4)
        for i in range(n):
            ys[i] = stage5(z[i], h, k1[i], k2[i], k3[i], k4[i])
        rhs(ys, p, k5)
        if with_lyapunov:
            for i in range(n):
                vs[i] = stage5(zv[i], h, v1[i], v2[i], v3[i], v4[i])
            jvp(ys, p, vs, v5)
        for i in range(n):
            ys[i] = stage6(z[i], h, k1[i], k2[i], k3[i], k4[i], k5[i])
        rhs(ys, p, k6)
        if with_lyapunov:
            for i in range(n):
                vs[i] = stage6(zv[i], h, v1[i], v2[i], v3[i], v4[i], v5[i])
            jvp(ys, p, vs, v6)
        # 5th-order solution; the state part with compensated summation
        for i in range(n):
            dcomp[i] = increment(h, k1[i], k3[i], k4[i], k5[i], k6[i]) - comp[i]
            ynew[i] = z[i] + dcomp[i]
        rhs(ynew, p, k7)
        if with_lyapunov:
            for i in range(n):
                vnew[i] = zv[i] + increment(h, v1[i], v3[i], v4[i], v5[i], v6[i])
            jvp(ynew, p, vnew, v7)

        # ---- error estimate on the physical state, and the controller
        esum = 0.0
        for i in range(n):
            esum += error_term(z[i], ynew[i], h, k1[i], k3[i], k4[i], k5[i], k6[i], k7[i],
                               rtol, atol)
        ok, last_nonfinite, h_next, lfacold_next = control(esum / n, lfacold, h)
        accept, _, accepted, rejected = tally(True, ok, accepted, rejected)
        if not accept:
            last_rejected = True
            h = h_next
            continue
        lfacold = lfacold_next
        t_new, tcomp = advance_time(t, tcomp, h, last, t_end)
        for i in range(n):
            comp[i] = compensation(z[i], ynew[i], dcomp[i])
            c0, c1, c2, c3, c4 = dense_coefficients(z[i], ynew[i], h, k1[i], k3[i], k4[i],
                                                    k5[i], k6[i], k7[i])
            rc[0, i] = c0
            rc[1, i] = c1
            rc[2, i] = c2
            rc[3, i] = c3
            rc[4, i] = c4
        exited = F.record_step(acc_b, dring_b, 0, rc_b, z_b, ynew_b, t, t_new, h, last, opts,
                               samples_b, FEATS_b, RINGS_b, j, roots_b, signs_b, wavelength)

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
            lyap_sum, lyap_time, tangent_ok, scale = F.tangent_growth(
                math.sqrt(nrm), t, t_new, h, opts.t_window, lyap_sum, lyap_time, tangent_ok)
            for i in range(n):
                zv[i] *= scale
                v1[i] *= scale
        t = t_new
        if last or exited:
            done = True
        else:
            h = next_step(h_next, h, last_rejected, h_max)
            last_rejected = False

    for i in range(n):
        y[i] = z[i]
    acc[F.ACC_LYAP_SUM, 0] = lyap_sum
    acc[F.ACC_LYAP_TIME, 0] = lyap_time
    acc[F.ACC_TANGENT_OK, 0] = 1.0 if tangent_ok else 0.0
    F.features_finish(acc, dring, 0, FEATS, j, RINGS, z[0], status, accepted, rejected, t, opts)
    return status


@nb.njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def integrate_batch_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, dim):
    """``integrate_kernel`` for every row of ``Y`` in a ``prange`` loop (``batch.integrate_batch``).

    It lives in this file, not in batch.py, because numba's cache only watches the source file
    of the function it caches: compiled in batch.py, an edit here would leave a stale batch
    kernel (with the old integration code inlined) in the cache.
    """
    n = Y.shape[1]
    for j in nb.prange(Y.shape[0]):
        samples = np.empty((0, n))
        integrate_kernel(rhs, jvp, Y[j], P[j], H_MAX[j], opts, samples, FEATS, RINGS, j, WL[j],
                         dim)


# State lengths compiled with a constant dimension (the paper's two models). Every other length
# (e.g. the multi-mode model's 2 + 2M) shares one kernel with a run-time length, ~25% slower.
STATIC_DIMS = (2, 4)


def dim_token(n):
    """The dimension argument of ``integrate_kernel``: ``n`` zeros for a compile-time length
    (n in ``STATIC_DIMS``), else the empty tuple (length read from the state at run time)."""
    n = int(n)
    return (0.0,) * n if n in STATIC_DIMS else ()


def integrate(rhs, jvp, y, p, h_max, opts, samples, feats, ring):
    """Integrate one trajectory (Python entry point of ``integrate_kernel``: ``feats`` and
    ``ring`` are its row, no early exit); returns the status code."""
    if y.ndim != 1 or y.shape[0] < 2:
        raise ValueError("the state must be a vector (x, velocity, ...) of length >= 2")
    stabilise_cache_identity(rhs)
    stabilise_cache_identity(jvp)
    opts = opts._replace(exit_tol=0.0)
    return integrate_kernel(rhs, jvp, y, p, float(h_max), opts, samples, feats[None], ring[None],
                            0, np.inf, dim_token(y.shape[0]))
