"""The batch kernel in SIMD lanes: L trajectories side by side in one core's vector registers.

``dopri5.integrate_kernel`` integrates one trajectory; its inner loops run over the 2 or 4
state components, too short for SIMD, and one trajectory per core leaves the core waiting on
the latency of each operation. Here a worker holds L trajectories (lanes) in
structure-of-arrays form, one flat float64 buffer ``W`` in which row ``r`` of lane ``l`` is
``W[r L + l]``, and every inner loop is ``for l in range(L)``, which LLVM vectorises (rows are a
compile-time constant apart, so it can prove they do not alias).

* Each lane has its own time, step size, error control and accept/reject decision; the
  decisions are selects, not branches, so every lane runs the same instructions.
* The arithmetic is the scalar kernel's, expression for expression: the stage helpers and the
  controller of ``dopri5``, the model's equations through its strided ``rhs_at``/``jvp_at``
  (the scalar ``rhs`` is ``rhs_at`` with stride 1; the models are listed in LANE_MODELS; with
  the variational equations ``rhs_jvp_at``, both with one ``sin_cos`` per argument), ``sincos.sin``/``cos`` and
  ``explog.log``/``exp``, which vectorise where glibc's functions would not, and no fastmath.
  So a lane gives bitwise the results of ``integrate_kernel`` for the same trajectory,
  whatever the lane count, the block size, the thread count or the order of the points.
* The features of an accepted step are recorded by the scalar kernel's code in two parts: the
  per-step bookkeeping in lanes (the uniform samples through ``features.take_sample``, the
  window's step-end extrema through ``features.step_end_extrema``, on the accumulator rows
  ``acc[c, l]`` of the buffer), and, for the lanes whose step holds an event
  (``features.needs_events``: a checkpoint, the window's start, an extremum of X, the early
  exit's search), ``features.record_events`` lane by lane from the continuous extension
  gathered out of the rows. Together they are ``features.record_step``, to the bit.
* A lane whose trajectory ends (t_end, early exit, or a failure status) is written out and
  refilled with the next trajectory of its block on the next pass, so lanes do not idle on a
  slow neighbour; a block is a run of trajectories that one thread takes (``prange``).

Caching: this file inlines code from ``dopri5``, ``features``, ``sincos`` and ``explog``;
``solvers.cache`` stamps the compiled kernels with a hash of those sources, so they are stale
(recompiled) when any of them changes.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..model import full as _full
from ..model import lowmemory as _lowmemory
from . import features as F
from . import layout as L
from ..numerics.borrow import borrowed
from .dopri5 import (LOG_FACOLD_MIN, advance_time, all_finite, compensation, control,
                     dense_coefficients, error_term, increment, initial_step, next_step, stage2,
                     stage3, stage4, stage5, stage6, step_stop, tally)
from ..numerics.jit import inlined

LANES = 16
"""Default lane count: two 256-bit (or 512-bit) vectors per operation, the fastest measured
(benchmarks/LANES_PROBE.md: 4 and 8 lanes are latency-bound, 32 idle at the batch's end)."""
BLOCK_PER_LANE = 8
"""Default block size in trajectories per lane (a block is one thread's unit of work)."""

# The models whose equations run in lanes: (array rhs, strided rhs_at, strided jvp_at, and
# rhs_jvp_at, both with one sine-cosine reduction per argument, for the stages with the
# variational equations). A
# model's kind is its index + 1, passed as the length of a tuple (``model_token``), so that the
# equations are selected at compile time. They are named here, as globals, and inlined
# (``jit.inlined``) into the lane loops: a call that stays a call costs the vectorisation of the
# loop around it and two atomic reference-count updates per array argument (measured: a quarter
# of the kernel's time).
LANE_MODELS = ((_full.rhs, _full.rhs_at, _full.jvp_at, _full.rhs_jvp_at),
               (_lowmemory.rhs, _lowmemory.rhs_at, _lowmemory.jvp_at, _lowmemory.rhs_jvp_at))


def lane_kind(rhs) -> int:
    """The lane kernel's kind of the model with array equations ``rhs`` (0: not in lanes)."""
    for k, (r, *_) in enumerate(LANE_MODELS):
        if rhs is r:
            return k + 1
    return 0


def model_token(kind: int) -> tuple[float, ...]:
    return (0.0,) * int(kind)


@inlined
def lane_rhs(kind, Y, i, P, j, D, k, s):
    """The ``rhs_at`` of model ``kind`` (a compile-time constant: the other branch is dropped)."""
    if kind == 1:
        _full.rhs_at(Y, i, P, j, D, k, s)
    else:
        _lowmemory.rhs_at(Y, i, P, j, D, k, s)


@inlined
def lane_rhs_jvp(kind, Y, i, P, j, V, m, D, k, E, e, s):
    """The ``rhs_jvp_at`` of model ``kind``: derivative into D[k + c s], the tangent's into
    E[e + c s]."""
    if kind == 1:
        _full.rhs_jvp_at(Y, i, P, j, V, m, D, k, E, e, s)
    else:
        _lowmemory.rhs_jvp_at(Y, i, P, j, V, m, D, k, E, e, s)


# Per-lane scalars, rows after the 28 n rows of state, stages and tangent (see ``_rows``).
S_T, S_H, S_TC, S_LF, S_LREJ, S_LNF, S_LAST, S_ACC, S_ACT, S_DONE, S_STATUS, S_NACC, S_NREJ, \
    S_HMAX, S_HNEXT, S_TNEW, S_TCNEW, S_EXIT, S_EVENT = range(19)
N_SCALARS = 19


def lane_token(lanes: int) -> tuple[float, ...]:
    """The lane-count argument of the kernels: ``lanes`` zeros (a compile-time length)."""
    lanes = int(lanes)
    if not 1 <= lanes <= 64:
        raise ValueError(f"lanes must be between 1 and 64, got {lanes}")
    return (0.0,) * lanes


@inlined
def _rows(n):
    """Row offsets (in rows of L) of the buffer: state Z, compensation C, stage derivatives
    K1..K7, stage state YS, new state YN, compensated increment DC, tangent V, its stage
    derivatives V1..V7, stage tangent VS, new tangent VN, dense coefficients RC0..RC4 (filled
    for the first ``DENSE_IN_LANES`` components), the
    scalars (S_*), the feature accumulator (``features.ACC_*``: row A + c is ``acc[c]``), then
    the parameters."""
    Z = 0
    C = n
    K = 2 * n           # K_s at K + (s - 1) n
    YS = 9 * n
    YN = 10 * n
    DC = 11 * n
    V = 12 * n
    VK = 13 * n         # V_s at VK + (s - 1) n
    VS = 20 * n
    VN = 21 * n
    RC = 22 * n         # RC_q at RC + q n
    S = 27 * n
    A = S + N_SCALARS
    P = A + F.N_ACC
    return Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P


@nb.njit(cache=True, error_model="numpy")
def _refill(W, l, lanes, n, rhs, jvp, y0, p, h_max, opts, z, k1, v, v1, work, fwork):
    """Load a trajectory (initial state ``y0``, parameters ``p``) into lane ``l``: FSAL
    derivative, tangent vector and Hairer's initial step, as ``integrate_kernel`` starts."""
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P = _rows(n)
    with_lyapunov = opts.with_lyapunov
    for i in range(n):
        z[i] = y0[i]
        v[i] = 1.0 / math.sqrt(n)
    rhs(z, p, k1)
    if with_lyapunov:
        jvp(z, p, v, v1)
    h = initial_step(rhs, z, p, k1, opts.rtol, opts.atol, h_max, work, fwork)
    for i in range(n):
        W[(Z + i) * lanes + l] = z[i]
        W[(C + i) * lanes + l] = 0.0
        W[(K + i) * lanes + l] = k1[i]
        W[(V + i) * lanes + l] = v[i]
        W[(VK + i) * lanes + l] = v1[i] if with_lyapunov else 0.0
    for j in range(p.shape[0]):
        W[(P + j) * lanes + l] = p[j]
    s = S * lanes + l
    W[s + S_T * lanes] = 0.0
    W[s + S_H * lanes] = h
    W[s + S_TC * lanes] = 0.0
    W[s + S_LF * lanes] = LOG_FACOLD_MIN
    W[s + S_LREJ * lanes] = 0.0
    W[s + S_LNF * lanes] = 0.0 if all_finite(z) and all_finite(k1) else 1.0
    W[s + S_LAST * lanes] = 0.0
    W[s + S_ACC * lanes] = 0.0
    W[s + S_ACT * lanes] = 1.0
    W[s + S_DONE * lanes] = 1.0 if opts.t_end <= 0.0 else 0.0
    W[s + S_STATUS * lanes] = L.STATUS_OK
    W[s + S_NACC * lanes] = 0.0
    W[s + S_NREJ * lanes] = 0.0
    W[s + S_HMAX * lanes] = h_max
    W[s + S_EXIT * lanes] = 0.0


@inlined
def _stage_value(W, lanes, n, q, Y, K, l, i, h):
    """Component i of lane l's stage-q (2..6) value from the rows Y (state or tangent) and K
    (their stage derivatives K_1..K_5): ``dopri5.stage<q>``."""
    z = W[(Y + i) * lanes + l]
    k1 = W[(K + i) * lanes + l]
    k2 = W[(K + n + i) * lanes + l]
    k3 = W[(K + 2 * n + i) * lanes + l]
    k4 = W[(K + 3 * n + i) * lanes + l]
    k5 = W[(K + 4 * n + i) * lanes + l]
    if q == 2:
        return stage2(z, h, k1)
    if q == 3:
        return stage3(z, h, k1, k2)
    if q == 4:
        return stage4(z, h, k1, k2, k3)
    if q == 5:
        return stage5(z, h, k1, k2, k3, k4)
    return stage6(z, h, k1, k2, k3, k4, k5)


@inlined
def _stage(W, lanes, n, q, kind, with_lyapunov):
    """Stage q (2..6) of every lane: stage state from the rows, derivative into K_q (and the
    tangent's into V_q)."""
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P = _rows(n)
    if with_lyapunov:
        for l in range(lanes):
            h = W[(S + S_H) * lanes + l]
            for i in range(n):
                W[(YS + i) * lanes + l] = _stage_value(W, lanes, n, q, Z, K, l, i, h)
                W[(VS + i) * lanes + l] = _stage_value(W, lanes, n, q, V, VK, l, i, h)
            lane_rhs_jvp(kind, W, YS * lanes + l, W, P * lanes + l, W, VS * lanes + l, W,
                         (K + (q - 1) * n) * lanes + l, W, (VK + (q - 1) * n) * lanes + l, lanes)
    else:
        for l in range(lanes):
            h = W[(S + S_H) * lanes + l]
            for i in range(n):
                W[(YS + i) * lanes + l] = _stage_value(W, lanes, n, q, Z, K, l, i, h)
            lane_rhs(kind, W, YS * lanes + l, W, P * lanes + l, W, (K + (q - 1) * n) * lanes + l,
                     lanes)


DENSE_IN_LANES = 2
"""The components whose continuous extension every lane computes after a step (rows RC): x and
X, all that the samples and the extremum test read. An event lane gets all n in scalar code,
from the same rows (``_dense_row``), so the values are the same bits."""


@inlined
def _dense_row(W, lanes, n, l, i, h):
    """Component i of lane l's continuous extension (``dopri5.dense_coefficients``) from the
    rows Z, YN and K_1..K_7 of the step just taken (of length h)."""
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P = _rows(n)
    return dense_coefficients(
        W[(Z + i) * lanes + l], W[(YN + i) * lanes + l], h, W[(K + i) * lanes + l],
        W[(K + 2 * n + i) * lanes + l], W[(K + 3 * n + i) * lanes + l],
        W[(K + 4 * n + i) * lanes + l], W[(K + 5 * n + i) * lanes + l],
        W[(K + 6 * n + i) * lanes + l])


@inlined
def _increment_row(W, lanes, n, K, l, i, h):
    """Component i of lane l's 5th-order increment from the stage derivatives at rows K."""
    return increment(h, W[(K + i) * lanes + l], W[(K + 2 * n + i) * lanes + l],
                     W[(K + 3 * n + i) * lanes + l], W[(K + 4 * n + i) * lanes + l],
                     W[(K + 5 * n + i) * lanes + l])


@inlined
def _new_state(W, lanes, n, kind, with_lyapunov):
    """The 5th-order solution of every lane (compensated: DC, YN; the tangent's VN) and its
    FSAL derivative into K_7 (and V_7)."""
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P = _rows(n)
    if with_lyapunov:
        for l in range(lanes):
            h = W[(S + S_H) * lanes + l]
            for i in range(n):
                _state_row(W, lanes, n, l, i, h)
                W[(VN + i) * lanes + l] = W[(V + i) * lanes + l] + _increment_row(
                    W, lanes, n, VK, l, i, h)
            lane_rhs_jvp(kind, W, YN * lanes + l, W, P * lanes + l, W, VN * lanes + l, W,
                         (K + 6 * n) * lanes + l, W, (VK + 6 * n) * lanes + l, lanes)
    else:
        for l in range(lanes):
            h = W[(S + S_H) * lanes + l]
            for i in range(n):
                _state_row(W, lanes, n, l, i, h)
            lane_rhs(kind, W, YN * lanes + l, W, P * lanes + l, W, (K + 6 * n) * lanes + l,
                     lanes)


@inlined
def _state_row(W, lanes, n, l, i, h):
    """Component i of lane l's compensated 5th-order step: the increment less the carried
    compensation into DC, the new state into YN."""
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P = _rows(n)
    dc = _increment_row(W, lanes, n, K, l, i, h) - W[(C + i) * lanes + l]
    W[(DC + i) * lanes + l] = dc
    W[(YN + i) * lanes + l] = W[(Z + i) * lanes + l] + dc


# A loop over the n components inside a lane loop keeps the lane loop from vectorising unless
# LLVM unrolls it first, which it did not for the loops of the tangent's renormalisation (a
# reduction and conditional stores: that loop ran scalar, an eighth of the kernel's time with
# the exponent; benchmarks/RESULTS.md). The two helpers below unroll their component loop by
# hand: n is a compile-time constant, so the tests on it fold away, and a component loop
# remains only for n > 4 (no lane model has more).
@inlined
def _picked(W, lanes, l, accept, i, new, old):
    """Component i of lane l from rows ``new`` when ``accept``, else from rows ``old``."""
    a = W[(new + i) * lanes + l]
    b = W[(old + i) * lanes + l]
    return a if accept else b


@inlined
def _norm2(W, lanes, n, l, accept, new, old):
    """The squared norm of lane l's n-vector ``_picked`` from rows new / old, summed in
    component order (the scalar kernel's)."""
    v = _picked(W, lanes, l, accept, 0, new, old)
    s = 0.0 + v * v
    if n > 1:
        v = _picked(W, lanes, l, accept, 1, new, old)
        s += v * v
    if n > 2:
        v = _picked(W, lanes, l, accept, 2, new, old)
        s += v * v
    if n > 3:
        v = _picked(W, lanes, l, accept, 3, new, old)
        s += v * v
    for i in range(4, n):
        v = _picked(W, lanes, l, accept, i, new, old)
        s += v * v
    return s


@inlined
def _scaled_rows(W, lanes, n, l, accept, out, new, old, scale):
    """Rows ``out`` of lane l := the n-vector ``_picked`` from rows new / old, times scale."""
    W[out * lanes + l] = _picked(W, lanes, l, accept, 0, new, old) * scale
    if n > 1:
        W[(out + 1) * lanes + l] = _picked(W, lanes, l, accept, 1, new, old) * scale
    if n > 2:
        W[(out + 2) * lanes + l] = _picked(W, lanes, l, accept, 2, new, old) * scale
    if n > 3:
        W[(out + 3) * lanes + l] = _picked(W, lanes, l, accept, 3, new, old) * scale
    for i in range(4, n):
        W[(out + i) * lanes + l] = _picked(W, lanes, l, accept, i, new, old) * scale


@nb.njit(cache=True, error_model="numpy")
def integrate_block(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, lo, hi, step, dim, lane,
                    model):
    """Integrate rows lo, lo + step, ... below hi of ``Y`` (in place: final states) in
    len(lane) lanes (a strided block: every block gets a sample of the whole batch, so that
    the threads' blocks take similar times whatever the order of the points); the
    arguments are those of ``dopri5.integrate_batch_kernel`` plus the lane token and the
    model token (``model_token(lane_kind(rhs))``)."""
    n = len(dim)
    t_end = opts.t_end
    rtol = opts.rtol
    atol = opts.atol
    with_lyapunov = opts.with_lyapunov
    t_window = opts.t_window
    t_half = t_window + 0.5 * (t_end - t_window)
    dt_out = opts.dt_out
    kind = len(model)
    lanes = len(lane)
    Z, C, K, YS, YN, DC, V, VK, VS, VN, RC, S, A, P0 = _rows(n)
    n_p = P.shape[1]
    W = np.zeros((P0 + n_p) * lanes)
    idx = np.full(lanes, -1, np.int64)
    acc = W[A * lanes:(A + F.N_ACC) * lanes].reshape((F.N_ACC, lanes))   # acc[c, l]: row A + c
    detect = opts.exit_tol > 0.0
    dring = np.empty((lanes, F.EXIT_RING if detect else 0, n + 1))
    no_samples = np.empty((0, n))
    # scalar scratch: a lane's state, derivative, tangent, continuous extension
    z = np.empty(n)
    k1 = np.empty(n)
    v = np.empty(n)
    v1 = np.empty(n)
    work = np.empty(n)
    fwork = np.empty(n)
    yn = np.empty(n)
    rc = np.empty((5, n))
    roots = np.empty(6)
    signs = np.empty(6)
    # the arrays of the per-step feature call, without reference counts (see ``borrow``)
    acc_b, FEATS_b, RINGS_b, dring_b, z_b, yn_b, rc_b, roots_b, signs_b = (
        borrowed(acc), borrowed(FEATS), borrowed(RINGS), borrowed(dring), borrowed(z),
        borrowed(yn), borrowed(rc), borrowed(roots), borrowed(signs))

    nxt = np.int64(lo)        # (a prange index is unsigned: int64 + uint64 is float64)
    step = np.int64(step)
    active = 0
    for l in range(lanes):
        if nxt < hi:
            _refill(W, l, lanes, n, rhs, jvp, Y[nxt], P[nxt], H_MAX[nxt], opts, z, k1, v, v1,
                    work, fwork)
            F.features_start(acc, l, FEATS, nxt, RINGS, no_samples, Y[nxt], opts)
            idx[l] = nxt
            nxt += step
            active += 1
    while active > 0:
        # ---- lanes that stop before this attempt (step budget, underflow) or have ended
        n_done = 0
        for l in range(lanes):
            s = S * lanes + l
            status = step_stop(W[s + S_T * lanes], W[s + S_H * lanes], t_end,
                               W[s + S_NACC * lanes] + W[s + S_NREJ * lanes], opts.max_steps,
                               W[s + S_LNF * lanes] != 0.0)
            live = W[s + S_ACT * lanes] != 0.0
            stop = live and W[s + S_DONE * lanes] == 0.0 and status != L.STATUS_OK
            W[s + S_STATUS * lanes] = status if stop else W[s + S_STATUS * lanes]
            done = live and (stop or W[s + S_DONE * lanes] != 0.0)
            W[s + S_DONE * lanes] = 1.0 if done else 0.0
            n_done += 1 if done else 0
        if n_done > 0:
            for l in range(lanes):
                s = S * lanes + l
                if W[s + S_DONE * lanes] == 0.0:
                    continue
                j = idx[l]
                for i in range(n):
                    Y[j, i] = W[(Z + i) * lanes + l]
                F.features_finish(acc, dring, l, FEATS, j, RINGS, Y[j, 0],
                                  W[s + S_STATUS * lanes], W[s + S_NACC * lanes],
                                  W[s + S_NREJ * lanes], W[s + S_T * lanes], opts)
                if nxt < hi:
                    _refill(W, l, lanes, n, rhs, jvp, Y[nxt], P[nxt], H_MAX[nxt], opts, z, k1,
                            v, v1, work, fwork)
                    F.features_start(acc, l, FEATS, nxt, RINGS, no_samples, Y[nxt], opts)
                    idx[l] = nxt
                    nxt += step
                else:
                    W[s + S_ACT * lanes] = 0.0
                    W[s + S_DONE * lanes] = 0.0
                    active -= 1
            continue        # the refilled lanes are checked before their first attempt
        # ---- the last step is clipped to end exactly at t_end
        for l in range(lanes):
            s = S * lanes + l
            t = W[s + S_T * lanes]
            h = W[s + S_H * lanes]
            last = t + h >= t_end
            W[s + S_H * lanes] = (t_end - t) + W[s + S_TC * lanes] if last else h
            W[s + S_LAST * lanes] = 1.0 if last else 0.0
        # ---- stages 2-6, then the 5th-order solution and the FSAL stage
        _stage(W, lanes, n, 2, kind, with_lyapunov)
        _stage(W, lanes, n, 3, kind, with_lyapunov)
        _stage(W, lanes, n, 4, kind, with_lyapunov)
        _stage(W, lanes, n, 5, kind, with_lyapunov)
        _stage(W, lanes, n, 6, kind, with_lyapunov)
        _new_state(W, lanes, n, kind, with_lyapunov)
        # ---- error norm, controller, and the accepted step's time and continuous extension
        for l in range(lanes):
            s = S * lanes + l
            h = W[s + S_H * lanes]
            esum = 0.0
            for i in range(n):
                esum += error_term(W[(Z + i) * lanes + l], W[(YN + i) * lanes + l], h,
                                   W[(K + i) * lanes + l], W[(K + 2 * n + i) * lanes + l],
                                   W[(K + 3 * n + i) * lanes + l],
                                   W[(K + 4 * n + i) * lanes + l],
                                   W[(K + 5 * n + i) * lanes + l],
                                   W[(K + 6 * n + i) * lanes + l], rtol, atol)
            ok, nonfinite, h_next, lf_next = control(esum / n, W[s + S_LF * lanes], h)
            live = W[s + S_ACT * lanes] != 0.0
            accept, reject, n_acc, n_rej = tally(live, ok, W[s + S_NACC * lanes],
                                                 W[s + S_NREJ * lanes])
            t_new, tc_new = advance_time(W[s + S_T * lanes], W[s + S_TC * lanes], h,
                                         W[s + S_LAST * lanes] != 0.0, t_end)
            W[s + S_TNEW * lanes] = t_new
            W[s + S_TCNEW * lanes] = tc_new
            W[s + S_ACC * lanes] = 1.0 if accept else 0.0
            W[s + S_HNEXT * lanes] = h_next
            W[s + S_H * lanes] = h_next if reject else h
            W[s + S_LF * lanes] = lf_next if accept else W[s + S_LF * lanes]
            W[s + S_LNF * lanes] = (1.0 if nonfinite else 0.0) if live else W[s + S_LNF * lanes]
            W[s + S_LREJ * lanes] = 1.0 if reject else W[s + S_LREJ * lanes]
            W[s + S_NACC * lanes] = n_acc
            W[s + S_NREJ * lanes] = n_rej
            for i in range(DENSE_IN_LANES):
                c0, c1, c2, c3, c4 = _dense_row(W, lanes, n, l, i, h)
                W[(RC + i) * lanes + l] = c0
                W[(RC + n + i) * lanes + l] = c1
                W[(RC + 2 * n + i) * lanes + l] = c2
                W[(RC + 3 * n + i) * lanes + l] = c3
                W[(RC + 4 * n + i) * lanes + l] = c4
        # ---- features of the accepted steps: the uniform samples in lanes (``record_samples``,
        # one pass per sample, while any lane has one due; branch-free, so that it vectorises)
        due_any = 1
        while due_any > 0:
            due_any = 0
            for l in range(lanes):
                s = S * lanes + l
                t = W[s + S_T * lanes]
                h = W[s + S_H * lanes]
                accept = W[s + S_ACC * lanes] != 0.0
                t_new = W[s + S_TNEW * lanes]
                i_out = W[(A + F.ACC_I_OUT) * lanes + l]
                n_grid = W[(A + F.ACC_N_GRID) * lanes + l]
                sum_run = W[(A + F.ACC_SUM_RUN) * lanes + l]
                cnt_run = W[(A + F.ACC_CNT_RUN) * lanes + l]
                sum_win = W[(A + F.ACC_SUM_WIN) * lanes + l]
                cnt_win = W[(A + F.ACC_CNT_WIN) * lanes + l]
                xmin = W[(A + F.ACC_XMIN) * lanes + l]
                xmax = W[(A + F.ACC_XMAX) * lanes + l]
                due = accept & F.sample_due(i_out, n_grid, dt_out, t_new)
                ts = i_out * dt_out
                th = F.sample_theta(ts, t, h)
                vs = F.dense_at(W[(RC + 1) * lanes + l], W[(RC + n + 1) * lanes + l],
                                W[(RC + 2 * n + 1) * lanes + l], W[(RC + 3 * n + 1) * lanes + l],
                                W[(RC + 4 * n + 1) * lanes + l], th)
                xs = F.dense_at(W[RC * lanes + l], W[(RC + n) * lanes + l],
                                W[(RC + 2 * n) * lanes + l], W[(RC + 3 * n) * lanes + l],
                                W[(RC + 4 * n) * lanes + l], th)
                s_run, c_run, s_win, c_win, x_lo, x_hi = F.take_sample(
                    ts, vs, xs, t_window, sum_run, cnt_run, sum_win, cnt_win, xmin, xmax)
                W[(A + F.ACC_SUM_RUN) * lanes + l] = s_run if due else sum_run
                W[(A + F.ACC_CNT_RUN) * lanes + l] = c_run if due else cnt_run
                W[(A + F.ACC_SUM_WIN) * lanes + l] = s_win if due else sum_win
                W[(A + F.ACC_CNT_WIN) * lanes + l] = c_win if due else cnt_win
                W[(A + F.ACC_XMIN) * lanes + l] = x_lo if due else xmin
                W[(A + F.ACC_XMAX) * lanes + l] = x_hi if due else xmax
                W[(A + F.ACC_I_OUT) * lanes + l] = i_out + 1.0 if due else i_out
                due_any += 1 if due else 0
        # ---- the rest of ``record_step``: the step-end extrema in lanes, where nothing else
        # happens in the step (``needs_events`` False: then this is ``record_events`` to the
        # bit), else ``record_events`` itself, lane by lane
        n_events = 0
        for l in range(lanes):
            s = S * lanes + l
            t = W[s + S_T * lanes]
            h = W[s + S_H * lanes]
            accept = W[s + S_ACC * lanes] != 0.0
            t_new = W[s + S_TNEW * lanes]
            v_start = W[(Z + 1) * lanes + l]
            x_new = W[YN * lanes + l]
            v_new = W[(YN + 1) * lanes + l]
            t_ck = W[(A + F.ACC_T_CK) * lanes + l]
            i_ck = W[(A + F.ACC_I_CK) * lanes + l]
            confirming = W[(A + F.ACC_CONFIRMING) * lanes + l] != 0.0
            xmin = W[(A + F.ACC_XMIN) * lanes + l]
            xmax = W[(A + F.ACC_XMAX) * lanes + l]
            vmin = W[(A + F.ACC_VMIN) * lanes + l]
            vmax = W[(A + F.ACC_VMAX) * lanes + l]
            early = W[(A + F.ACC_EARLY) * lanes + l]
            late = W[(A + F.ACC_LATE) * lanes + l]
            extremum = F.slope_has_roots(
                W[(RC + n + 1) * lanes + l], W[(RC + 2 * n + 1) * lanes + l],
                W[(RC + 3 * n + 1) * lanes + l], W[(RC + 4 * n + 1) * lanes + l], 0.0,
                F.extremum_range(t, h, t_window))
            event = accept & F.needs_events(t_ck, i_ck, confirming, t, t_new, t_window,
                                            extremum, detect, v_start, v_new)
            quiet = accept & (not event)
            x_lo, x_hi, v_lo, v_hi, e_hi, l_hi = F.step_end_extrema(
                t_new, t_window, t_half, x_new, v_new, xmin, xmax, vmin, vmax, early, late)
            W[(A + F.ACC_XMIN) * lanes + l] = x_lo if quiet else xmin
            W[(A + F.ACC_XMAX) * lanes + l] = x_hi if quiet else xmax
            W[(A + F.ACC_VMIN) * lanes + l] = v_lo if quiet else vmin
            W[(A + F.ACC_VMAX) * lanes + l] = v_hi if quiet else vmax
            W[(A + F.ACC_EARLY) * lanes + l] = e_hi if quiet else early
            W[(A + F.ACC_LATE) * lanes + l] = l_hi if quiet else late
            W[s + S_EVENT * lanes] = 1.0 if event else 0.0
            W[s + S_EXIT * lanes] = 0.0
            n_events += 1 if event else 0
        for l in range(lanes if n_events > 0 else 0):
            s = S * lanes + l
            if W[s + S_EVENT * lanes] == 0.0:
                continue
            h = W[s + S_H * lanes]
            for i in range(n):
                z_b[i] = W[(Z + i) * lanes + l]
                yn_b[i] = W[(YN + i) * lanes + l]
                rc_b[0, i], rc_b[1, i], rc_b[2, i], rc_b[3, i], rc_b[4, i] = _dense_row(
                    W, lanes, n, l, i, h)
            j = idx[l]
            exited = F.record_events(acc_b, dring_b, l, rc_b, z_b, yn_b, W[s + S_T * lanes],
                                     W[s + S_TNEW * lanes], W[s + S_H * lanes],
                                     W[s + S_LAST * lanes] != 0.0, opts, FEATS_b, RINGS_b, j,
                                     roots_b, signs_b, WL[j])
            W[s + S_EXIT * lanes] = 1.0 if exited else 0.0
        # ---- renormalise the tangent vectors of the accepted lanes (before t and h move on);
        # the Lyapunov sums are the accumulator's rows (reset by ``features.features_start``).
        # Branch-free, its component loops unrolled (``_norm2``, ``_scaled_rows``), so that it
        # vectorises; a rejected lane keeps its rows (times 1.0, which is exact) and its sums
        if with_lyapunov:
            for l in range(lanes):
                s = S * lanes + l
                accept = W[s + S_ACC * lanes] != 0.0
                lsum0 = W[(A + F.ACC_LYAP_SUM) * lanes + l]
                ltime0 = W[(A + F.ACC_LYAP_TIME) * lanes + l]
                ok0 = W[(A + F.ACC_TANGENT_OK) * lanes + l]
                lsum, ltime, ok, scale = F.tangent_growth(
                    math.sqrt(_norm2(W, lanes, n, l, accept, VN, V)), W[s + S_T * lanes],
                    W[s + S_TNEW * lanes], W[s + S_H * lanes], opts.t_window, lsum0, ltime0,
                    ok0 != 0.0)
                scale = scale if accept else 1.0
                _scaled_rows(W, lanes, n, l, accept, V, VN, V, scale)
                _scaled_rows(W, lanes, n, l, accept, VK, VK + 6 * n, VK, scale)
                ok1 = 1.0 if ok else 0.0
                W[(A + F.ACC_LYAP_SUM) * lanes + l] = lsum if accept else lsum0
                W[(A + F.ACC_LYAP_TIME) * lanes + l] = ltime if accept else ltime0
                W[(A + F.ACC_TANGENT_OK) * lanes + l] = ok1 if accept else ok0
        # ---- advance the accepted lanes (FSAL)
        for l in range(lanes):
            s = S * lanes + l
            accept = W[s + S_ACC * lanes] != 0.0
            for i in range(n):
                zi = W[(Z + i) * lanes + l]
                yni = W[(YN + i) * lanes + l]
                if accept:
                    W[(C + i) * lanes + l] = compensation(zi, yni, W[(DC + i) * lanes + l])
                    W[(Z + i) * lanes + l] = yni
                    W[(K + i) * lanes + l] = W[(K + 6 * n + i) * lanes + l]
            h = W[s + S_H * lanes]
            ended = accept and (W[s + S_LAST * lanes] != 0.0 or W[s + S_EXIT * lanes] != 0.0)
            lrej = W[s + S_LREJ * lanes] != 0.0
            h_next = W[s + S_HNEXT * lanes]
            h_acc = next_step(h_next, h, lrej, W[s + S_HMAX * lanes])
            go_on = accept and not ended
            W[s + S_H * lanes] = h_acc if go_on else h
            W[s + S_LREJ * lanes] = 0.0 if go_on else W[s + S_LREJ * lanes]
            if accept:
                W[s + S_T * lanes] = W[s + S_TNEW * lanes]
                W[s + S_TC * lanes] = W[s + S_TCNEW * lanes]
            W[s + S_DONE * lanes] = 1.0 if ended else W[s + S_DONE * lanes]


@nb.njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def integrate_lanes_kernel(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, block, dim, lane, model):
    """``integrate_block`` over blocks of about ``block`` rows (block b: rows b, b + n_blocks,
    ...) in a ``prange`` loop."""
    N = Y.shape[0]
    n_blocks = (N + block - 1) // block
    for b in nb.prange(n_blocks):
        integrate_block(rhs, jvp, Y, P, H_MAX, opts, FEATS, RINGS, WL, b, N, n_blocks, dim, lane,
                        model)
