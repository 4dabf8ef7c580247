"""Feasibility probe for issue 5: a structure-of-arrays "lanes" DP5 against a scalar DP5.

Imports numpy, numba and, from pilotwave's source in ../src, ``fma`` and the FMA sine
(``pilotwave/solvers/sincos.py``) and the production kernel it is timed against. Everything
for the full model, eq. (3):
x' = X, X' = sigma (Y - X + A sin(B x)), Y' = -X Z + r X - Y, Z' = X Y - Z.

* ``scalar``: a minimal scalar Dormand-Prince 5(4) with the controller of
  ``pilotwave/solvers/dopri5.py`` (FSAL, Hairer's RMS norm with sc = atol + rtol max(|y|, |y_new|),
  PI controller beta = 0.04, safety 0.9, step ratio in [0.2, 10], one log + one exp per step,
  Hairer's initial step, Kahan-compensated state and time, the same last-step clipping,
  underflow and max-step checks), no dense output, no features.
* ``lanes``: the same arithmetic for L trajectories at once, structure of arrays (one flat
  float64 array ``W``, row ``c`` of lane ``l`` at ``W[c * L + l]``, so that the rows are at
  constant distances and LLVM can prove they do not alias), every inner loop ``for l in range(L)``
  branch-free (the per-lane accept / reject / last-step / stop logic as selects); a lane whose
  trajectory ends is written out and refilled with the next initial condition (scalar code,
  only on the iterations where some lane finished).  Both kernels call the same inline
  helpers in the same order, so (no fastmath, so no FMA contraction or reassociation) a lane
  gives bitwise the results of the scalar kernel with the same sine; this is checked.
* ``poly_sin``: a branch-free sine (Cody-Waite reduction by pi/2 with a three-part 33-bit split
  of pi/2 and exact TwoSum error terms, giving a double-double reduced argument; the
  FreeBSD/fdlibm minimax kernels for sin and cos on [-pi/4, pi/4]; quadrant by selects), valid
  for |x| < 2^20 pi/2 ~ 1.6e6. Its error is measured against math.sin and a long-double sinl.

Variants of the lane loops (``--variants``): c (three loops per stage, trip count L constant),
o (trip count read at run time), f (one fused loop per stage), s (one loop around the whole
step; LLVM does not vectorise it), x (f plus the X-extremum features: V_MIN, V_MAX, maxima
count, ring buffer; vectorised sign test, scalar root search on flagged lanes), xb (x with
dopri5.py's bound test instead of the sign test). Arithmetic (``--combos``): libm, polysin,
polyall, polyfma, fmaall (explicit llvm.fma also in the tableau sums), and the timing
ablations nosin / parabola / fmaparabola (not the model). Findings: benchmarks/LANES_PROBE.md.

    NUMBA_NUM_THREADS=1 /work/venv/bin/python benchmarks/probe_lanes.py [--repeat 3]
        [--n 16] [--t-end 2000] [--ulp-n 10000000] [--tols 1e-3:1e-6,1e-8:1e-11]
        [--lanes 4,8] [--variants c,o,f] [--combos libm,polysin,polyall]
        [--skip-production] [--skip-ulp] [--asm-dir /tmp/lanes_asm]

With all defaults one run compiles 21 kernels and exceeds 3 minutes; the runs in
LANES_PROBE.md select subsets. For zmm (512-bit) code set
NUMBA_CPU_FEATURES="<llvmlite.binding.get_host_cpu_features().flatten()>,-prefer-256-bit".
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time

import numba as nb
import numpy as np
from llvmlite import ir
from numba.extending import intrinsic

SRC = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
if SRC not in sys.path:
    sys.path.insert(0, SRC)
# fma (llvm.fma.f64) and the FMA sine (formerly this probe's own poly_sin_fma; the production
# version takes the quadrant from the bits of the rounded product and keeps sin(-0.0) = -0.0).
from pilotwave.solvers.sincos import float_bits as f2i  # noqa: E402  (after the path)
from pilotwave.solvers.sincos import fma, two_sum  # noqa: E402
from pilotwave.solvers.sincos import sin as poly_sin_fma  # noqa: E402
# fdlibm's kernel coefficients, shared with poly_sin below
from pilotwave.solvers.sincos import (COS_C1 as C1, COS_C2 as C2, COS_C3 as C3,  # noqa: E402
                                      COS_C4 as C4, COS_C5 as C5, COS_C6 as C6, SIN_S1 as S1,
                                      SIN_S2 as S2, SIN_S3 as S3, SIN_S4 as S4, SIN_S5 as S5,
                                      SIN_S6 as S6)

# ---------------------------------------------------------------- DP5 constants (dopri5.py)
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                           -5103.0 / 18656.0)
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                          22.0 / 525.0, -1.0 / 40.0)
SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 10.0
BETA = 0.04
EXPO1 = 0.2 - BETA * 0.75
LOG_FACOLD_MIN = math.log(1e-4)
INV_FAC_MIN = 1.0 / FAC_MIN
INV_FAC_MAX = 1.0 / FAC_MAX
UNDERFLOW = 16.0 * 2.220446049250313e-16

ST_OK, ST_MAX_STEPS, ST_UNDERFLOW, ST_NONFINITE = 0, 1, 2, 3

# ---------------------------------------------------------------- the polynomial sine
INVPIO2 = 6.36619772367581382433e-01
PIO2_1 = 1.57079632673412561417e+00    # first 33 bits of pi/2
PIO2_2 = 6.07710050630396597660e-11    # next 33 bits
PIO2_3 = 2.02226624871116645580e-21    # next 33 bits
PIO2_3T = 8.47842766036889956997e-32   # pi/2 - PIO2_1 - PIO2_2 - PIO2_3
RND = 6755399441055744.0               # 1.5 * 2^52: (x + RND) - RND rounds to an integer


@nb.njit(inline="always", error_model="numpy")
def poly_sin(x):
    """sin(x), branch-free, for |x| < ~1.6e6 (n = round(2x/pi) < 2^20 keeps n*PIO2_k exact)."""
    fn = (x * INVPIO2 + RND) - RND
    n = np.int64(fn)
    r1 = x - fn * PIO2_1                    # exact (Sterbenz; fn * PIO2_1 exact)
    s, e1 = two_sum(r1, -(fn * PIO2_2))     # fn * PIO2_2 exact
    s2, e2 = two_sum(s, -(fn * PIO2_3))     # fn * PIO2_3 exact
    lo = (e1 + e2) - fn * PIO2_3T
    y0 = s2 + lo                            # reduced argument as y0 + y1, |y0| <= ~pi/4
    y1 = (s2 - y0) + lo
    z = y0 * y0
    w = z * z
    # fdlibm __kernel_sin(y0, y1, 1)
    rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
    v = z * y0
    ks = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1)
    # FreeBSD __kernel_cos(y0, y1)
    rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    wc = 1.0 - hz
    kc = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1))
    res = kc if (n & 1) != 0 else ks
    return -res if (n & 2) != 0 else res


@nb.njit(inline="always", error_model="numpy")
def libm_sin(x):
    return math.sin(x)


# ---------------------------------------------------------------- controller log / exp
# The controller needs log(err2) and one exp per step. libm's are calls (not vectorisable
# without SVML); these are branch-free polynomial versions (relative error ~1e-16 for the
# arguments that matter; err2 = 0 or subnormal gives a large negative log instead of -inf,
# which the step-ratio clamp turns into the same factor 10).

@intrinsic
def i2f(typingctx, n):
    sig = nb.types.float64(nb.types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return sig, codegen


LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
INVLN2 = 1.44269504088896338700e+00
LG1 = 6.666666666666735130e-01
LG2 = 3.999999999940941908e-01
LG3 = 2.857142874366239149e-01
LG4 = 2.222219843214978396e-01
LG5 = 1.818357216161805012e-01
LG6 = 1.531383769920937332e-01
LG7 = 1.479819860511658591e-01


@nb.njit(inline="always", error_model="numpy")
def poly_log(x):
    """log(x) for finite x > 0 (fdlibm e_log kernel, branch-free); x = 0 gives ~ -709."""
    bits = f2i(x)
    k = ((bits >> 52) & 0x7FF) - 1023
    m = i2f((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)     # [1, 2)
    big = m > 1.4142135623730951
    m = m * 0.5 if big else m
    k = k + 1 if big else k
    f = m - 1.0
    dk = float(k)
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (LG2 + w * (LG4 + w * LG6))
    t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)))
    R = t2 + t1
    hfsq = 0.5 * f * f
    return dk * LN2_HI - ((hfsq - (s * (hfsq + R) + dk * LN2_LO)) - f)


@nb.njit(inline="always", error_model="numpy")
def poly_exp(y):
    """exp(y) for y in [-700, 700] (y below is clamped: the result is then ~1e-304)."""
    y = max(y, -700.0)
    y = min(y, 700.0)
    fn = (y * INVLN2 + RND) - RND
    r = (y - fn * LN2_HI) - fn * LN2_LO        # |r| <= ~0.347
    p = 1.0 + r * (1.0 + r * (1.0 / 2 + r * (1.0 / 6 + r * (1.0 / 24 + r * (1.0 / 120 + r * (
        1.0 / 720 + r * (1.0 / 5040 + r * (1.0 / 40320 + r * (1.0 / 362880 + r * (
            1.0 / 3628800 + r * (1.0 / 39916800 + r * (1.0 / 479001600
                                                        + r * (1.0 / 6227020800)))))))))))))
    return p * i2f((np.int64(fn) + 1023) << 52)


@nb.njit(inline="always", error_model="numpy")
def poly_exp_fma(y):
    """poly_exp with fused multiply-adds."""
    y = max(y, -700.0)
    y = min(y, 700.0)
    fn = fma(y, INVLN2, RND) - RND
    r = fma(-fn, LN2_LO, fma(-fn, LN2_HI, y))
    p = 1.0 / 6227020800
    p = fma(p, r, 1.0 / 479001600)
    p = fma(p, r, 1.0 / 39916800)
    p = fma(p, r, 1.0 / 3628800)
    p = fma(p, r, 1.0 / 362880)
    p = fma(p, r, 1.0 / 40320)
    p = fma(p, r, 1.0 / 5040)
    p = fma(p, r, 1.0 / 720)
    p = fma(p, r, 1.0 / 120)
    p = fma(p, r, 1.0 / 24)
    p = fma(p, r, 1.0 / 6)
    p = fma(p, r, 0.5)
    p = fma(p, r, 1.0)
    p = fma(p, r, 1.0)
    return p * i2f((np.int64(fn) + 1023) << 52)


@nb.njit(inline="always", error_model="numpy")
def libm_log(x):
    return math.log(x)


@nb.njit(inline="always", error_model="numpy")
def libm_exp(x):
    return math.exp(x)


# ---------------------------------------------------------------- shared step arithmetic
# Both kernels evaluate exactly these expressions, in this order.

@nb.njit(inline="always", error_model="numpy")
def st2(z, h, k1):
    return z + h * A21 * k1


@nb.njit(inline="always", error_model="numpy")
def st3(z, h, k1, k2):
    return z + h * (A31 * k1 + A32 * k2)


@nb.njit(inline="always", error_model="numpy")
def st4(z, h, k1, k2, k3):
    return z + h * (A41 * k1 + A42 * k2 + A43 * k3)


@nb.njit(inline="always", error_model="numpy")
def st5(z, h, k1, k2, k3, k4):
    return z + h * (A51 * k1 + A52 * k2 + A53 * k3 + A54 * k4)


@nb.njit(inline="always", error_model="numpy")
def st6(z, h, k1, k2, k3, k4, k5):
    return z + h * (A61 * k1 + A62 * k2 + A63 * k3 + A64 * k4 + A65 * k5)


@nb.njit(inline="always", error_model="numpy")
def st7(z, h, k1, k3, k4, k5, k6, comp):
    inc = h * (B1 * k1 + B3 * k3 + B4 * k4 + B5 * k5 + B6 * k6)
    dc = inc - comp
    return z + dc, dc


@nb.njit(inline="always", error_model="numpy")
def err_term(z, ynew, h, k1, k3, k4, k5, k6, k7, rtol, atol):
    sk = atol + rtol * max(abs(z), abs(ynew))
    e = h * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7)
    q = e / sk
    return q * q + 0.0 * ynew


@nb.njit(inline="always", error_model="numpy")
def f1(X, Y, s, sg, AA):
    return sg * (Y - X + AA * s)


@nb.njit(inline="always", error_model="numpy")
def f2(X, Y, Z, rr):
    return -X * Z + rr * X - Y


@nb.njit(inline="always", error_model="numpy")
def f3(X, Y, Z):
    return X * Y - Z


# The same steps with explicit fused multiply-adds (every a * b + c of the tableau sums, the
# error norm and the right-hand side; the Kahan updates stay unfused). Changes results at
# round-off level against the unfused kernels, but scalar and lanes stay bitwise equal.

@nb.njit(inline="always", error_model="numpy")
def st2f(z, h, k1):
    return fma(h * A21, k1, z)


@nb.njit(inline="always", error_model="numpy")
def st3f(z, h, k1, k2):
    return fma(h, fma(A32, k2, A31 * k1), z)


@nb.njit(inline="always", error_model="numpy")
def st4f(z, h, k1, k2, k3):
    return fma(h, fma(A43, k3, fma(A42, k2, A41 * k1)), z)


@nb.njit(inline="always", error_model="numpy")
def st5f(z, h, k1, k2, k3, k4):
    return fma(h, fma(A54, k4, fma(A53, k3, fma(A52, k2, A51 * k1))), z)


@nb.njit(inline="always", error_model="numpy")
def st6f(z, h, k1, k2, k3, k4, k5):
    return fma(h, fma(A65, k5, fma(A64, k4, fma(A63, k3, fma(A62, k2, A61 * k1)))), z)


@nb.njit(inline="always", error_model="numpy")
def st7f(z, h, k1, k3, k4, k5, k6, comp):
    inc = h * fma(B6, k6, fma(B5, k5, fma(B4, k4, fma(B3, k3, B1 * k1))))
    dc = inc - comp
    return z + dc, dc


@nb.njit(inline="always", error_model="numpy")
def err_termf(z, ynew, h, k1, k3, k4, k5, k6, k7, rtol, atol):
    sk = fma(rtol, max(abs(z), abs(ynew)), atol)
    e = h * fma(E7, k7, fma(E6, k6, fma(E5, k5, fma(E4, k4, fma(E3, k3, E1 * k1)))))
    q = e / sk
    return fma(q, q, 0.0 * ynew)


@nb.njit(inline="always", error_model="numpy")
def f1f(X, Y, s, sg, AA):
    return sg * fma(AA, s, Y - X)


@nb.njit(inline="always", error_model="numpy")
def f2f(X, Y, Z, rr):
    return fma(rr, X, -(X * Z)) - Y


@nb.njit(inline="always", error_model="numpy")
def f3f(X, Y, Z):
    return fma(X, Y, -Z)


ARITH = {
    "plain": (st2, st3, st4, st5, st6, st7, err_term, f1, f2, f3),
    "fma": (st2f, st3f, st4f, st5f, st6f, st7f, err_termf, f1f, f2f, f3f),
}


def make_common(sinf, arith="plain"):
    st2, st3, st4, st5, st6, st7, err_term, f1, f2, f3 = ARITH[arith]
    @nb.njit(inline="always", error_model="numpy")
    def rhs(y0, y1, y2, y3, sg, rr, AA, BB):
        return y1, f1(y1, y2, sinf(BB * y0), sg, AA), f2(y1, y2, y3, rr), f3(y1, y2, y3)

    @nb.njit(error_model="numpy")
    def hinit(y0, y1, y2, y3, f0, f1_, f2_, f3_, sg, rr, AA, BB, rtol, atol, h_max):
        """Hairer's initial step (dopri5.py ``initial_step``) for n = 4."""
        dnf = 0.0
        dny = 0.0
        ys = (y0, y1, y2, y3)
        fs = (f0, f1_, f2_, f3_)
        for i in range(4):
            sk = atol + rtol * abs(ys[i])
            a = fs[i] / sk
            b = ys[i] / sk
            dnf += a * a
            dny += b * b
        if dnf <= 1e-10 or dny <= 1e-10:
            h = 1e-6
        else:
            h = 0.01 * math.sqrt(dny / dnf)
        h = min(h, h_max)
        g0, g1, g2, g3 = rhs(y0 + h * f0, y1 + h * f1_, y2 + h * f2_, y3 + h * f3_,
                             sg, rr, AA, BB)
        gs = (g0, g1, g2, g3)
        der2 = 0.0
        for i in range(4):
            sk = atol + rtol * abs(ys[i])
            a = (gs[i] - fs[i]) / sk
            der2 += a * a
        der2 = math.sqrt(der2) / h
        der12 = max(abs(der2), math.sqrt(dnf))
        if der12 <= 1e-15:
            h1 = max(1e-6, h * 1e-3)
        else:
            h1 = (0.01 / der12) ** 0.2
        return min(100.0 * h, h1, h_max)

    return rhs, hinit


# ---------------------------------------------------------------- scalar baseline

def make_scalar(sinf, logf=libm_log, expf=libm_exp, arith="plain"):
    st2, st3, st4, st5, st6, st7, err_term, f1, f2, f3 = ARITH[arith]
    rhs, hinit = make_common(sinf, arith)

    @nb.njit(error_model="numpy")
    def scalar_one(y, p, t_end, rtol, atol, h_max, max_steps):
        """One trajectory; returns (status, accepted, rejected, t); y is overwritten."""
        sg, rr, AA, BB = p[0], p[1], p[2], p[3]
        z0, z1, z2, z3 = y[0], y[1], y[2], y[3]
        c0 = c1 = c2 = c3 = 0.0
        k10, k11, k12, k13 = rhs(z0, z1, z2, z3, sg, rr, AA, BB)
        h = hinit(z0, z1, z2, z3, k10, k11, k12, k13, sg, rr, AA, BB, rtol, atol, h_max)
        t = 0.0
        tcomp = 0.0
        status = ST_OK
        acc = 0
        rej = 0
        lfacold = LOG_FACOLD_MIN
        last_rej = False
        last_nf = False
        while True:
            if acc + rej >= max_steps:
                status = ST_MAX_STEPS
                break
            if not h > UNDERFLOW * max(abs(t), min(1.0, t_end)):
                status = ST_NONFINITE if last_nf else ST_UNDERFLOW
                break
            last = False
            if t + h >= t_end:
                h = (t_end - t) + tcomp
                last = True
            a0, a1, a2, a3 = (st2(z0, h, k10), st2(z1, h, k11), st2(z2, h, k12),
                              st2(z3, h, k13))
            k20, k21, k22, k23 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
            a0, a1, a2, a3 = (st3(z0, h, k10, k20), st3(z1, h, k11, k21),
                              st3(z2, h, k12, k22), st3(z3, h, k13, k23))
            k30, k31, k32, k33 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
            a0, a1, a2, a3 = (st4(z0, h, k10, k20, k30), st4(z1, h, k11, k21, k31),
                              st4(z2, h, k12, k22, k32), st4(z3, h, k13, k23, k33))
            k40, k41, k42, k43 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
            a0, a1, a2, a3 = (st5(z0, h, k10, k20, k30, k40), st5(z1, h, k11, k21, k31, k41),
                              st5(z2, h, k12, k22, k32, k42), st5(z3, h, k13, k23, k33, k43))
            k50, k51, k52, k53 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
            a0, a1, a2, a3 = (st6(z0, h, k10, k20, k30, k40, k50),
                              st6(z1, h, k11, k21, k31, k41, k51),
                              st6(z2, h, k12, k22, k32, k42, k52),
                              st6(z3, h, k13, k23, k33, k43, k53))
            k60, k61, k62, k63 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
            n0, d0 = st7(z0, h, k10, k30, k40, k50, k60, c0)
            n1, d1 = st7(z1, h, k11, k31, k41, k51, k61, c1)
            n2, d2 = st7(z2, h, k12, k32, k42, k52, k62, c2)
            n3, d3 = st7(z3, h, k13, k33, k43, k53, k63, c3)
            k70, k71, k72, k73 = rhs(n0, n1, n2, n3, sg, rr, AA, BB)
            esum = 0.0
            esum += err_term(z0, n0, h, k10, k30, k40, k50, k60, k70, rtol, atol)
            esum += err_term(z1, n1, h, k11, k31, k41, k51, k61, k71, rtol, atol)
            esum += err_term(z2, n2, h, k12, k32, k42, k52, k62, k72, rtol, atol)
            esum += err_term(z3, n3, h, k13, k33, k43, k53, k63, k73, rtol, atol)
            err2 = esum / 4
            if not math.isfinite(err2):
                rej += 1
                last_rej = True
                last_nf = True
                h *= FAC_MIN
                continue
            last_nf = False
            lerr = 0.5 * logf(err2)
            if err2 > 1.0:
                rej += 1
                last_rej = True
                h = h / min(INV_FAC_MIN, expf(EXPO1 * lerr) / SAFETY)
                continue
            fac = expf(EXPO1 * lerr - BETA * lfacold)
            fac = max(INV_FAC_MAX, min(INV_FAC_MIN, fac / SAFETY))
            h_new = h / fac
            lfacold = max(lerr, LOG_FACOLD_MIN)
            acc += 1
            if last:
                t_new = t_end
            else:
                dt_c = h - tcomp
                t_new = t + dt_c
                tcomp = (t_new - t) - dt_c
            c0 = (n0 - z0) - d0
            c1 = (n1 - z1) - d1
            c2 = (n2 - z2) - d2
            c3 = (n3 - z3) - d3
            z0, z1, z2, z3 = n0, n1, n2, n3
            k10, k11, k12, k13 = k70, k71, k72, k73
            t = t_new
            if last:
                break
            if last_rej:
                h_new = min(h_new, h)
            last_rej = False
            h = min(h_new, h_max)
        y[0], y[1], y[2], y[3] = z0, z1, z2, z3
        return status, acc, rej, t

    @nb.njit(error_model="numpy")
    def scalar_batch(Y0, P, t_end, rtol, atol, h_max, max_steps, out_y, out_i, out_t):
        for j in range(Y0.shape[0]):
            y = Y0[j].copy()
            st, a, r, t = scalar_one(y, P[j], t_end, rtol, atol, h_max, max_steps)
            out_y[j, :] = y
            out_i[j, 0] = st
            out_i[j, 1] = a
            out_i[j, 2] = r
            out_t[j] = t
        return 0

    return scalar_batch


# ---------------------------------------------------------------- lanes
# rows of the flat lane array W (row c of lane l at W[c * L + l])
(R_Z0, R_Z1, R_Z2, R_Z3, R_C0, R_C1, R_C2, R_C3, R_D0, R_D1, R_D2, R_D3,
 R_N0, R_N1, R_N2, R_N3, R_A0, R_A1, R_A2, R_A3, R_SA, R_SV) = range(22)
R_K = 22                        # k_s component i at row R_K + 4 (s - 1) + i, s = 1..7
(R_H, R_T, R_TC, R_LF, R_E2, R_LE, R_EX, R_LAST, R_LREJ, R_LNF, R_ACC, R_REJ, R_ACT,
 R_STOP, R_DONE, R_SG, R_RR, R_AA, R_BB) = range(R_K + 28, R_K + 28 + 19)
R_VMIN, R_VMAX, R_NMAX, R_NEV = range(R_K + 28 + 19, R_K + 28 + 23)
N_ROWS = R_K + 28 + 23
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0
N_RING = 64


# dense output and the extremum search, as in dopri5.py (rc is a (5, 4) scratch array)
@nb.njit(inline="always", error_model="numpy")
def dense_value(r, th, i):
    th1 = 1.0 - th
    return r[0, i] + th * (r[1, i] + th1 * (r[2, i] + th * (r[3, i] + th1 * r[4, i])))


@nb.njit(inline="always", error_model="numpy")
def dense_slope(r, th, i):
    return (r[1, i] + r[2, i] * (1.0 - 2.0 * th) + r[3, i] * th * (2.0 - 3.0 * th)
            + r[4, i] * th * (2.0 - 6.0 * th + 4.0 * th * th))


@nb.njit(inline="always", error_model="numpy")
def dense_curvature(r, th, i):
    return (-2.0 * r[2, i] + r[3, i] * (2.0 - 6.0 * th)
            + r[4, i] * (2.0 - 12.0 * th + 12.0 * th * th))


@nb.njit(inline="always", error_model="numpy")
def slope_s(r1, r2, r3, r4, th):
    """dense_slope on scalars (the same expression)."""
    return (r1 + r2 * (1.0 - 2.0 * th) + r3 * th * (2.0 - 3.0 * th)
            + r4 * th * (2.0 - 6.0 * th + 4.0 * th * th))


@nb.njit(inline="always", error_model="numpy")
def may_vanish(r1, r2, r3, r4):
    bound = (abs(2.0 * (r3 + r4 - r2)) + abs(3.0 * r3 + 6.0 * r4) + abs(4.0 * r4)
             + 1e-12 * (abs(r1) + abs(r2) + abs(r3) + abs(r4)))
    return not abs(r1 + r2) > bound


@nb.njit(error_model="numpy")
def slope_root(r, lo, hi, i):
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


def make_lanes(L, sinf, opaque=False, logf=libm_log, expf=libm_exp, fused=False,
               arith="plain", onestep=False, features=False):
    """opaque: the lane loops run to a trip count read at run time (= L), so that LLVM
    cannot fully unroll them and the loop vectoriser, not the SLP vectoriser, handles them.
    fused: one loop per stage (stage state, sine and derivatives), instead of three."""
    st2, st3, st4, st5, st6, st7, err_term, f1, f2, f3 = ARITH[arith]
    rhs, hinit = make_common(sinf, arith)
    OPAQUE = opaque
    FUSED = fused
    ONESTEP = onestep
    FEATURES = features != 0
    SIGNTEST = features == 2

    @nb.njit(error_model="numpy")
    def lane_event(W, l, t_window, t_end, rc, ring, j):
        """Scalar, for one lane on an accepted step that starts the window or whose X' may
        vanish: dopri5.py's window start and interior-extremum search (V_MIN/V_MAX, the
        maxima count and the ring buffer of maxima)."""
        h = W[R_H * L + l]
        t = W[R_T * L + l]
        for i in range(4):
            z = W[(R_Z0 + i) * L + l]
            yn = W[(R_N0 + i) * L + l]
            k1 = W[(R_K + i) * L + l]
            k7 = W[(R_K + 24 + i) * L + l]
            rc[0, i] = z
            dy = yn - z
            rc[1, i] = dy
            bspl = h * k1 - dy
            rc[2, i] = bspl
            rc[3, i] = dy - h * k7 - bspl
            rc[4, i] = h * (D1 * k1 + D3 * W[(R_K + 8 + i) * L + l]
                            + D4 * W[(R_K + 12 + i) * L + l] + D5 * W[(R_K + 16 + i) * L + l]
                            + D6 * W[(R_K + 20 + i) * L + l] + D7 * k7)
        vmin = W[R_VMIN * L + l]
        vmax = W[R_VMAX * L + l]
        n_max = int(W[R_NMAX * L + l])
        th0 = 0.0
        if t < t_window:
            th0 = (t_window - t) / h
            v0 = dense_value(rc, th0, 1)
            vmin = min(vmin, v0)
            vmax = max(vmax, v0)
        a = th0
        sa = dense_slope(rc, a, 1)
        nq = 4 if may_vanish(rc[1, 1], rc[2, 1], rc[3, 1], rc[4, 1]) else 1
        for q in range(1, nq):
            b = th0 + (1.0 - th0) * q / 3.0
            sb = dense_slope(rc, b, 1)
            if (sa > 0.0 and sb <= 0.0) or (sa < 0.0 and sb >= 0.0):
                th = slope_root(rc, a, b, 1)
                v = dense_value(rc, th, 1)
                vmin = min(vmin, v)
                vmax = max(vmax, v)
                if sa > 0.0:
                    row = n_max % N_RING
                    ring[j, row, 0] = t + th * h
                    for i in range(4):
                        ring[j, row, 1 + i] = dense_value(rc, th, i)
                    n_max += 1
            a = b
            sa = sb
        W[R_VMIN * L + l] = vmin
        W[R_VMAX * L + l] = vmax
        W[R_NMAX * L + l] = n_max
        W[R_NEV * L + l] += 1.0

    @nb.njit(inline="always", error_model="numpy")
    def features_step(W, t_end, t_window, rc, ring, idx, nl):
        """Vectorised part on every step (before the accept loop, while the old state and
        k1 are still in W): window min/max of X at the step end, the bound test of
        dopri5.py (can X' vanish in this step?); then the scalar search on flagged lanes."""
        nev = 0
        for l in range(nl):
            e2 = W[R_E2 * L + l]
            acc = (W[R_ACT * L + l] != 0.0 and W[R_STOP * L + l] == 0.0
                   and e2 - e2 == 0.0 and not e2 > 1.0)
            h = W[R_H * L + l]
            t = W[R_T * L + l]
            t_new = t_end if W[R_LAST * L + l] != 0.0 else t + (h - W[R_TC * L + l])
            inwin = acc and t_new > t_window
            z = W[R_Z1 * L + l]
            yn = W[R_N1 * L + l]
            k1 = W[(R_K + 1) * L + l]
            k7 = W[(R_K + 25) * L + l]
            dy = yn - z
            bspl = h * k1 - dy
            r3 = dy - h * k7 - bspl
            r4 = h * (D1 * k1 + D3 * W[(R_K + 9) * L + l] + D4 * W[(R_K + 13) * L + l]
                      + D5 * W[(R_K + 17) * L + l] + D6 * W[(R_K + 21) * L + l] + D7 * k7)
            # the sign test of dopri5.py at theta = 0, 1/3, 2/3, 1, vectorised (when the bound
            # test passes, dopri5.py does exactly this test; when it fails, this test cannot
            # find a sign change either), so only steps with a real extremum go scalar
            s0 = slope_s(dy, bspl, r3, r4, 0.0)
            s1 = slope_s(dy, bspl, r3, r4, 1.0 / 3.0)
            s2 = slope_s(dy, bspl, r3, r4, 2.0 / 3.0)
            s3 = slope_s(dy, bspl, r3, r4, 1.0)
            sc = (((s0 > 0.0 and s1 <= 0.0) or (s0 < 0.0 and s1 >= 0.0))
                  or ((s1 > 0.0 and s2 <= 0.0) or (s1 < 0.0 and s2 >= 0.0))
                  or ((s2 > 0.0 and s3 <= 0.0) or (s2 < 0.0 and s3 >= 0.0)))
            ev = inwin and (t < t_window or (sc if SIGNTEST else may_vanish(dy, bspl, r3, r4)))
            W[R_VMIN * L + l] = min(W[R_VMIN * L + l], yn) if inwin else W[R_VMIN * L + l]
            W[R_VMAX * L + l] = max(W[R_VMAX * L + l], yn) if inwin else W[R_VMAX * L + l]
            W[R_SA * L + l] = 1.0 if ev else 0.0
            nev += 1 if ev else 0
        if nev > 0:
            for l in range(nl):
                if W[R_SA * L + l] != 0.0:
                    lane_event(W, l, t_window, t_end, rc, ring, idx[l])

    @nb.njit(inline="always", error_model="numpy")
    def lane_step(W, l, t_end, t1, rtol, atol, h_max, fmax_steps):
        """One whole attempted step of lane l, branch-free: the loop over l around it is the
        only loop, so the stage derivatives can stay in vector registers."""
        t = W[R_T * L + l]
        h = W[R_H * L + l]
        tcomp = W[R_TC * L + l]
        lfacold = W[R_LF * L + l]
        lastrej = W[R_LREJ * L + l] != 0.0
        lastnf = W[R_LNF * L + l] != 0.0
        nacc = W[R_ACC * L + l]
        nrej = W[R_REJ * L + l]
        act = W[R_ACT * L + l] != 0.0
        sg = W[R_SG * L + l]
        rr = W[R_RR * L + l]
        AA = W[R_AA * L + l]
        BB = W[R_BB * L + l]
        z0 = W[R_Z0 * L + l]
        z1 = W[R_Z1 * L + l]
        z2 = W[R_Z2 * L + l]
        z3 = W[R_Z3 * L + l]
        c0 = W[R_C0 * L + l]
        c1 = W[R_C1 * L + l]
        c2 = W[R_C2 * L + l]
        c3 = W[R_C3 * L + l]
        k10 = W[(R_K + 0) * L + l]
        k11 = W[(R_K + 1) * L + l]
        k12 = W[(R_K + 2) * L + l]
        k13 = W[(R_K + 3) * L + l]
        uf = not h > UNDERFLOW * max(abs(t), t1)
        stop = (ST_MAX_STEPS if nacc + nrej >= fmax_steps else
                ((ST_NONFINITE if lastnf else ST_UNDERFLOW) if uf else ST_OK))
        last = t + h >= t_end
        h = (t_end - t) + tcomp if last else h
        a0, a1, a2, a3 = (st2(z0, h, k10), st2(z1, h, k11), st2(z2, h, k12), st2(z3, h, k13))
        k20, k21, k22, k23 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
        a0, a1, a2, a3 = (st3(z0, h, k10, k20), st3(z1, h, k11, k21),
                          st3(z2, h, k12, k22), st3(z3, h, k13, k23))
        k30, k31, k32, k33 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
        a0, a1, a2, a3 = (st4(z0, h, k10, k20, k30), st4(z1, h, k11, k21, k31),
                          st4(z2, h, k12, k22, k32), st4(z3, h, k13, k23, k33))
        k40, k41, k42, k43 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
        a0, a1, a2, a3 = (st5(z0, h, k10, k20, k30, k40), st5(z1, h, k11, k21, k31, k41),
                          st5(z2, h, k12, k22, k32, k42), st5(z3, h, k13, k23, k33, k43))
        k50, k51, k52, k53 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
        a0, a1, a2, a3 = (st6(z0, h, k10, k20, k30, k40, k50),
                          st6(z1, h, k11, k21, k31, k41, k51),
                          st6(z2, h, k12, k22, k32, k42, k52),
                          st6(z3, h, k13, k23, k33, k43, k53))
        k60, k61, k62, k63 = rhs(a0, a1, a2, a3, sg, rr, AA, BB)
        n0, d0 = st7(z0, h, k10, k30, k40, k50, k60, c0)
        n1, d1 = st7(z1, h, k11, k31, k41, k51, k61, c1)
        n2, d2 = st7(z2, h, k12, k32, k42, k52, k62, c2)
        n3, d3 = st7(z3, h, k13, k33, k43, k53, k63, c3)
        k70, k71, k72, k73 = rhs(n0, n1, n2, n3, sg, rr, AA, BB)
        esum = 0.0
        esum += err_term(z0, n0, h, k10, k30, k40, k50, k60, k70, rtol, atol)
        esum += err_term(z1, n1, h, k11, k31, k41, k51, k61, k71, rtol, atol)
        esum += err_term(z2, n2, h, k12, k32, k42, k52, k62, k72, rtol, atol)
        esum += err_term(z3, n3, h, k13, k33, k43, k53, k63, k73, rtol, atol)
        e2 = esum / 4
        lerr = 0.5 * logf(e2)
        ex = expf(EXPO1 * lerr - (0.0 if e2 > 1.0 else BETA * lfacold))
        live = act and stop == ST_OK
        finite = e2 - e2 == 0.0
        acc = live and finite and not e2 > 1.0
        rejn = live and finite and e2 > 1.0
        rejf = live and not finite
        h_rej = h / min(INV_FAC_MIN, ex / SAFETY)
        fac = max(INV_FAC_MAX, min(INV_FAC_MIN, ex / SAFETY))
        h_new = h / fac
        h_acc = min(min(h_new, h) if lastrej else h_new, h_max)
        W[R_H * L + l] = h_acc if acc else (h_rej if rejn else (h * FAC_MIN if rejf else h))
        W[R_LF * L + l] = max(lerr, LOG_FACOLD_MIN) if acc else lfacold
        dt_c = h - tcomp
        t_new = t + dt_c
        tcomp_new = (t_new - t) - dt_c
        W[R_T * L + l] = (t_end if last else t_new) if acc else t
        W[R_TC * L + l] = (tcomp if last else tcomp_new) if acc else tcomp
        W[R_C0 * L + l] = ((n0 - z0) - d0) if acc else c0
        W[R_C1 * L + l] = ((n1 - z1) - d1) if acc else c1
        W[R_C2 * L + l] = ((n2 - z2) - d2) if acc else c2
        W[R_C3 * L + l] = ((n3 - z3) - d3) if acc else c3
        W[R_Z0 * L + l] = n0 if acc else z0
        W[R_Z1 * L + l] = n1 if acc else z1
        W[R_Z2 * L + l] = n2 if acc else z2
        W[R_Z3 * L + l] = n3 if acc else z3
        W[(R_K + 0) * L + l] = k70 if acc else k10
        W[(R_K + 1) * L + l] = k71 if acc else k11
        W[(R_K + 2) * L + l] = k72 if acc else k12
        W[(R_K + 3) * L + l] = k73 if acc else k13
        W[R_LREJ * L + l] = 0.0 if acc else (1.0 if (rejn or rejf) else
                                             (1.0 if lastrej else 0.0))
        W[R_LNF * L + l] = 1.0 if rejf else (0.0 if (rejn or acc) else
                                             (1.0 if lastnf else 0.0))
        W[R_ACC * L + l] = nacc + (1.0 if acc else 0.0)
        W[R_REJ * L + l] = nrej + (1.0 if (rejn or rejf) else 0.0)
        W[R_STOP * L + l] = stop
        W[R_DONE * L + l] = 1.0 if (acc and last) or (act and stop != ST_OK) else 0.0

    @nb.njit(inline="always", error_model="numpy")
    def sstate(W, s, i, l, h):
        z = W[(R_Z0 + i) * L + l]
        k1 = W[(R_K + i) * L + l]
        if s == 2:
            return st2(z, h, k1)
        k2 = W[(R_K + 4 + i) * L + l]
        if s == 3:
            return st3(z, h, k1, k2)
        k3 = W[(R_K + 8 + i) * L + l]
        if s == 4:
            return st4(z, h, k1, k2, k3)
        k4 = W[(R_K + 12 + i) * L + l]
        if s == 5:
            return st5(z, h, k1, k2, k3, k4)
        k5 = W[(R_K + 16 + i) * L + l]
        return st6(z, h, k1, k2, k3, k4, k5)

    @nb.njit(inline="always", error_model="numpy")
    def fused_stage(W, s, nl):
        for l in range(nl):
            h = W[R_H * L + l]
            a0 = sstate(W, s, 0, l, h)
            X = sstate(W, s, 1, l, h)
            Y = sstate(W, s, 2, l, h)
            Z = sstate(W, s, 3, l, h)
            sv = sinf(W[R_BB * L + l] * a0)
            W[(R_K + 4 * (s - 1) + 0) * L + l] = X
            W[(R_K + 4 * (s - 1) + 1) * L + l] = f1(X, Y, sv, W[R_SG * L + l],
                                                    W[R_AA * L + l])
            W[(R_K + 4 * (s - 1) + 2) * L + l] = f2(X, Y, Z, W[R_RR * L + l])
            W[(R_K + 4 * (s - 1) + 3) * L + l] = f3(X, Y, Z)
    @nb.njit(error_model="numpy")
    def refill(W, l, y, p, rtol, atol, h_max):
        W[R_Z0 * L + l] = y[0]
        W[R_Z1 * L + l] = y[1]
        W[R_Z2 * L + l] = y[2]
        W[R_Z3 * L + l] = y[3]
        for c in (R_C0, R_C1, R_C2, R_C3):
            W[c * L + l] = 0.0
        sg, rr, AA, BB = p[0], p[1], p[2], p[3]
        W[R_SG * L + l] = sg
        W[R_RR * L + l] = rr
        W[R_AA * L + l] = AA
        W[R_BB * L + l] = BB
        f0, f1_, f2_, f3_ = rhs(y[0], y[1], y[2], y[3], sg, rr, AA, BB)
        W[(R_K + 0) * L + l] = f0
        W[(R_K + 1) * L + l] = f1_
        W[(R_K + 2) * L + l] = f2_
        W[(R_K + 3) * L + l] = f3_
        W[R_H * L + l] = hinit(y[0], y[1], y[2], y[3], f0, f1_, f2_, f3_, sg, rr, AA, BB,
                               rtol, atol, h_max)
        W[R_T * L + l] = 0.0
        W[R_TC * L + l] = 0.0
        W[R_LF * L + l] = LOG_FACOLD_MIN
        W[R_LREJ * L + l] = 0.0
        W[R_LNF * L + l] = 0.0
        W[R_ACC * L + l] = 0.0
        W[R_REJ * L + l] = 0.0
        W[R_ACT * L + l] = 1.0
        W[R_STOP * L + l] = 0.0
        W[R_DONE * L + l] = 0.0
        W[R_VMIN * L + l] = np.inf
        W[R_VMAX * L + l] = -np.inf
        W[R_NMAX * L + l] = 0.0
        W[R_NEV * L + l] = 0.0

    @nb.njit(inline="always", error_model="numpy")
    def sines(W, nl):
        for l in range(nl):
            W[R_SV * L + l] = sinf(W[R_SA * L + l])

    @nb.njit(inline="always", error_model="numpy")
    def derivs(W, s, nl):
        """k_s = f(stage state in rows R_A*, sine in R_SV)."""
        for l in range(nl):
            X = W[R_A1 * L + l]
            Y = W[R_A2 * L + l]
            Z = W[R_A3 * L + l]
            W[(R_K + 4 * (s - 1) + 0) * L + l] = X
            W[(R_K + 4 * (s - 1) + 1) * L + l] = f1(X, Y, W[R_SV * L + l], W[R_SG * L + l],
                                                    W[R_AA * L + l])
            W[(R_K + 4 * (s - 1) + 2) * L + l] = f2(X, Y, Z, W[R_RR * L + l])
            W[(R_K + 4 * (s - 1) + 3) * L + l] = f3(X, Y, Z)

    @nb.njit(error_model="numpy")
    def lanes_batch(Y0, P, t_end, rtol, atol, h_max, max_steps, out_y, out_i, out_t, stats,
                    out_f, ring):
        N = Y0.shape[0]
        W = np.zeros(N_ROWS * L)
        idx = np.full(L, -1, np.int64)
        nxt = 0
        n_active = 0
        for l in range(L):
            if nxt < N:
                refill(W, l, Y0[nxt], P[nxt], rtol, atol, h_max)
                idx[l] = nxt
                nxt += 1
                n_active += 1
        t1 = min(1.0, t_end)
        t_window = 0.5 * t_end
        rc = np.empty((5, 4))
        iters = 0
        fmax_steps = float(max_steps)
        nl = int(stats[1]) if OPAQUE else L
        while n_active > 0:
            iters += 1
            if ONESTEP:
                for l in range(L):
                    lane_step(W, l, t_end, t1, rtol, atol, h_max, fmax_steps)
            else:
                # ---- step checks and last-step clipping
                for l in range(nl):
                    t = W[R_T * L + l]
                    h = W[R_H * L + l]
                    nst = W[R_ACC * L + l] + W[R_REJ * L + l]
                    uf = not h > UNDERFLOW * max(abs(t), t1)
                    stop = (ST_MAX_STEPS if nst >= fmax_steps else
                            ((ST_NONFINITE if W[R_LNF * L + l] != 0.0 else ST_UNDERFLOW)
                             if uf else ST_OK))
                    W[R_STOP * L + l] = stop
                    last = t + h >= t_end
                    W[R_H * L + l] = (t_end - t) + W[R_TC * L + l] if last else h
                    W[R_LAST * L + l] = 1.0 if last else 0.0
                if FUSED:
                    fused_stage(W, 2, nl)
                    fused_stage(W, 3, nl)
                    fused_stage(W, 4, nl)
                    fused_stage(W, 5, nl)
                    fused_stage(W, 6, nl)
                else:
                    # ---- stage 2
                    for l in range(nl):
                        h = W[R_H * L + l]
                        for i in range(4):
                            W[(R_A0 + i) * L + l] = st2(W[(R_Z0 + i) * L + l], h,
                                                        W[(R_K + i) * L + l])
                        W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                    sines(W, nl)
                    derivs(W, 2, nl)
                    # ---- stage 3
                    for l in range(nl):
                        h = W[R_H * L + l]
                        for i in range(4):
                            W[(R_A0 + i) * L + l] = st3(W[(R_Z0 + i) * L + l], h,
                                                        W[(R_K + i) * L + l], W[(R_K + 4 + i) * L + l])
                        W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                    sines(W, nl)
                    derivs(W, 3, nl)
                    # ---- stage 4
                    for l in range(nl):
                        h = W[R_H * L + l]
                        for i in range(4):
                            W[(R_A0 + i) * L + l] = st4(W[(R_Z0 + i) * L + l], h,
                                                        W[(R_K + i) * L + l], W[(R_K + 4 + i) * L + l],
                                                        W[(R_K + 8 + i) * L + l])
                        W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                    sines(W, nl)
                    derivs(W, 4, nl)
                    # ---- stage 5
                    for l in range(nl):
                        h = W[R_H * L + l]
                        for i in range(4):
                            W[(R_A0 + i) * L + l] = st5(W[(R_Z0 + i) * L + l], h,
                                                        W[(R_K + i) * L + l], W[(R_K + 4 + i) * L + l],
                                                        W[(R_K + 8 + i) * L + l],
                                                        W[(R_K + 12 + i) * L + l])
                        W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                    sines(W, nl)
                    derivs(W, 5, nl)
                    # ---- stage 6
                    for l in range(nl):
                        h = W[R_H * L + l]
                        for i in range(4):
                            W[(R_A0 + i) * L + l] = st6(W[(R_Z0 + i) * L + l], h,
                                                        W[(R_K + i) * L + l], W[(R_K + 4 + i) * L + l],
                                                        W[(R_K + 8 + i) * L + l],
                                                        W[(R_K + 12 + i) * L + l],
                                                        W[(R_K + 16 + i) * L + l])
                        W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                    sines(W, nl)
                    derivs(W, 6, nl)
                # ---- 5th-order solution (compensated) and the FSAL stage
                for l in range(nl):
                    h = W[R_H * L + l]
                    for i in range(4):
                        yn, dc = st7(W[(R_Z0 + i) * L + l], h, W[(R_K + i) * L + l],
                                     W[(R_K + 8 + i) * L + l], W[(R_K + 12 + i) * L + l],
                                     W[(R_K + 16 + i) * L + l], W[(R_K + 20 + i) * L + l],
                                     W[(R_C0 + i) * L + l])
                        W[(R_N0 + i) * L + l] = yn
                        W[(R_D0 + i) * L + l] = dc
                        W[(R_A0 + i) * L + l] = yn
                    W[R_SA * L + l] = W[R_BB * L + l] * W[R_A0 * L + l]
                sines(W, nl)
                derivs(W, 7, nl)
                # ---- error norm
                for l in range(nl):
                    h = W[R_H * L + l]
                    esum = 0.0
                    for i in range(4):
                        esum += err_term(W[(R_Z0 + i) * L + l], W[(R_N0 + i) * L + l], h,
                                         W[(R_K + i) * L + l], W[(R_K + 8 + i) * L + l],
                                         W[(R_K + 12 + i) * L + l], W[(R_K + 16 + i) * L + l],
                                         W[(R_K + 20 + i) * L + l], W[(R_K + 24 + i) * L + l],
                                         rtol, atol)
                    W[R_E2 * L + l] = esum / 4
                # ---- controller transcendental functions (libm: a scalar loop)
                for l in range(nl):
                    e2 = W[R_E2 * L + l]
                    lerr = 0.5 * logf(e2)
                    W[R_LE * L + l] = lerr
                    # reject: exp(EXPO1 lerr); accept: exp(EXPO1 lerr - BETA lfacold). x - 0.0 == x
                    W[R_EX * L + l] = expf(EXPO1 * lerr - (0.0 if e2 > 1.0 else
                                                               BETA * W[R_LF * L + l]))
                if FEATURES:
                    features_step(W, t_end, t_window, rc, ring, idx, nl)
                # ---- accept / reject, branch-free
                for l in range(nl):
                    live = W[R_ACT * L + l] != 0.0 and W[R_STOP * L + l] == 0.0
                    e2 = W[R_E2 * L + l]
                    finite = e2 - e2 == 0.0
                    acc = live and finite and not e2 > 1.0
                    rejn = live and finite and e2 > 1.0
                    rejf = live and not finite
                    h = W[R_H * L + l]
                    ex = W[R_EX * L + l]
                    lerr = W[R_LE * L + l]
                    h_rej = h / min(INV_FAC_MIN, ex / SAFETY)
                    fac = max(INV_FAC_MAX, min(INV_FAC_MIN, ex / SAFETY))
                    h_new = h / fac
                    lastrej = W[R_LREJ * L + l] != 0.0
                    h_acc = min(min(h_new, h) if lastrej else h_new, h_max)
                    W[R_H * L + l] = h_acc if acc else (h_rej if rejn else (h * FAC_MIN if rejf
                                                                            else h))
                    W[R_LF * L + l] = max(lerr, LOG_FACOLD_MIN) if acc else W[R_LF * L + l]
                    last = W[R_LAST * L + l] != 0.0
                    t = W[R_T * L + l]
                    tcomp = W[R_TC * L + l]
                    dt_c = h - tcomp
                    t_new = t + dt_c
                    tcomp_new = (t_new - t) - dt_c
                    W[R_T * L + l] = (t_end if last else t_new) if acc else t
                    W[R_TC * L + l] = (tcomp if last else tcomp_new) if acc else tcomp
                    for i in range(4):
                        z = W[(R_Z0 + i) * L + l]
                        yn = W[(R_N0 + i) * L + l]
                        cn = (yn - z) - W[(R_D0 + i) * L + l]
                        W[(R_C0 + i) * L + l] = cn if acc else W[(R_C0 + i) * L + l]
                        W[(R_Z0 + i) * L + l] = yn if acc else z
                        W[(R_K + i) * L + l] = (W[(R_K + 24 + i) * L + l] if acc
                                                else W[(R_K + i) * L + l])
                    W[R_LREJ * L + l] = 0.0 if acc else (1.0 if (rejn or rejf) else
                                                         W[R_LREJ * L + l])
                    W[R_LNF * L + l] = 1.0 if rejf else (0.0 if (rejn or acc) else
                                                         W[R_LNF * L + l])
                    W[R_ACC * L + l] += 1.0 if acc else 0.0
                    W[R_REJ * L + l] += 1.0 if (rejn or rejf) else 0.0
                    W[R_DONE * L + l] = 1.0 if (live and W[R_STOP * L + l] == 0.0 and acc and last) or \
                        (W[R_ACT * L + l] != 0.0 and W[R_STOP * L + l] != 0.0) else 0.0
            # ---- finished lanes: write out and refill (rare, scalar)
            nd = 0
            for l in range(L):
                nd += 1 if W[R_DONE * L + l] != 0.0 else 0
            if nd > 0:
                for l in range(L):
                    if W[R_DONE * L + l] == 0.0:
                        continue
                    j = idx[l]
                    for i in range(4):
                        out_y[j, i] = W[(R_Z0 + i) * L + l]
                    out_i[j, 0] = int(W[R_STOP * L + l])
                    out_i[j, 1] = int(W[R_ACC * L + l])
                    out_i[j, 2] = int(W[R_REJ * L + l])
                    out_t[j] = W[R_T * L + l]
                    out_f[j, 0] = W[R_VMIN * L + l]
                    out_f[j, 1] = W[R_VMAX * L + l]
                    out_f[j, 2] = W[R_NMAX * L + l]
                    out_f[j, 3] = W[R_NEV * L + l]
                    if nxt < N:
                        refill(W, l, Y0[nxt], P[nxt], rtol, atol, h_max)
                        idx[l] = nxt
                        nxt += 1
                    else:
                        W[R_ACT * L + l] = 0.0
                        W[R_DONE * L + l] = 0.0
                        idx[l] = -1
                        n_active -= 1
        stats[0] = iters
        return 0

    return lanes_batch


# ---------------------------------------------------------------- sine accuracy

@nb.njit(error_model="numpy")
def _sin_both(x, out_p, out_m, use_fma):
    for i in range(x.shape[0]):
        out_p[i] = poly_sin_fma(x[i]) if use_fma else poly_sin(x[i])
        out_m[i] = math.sin(x[i])


def ulp_distance(a, b):
    """Number of doubles between a and b (both finite)."""
    ia = a.view(np.int64)
    ib = b.view(np.int64)
    # map to a monotone integer line
    ia = np.where(ia < 0, np.int64(-0x8000000000000000) - ia, ia)
    ib = np.where(ib < 0, np.int64(-0x8000000000000000) - ib, ib)
    return np.abs(ia - ib)


def sine_accuracy(n_total, use_fma, seed=12345):
    rng = np.random.default_rng(seed)
    n1 = int(n_total * 0.7)
    n2 = int(n_total * 0.1)
    n3 = int(n_total * 0.1)
    n4 = n_total - n1 - n2 - n3
    sets = {
        "|x| <= 1e4 uniform": rng.uniform(-1e4, 1e4, n1),
        "|x| <= 1e6 uniform": rng.uniform(-1e6, 1e6, n2),
        "|x| <= pi/4 uniform": rng.uniform(-math.pi / 4, math.pi / 4, n3),
        # within 1e-6 of k pi/2, k < 6e5 (near the zeros and extrema: cancellation)
        "near k pi/2 (k < 6e5)": (rng.integers(-600000, 600000, n4) * (math.pi / 2)
                                  + rng.uniform(-1e-6, 1e-6, n4)),
    }
    rows = []
    worst_ulp_ld = 0.0
    worst_ulp_m = 0
    n_diff = 0
    count = 0
    for name, x in sets.items():
        p = np.empty_like(x)
        m = np.empty_like(x)
        _sin_both(x, p, m, use_fma)
        d = ulp_distance(p, m)
        # error in ulps against long-double sinl (64-bit significand)
        ref = np.sin(x.astype(np.longdouble))
        sp = np.spacing(np.abs(ref.astype(np.float64)))
        e_p = np.abs((p.astype(np.longdouble) - ref) / sp.astype(np.longdouble)).astype(np.float64)
        e_m = np.abs((m.astype(np.longdouble) - ref) / sp.astype(np.longdouble)).astype(np.float64)
        rows.append((name, len(x), int(d.max()), int((d > 0).sum()), float(e_p.max()),
                     float(e_m.max())))
        worst_ulp_m = max(worst_ulp_m, int(d.max()))
        worst_ulp_ld = max(worst_ulp_ld, float(e_p.max()))
        n_diff += int((d > 0).sum())
        count += len(x)
    return rows, worst_ulp_m, worst_ulp_ld, n_diff, count


# ---------------------------------------------------------------- asm

def asm_stats(fn, path=None):
    sig = fn.signatures[0]
    asm = fn.inspect_asm(sig)
    if path:
        with open(path, "w") as f:
            f.write(asm)
    lines = [ln.strip() for ln in asm.splitlines()]
    ins = [ln.split()[0] for ln in lines if ln and not ln.startswith((".", "#", "_")) and
           not ln.endswith(":")]
    def count(pattern, reg=None):
        rx = re.compile(pattern)
        return sum(1 for ln in lines if ln and rx.match(ln) and (reg is None or reg in ln))
    return {
        "instructions": len(ins),
        "packed pd ymm (v*pd ..ymm)": count(r"v\w+pd\s", "ymm"),
        "packed pd zmm": count(r"v\w+pd\s", "zmm"),
        "packed pd xmm": count(r"v\w+pd\s", "xmm"),
        "vmulpd ymm": count(r"vmulpd\s", "ymm"),
        "vaddpd/vsubpd ymm": count(r"v(add|sub)pd\s", "ymm"),
        "vdivpd ymm": count(r"vdivpd\s", "ymm"),
        "vfmadd*pd (any)": count(r"vfn?m(add|sub)\w*pd\s"),
        "vblendvpd/vblendmpd/masked": count(r"v(blendv|blendm)pd\s") + count(r"vmovapd\s.*\{k"),
        "scalar vmulsd": count(r"vmulsd\s"),
        "scalar vaddsd/vsubsd": count(r"v(add|sub)sd\s"),
        "vfmadd*sd (scalar fma)": count(r"vfn?m(add|sub)\w*sd\s"),
        "calls": count(r"call"),
    }


# ---------------------------------------------------------------- driver

def grid(n):
    A, B = np.meshgrid(np.linspace(0.01, 2.0, n), np.linspace(0.05, 10.0, n), indexing="ij")
    A = A.ravel()
    B = B.ravel()
    P = np.stack([np.full_like(A, 10.0), np.full_like(A, 10.0), A, B], axis=1)
    Y0 = np.zeros((len(A), 4))
    Y0[:, 0] = np.pi / B
    return Y0, P


def run(kernel, Y0, P, t_end, rtol, atol, h_max, max_steps, lanes):
    N = Y0.shape[0]
    out_y = np.full((N, 4), np.nan)
    out_i = np.zeros((N, 3), np.int64)
    out_t = np.zeros(N)
    stats = np.zeros(4)
    stats[1] = lanes if lanes else 0
    t0 = time.perf_counter()
    if lanes:
        out_f = np.zeros((N, 4))
        ring = np.full((N, N_RING, 5), np.nan)
        kernel(Y0, P, t_end, rtol, atol, h_max, max_steps, out_y, out_i, out_t, stats, out_f,
               ring)
        stats[2] = out_f[:, 3].sum()
        run.last_features = (out_f, ring)
    else:
        kernel(Y0, P, t_end, rtol, atol, h_max, max_steps, out_y, out_i, out_t)
    dt = time.perf_counter() - t0
    return dt, out_y, out_i, out_t, stats


def production_kernel():
    from pilotwave.model.full import jvp, rhs
    from pilotwave.solvers import dopri5, layout
    dopri5.stabilise_cache_identity(rhs)
    dopri5.stabilise_cache_identity(jvp)
    return dopri5, layout, rhs, jvp


def run_production(prod, Y0, P, t_end, rtol, atol, h_max, max_steps):
    dopri5, layout, rhs, jvp = prod
    N = Y0.shape[0]
    Y = Y0.copy()
    FEATS = np.zeros((N, layout.N_FEATURES))
    RINGS = np.zeros((N, 64, 5))   # DEFAULT_RING = 64
    H = np.full(N, h_max)
    t0 = time.perf_counter()
    dopri5.integrate_batch_kernel(rhs, jvp, Y, P, t_end, 0.5 * t_end, rtol, atol, H, 0.1,
                                  max_steps, False, FEATS, RINGS, dopri5.dim_token(4))
    dt = time.perf_counter() - t0
    steps = FEATS[:, layout.STEPS_ACCEPTED] + FEATS[:, layout.STEPS_REJECTED]
    run_production.last = (FEATS, RINGS, layout)
    return dt, Y, FEATS[:, layout.STEPS_ACCEPTED].astype(np.int64), steps.sum()


@nb.njit(error_model="numpy")
def _logexp_both(x, y, lp, lm, ep, em, ef):
    for i in range(x.shape[0]):
        lp[i] = poly_log(x[i])
        lm[i] = math.log(x[i])
    for i in range(y.shape[0]):
        ep[i] = poly_exp(y[i])
        em[i] = math.exp(y[i])
        ef[i] = poly_exp_fma(y[i])


def logexp_accuracy(n, seed=7):
    rng = np.random.default_rng(seed)
    x = 10.0 ** rng.uniform(-30, 3, n)          # err2 values that occur
    y = rng.uniform(-60.0, 5.0, n)              # exponents that occur (0.17 lerr - 0.04 lfacold)
    lp, lm, ep, em, ef = (np.empty(n) for _ in range(5))
    _logexp_both(x, y, lp, lm, ep, em, ef)
    return (int(ulp_distance(lp, lm).max()), int(ulp_distance(ep, em).max()),
            int(ulp_distance(ef, em).max()))


@nb.njit(inline="always", error_model="numpy")
def zero_sin(x):
    """Timing ablation only: no sine at all (the model becomes Lorenz-like without the
    potential, so step counts differ; only ns/step is meaningful)."""
    return 0.0 * x


@nb.njit(inline="always", error_model="numpy")
def parabola_sin(x):
    """Timing ablation only: a 7-flop periodic stand-in for sin (parabolic arcs, C^1), so
    that the dynamics and step counts stay of the same kind while the sine costs ~nothing."""
    t = x * 0.15915494309189535
    t = t - ((t + RND) - RND)               # [-0.5, 0.5]
    return 8.0 * t * (1.0 - 2.0 * abs(t))


# combos: name -> (sine, log, exp[, arithmetic])
COMBOS = {
    "libm": (libm_sin, libm_log, libm_exp),
    "polysin": (poly_sin, libm_log, libm_exp),
    "polyall": (poly_sin, poly_log, poly_exp),
    "polyfma": (poly_sin_fma, poly_log, poly_exp_fma),
    "nosin": (zero_sin, poly_log, poly_exp_fma),
    "parabola": (parabola_sin, poly_log, poly_exp_fma),
    "fmaall": (poly_sin_fma, poly_log, poly_exp_fma, "fma"),
    "fmaparabola": (parabola_sin, poly_log, poly_exp_fma, "fma"),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--t-end", type=float, default=2000.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ulp-n", type=int, default=10_000_000)
    ap.add_argument("--lanes", default="4,8")
    ap.add_argument("--variants", default="c,o,f", help="lane-loop variants: 'c' constant trip "
                    "count L, three loops per stage; 'o' trip count read at run time; 'f' "
                    "constant trip count, one fused loop per stage; 's' one loop per step (the whole "
                    "attempted step of a lane in one loop body); 'x' = 'f' plus the X-extremum features "
                    "(V_MIN, V_MAX, maxima count, ring buffer; scalar search only on flagged "
                    "lanes with a sign change of X' at theta = 0, 1/3, 2/3, 1); 'xb' the same but the scalar "
                    "search on every lane passing dopri5.py's bound test")
    ap.add_argument("--combos", default="libm,polysin,polyall",
                    help="sine / controller log-exp: libm | polysin (poly sine, libm log/exp) | "
                    "polyall (poly sine, poly log/exp)")
    ap.add_argument("--tols", default="1e-3:1e-6,1e-8:1e-11")
    ap.add_argument("--skip-production", action="store_true")
    ap.add_argument("--skip-ulp", action="store_true")
    ap.add_argument("--asm-dir", default="/tmp/lanes_asm")
    args = ap.parse_args()

    print(f"# numba {nb.__version__}, numpy {np.__version__}, threads {nb.get_num_threads()}, "
          f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS')}, "
          f"{time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}")
    try:
        print("# load average at start:", open("/proc/loadavg").read().split()[:3])
    except OSError:
        pass
    print(f"# SVML in use: {nb.config.USING_SVML}")

    # ---- sine accuracy
    if not args.skip_ulp:
        for use_fma in (False, True):
            name = "poly_sin_fma" if use_fma else "poly_sin"
            t0 = time.perf_counter()
            rows, worst_m, worst_ld, n_diff, count = sine_accuracy(args.ulp_n, use_fma)
            print(f"\n## {name} accuracy ({count} arguments, {time.perf_counter() - t0:.1f} s)")
            print("| arguments | n | max ulp distance to math.sin | # != math.sin | max err poly "
                  "(ulp, vs sinl) | max err math.sin (ulp, vs sinl) |")
            print("|---|---|---|---|---|---|")
            for r in rows:
                print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.3f} | {r[5]:.3f} |")
            print(f"{name}: max ulp distance to math.sin: {worst_m}; max error vs sinl: "
                  f"{worst_ld:.3f} ulp; {n_diff} of {count} differ from math.sin")
        ul, ue, uef = logexp_accuracy(1_000_000)
        print(f"\ncontroller poly_log / poly_exp / poly_exp_fma vs math.log / math.exp on 1e6 "
              f"arguments each: max {ul} / {ue} / {uef} ulp")

    # ---- kernels: key (name, combo) -> (kernel, lane width or 0)
    combos = [c for c in args.combos.split(",") if c]
    lane_widths = [int(v) for v in args.lanes.split(",") if v]
    variants = [v for v in args.variants.split(",") if v]
    kernels = {}
    Yw, Pw = grid(2)
    t0 = time.perf_counter()
    for cname in combos:
        sf, lf, ef = COMBOS[cname][:3]
        ar = COMBOS[cname][3] if len(COMBOS[cname]) > 3 else "plain"
        kernels[("scalar", cname)] = (make_scalar(sf, lf, ef, ar), 0)
        for L in lane_widths:
            for var in variants:
                kernels[(f"lanes{L}{var}", cname)] = (
                    make_lanes(L, sf, opaque=(var == "o"), logf=lf, expf=ef,
                               fused=(var in ("f", "x", "xb")), arith=ar, onestep=(var == "s"),
                               features=(1 if var == "xb" else (2 if var == "x" else 0))), L)
    for key, (k, L) in kernels.items():
        run(k, Yw, Pw, 10.0, 1e-3, 1e-6, 1.0, 10**7, L)
    print(f"\n# compiled {len(kernels)} kernels in {time.perf_counter() - t0:.1f} s "
          f"(lanesLc: trip count L a compile-time constant; lanesLo: read at run time)")
    prod = None
    if not args.skip_production:
        t0 = time.perf_counter()
        prod = production_kernel()
        run_production(prod, Yw, Pw, 10.0, 1e-3, 1e-6, 1.0, 10**7)
        print(f"# production kernel compiled/loaded in {time.perf_counter() - t0:.1f} s")

    # ---- asm
    os.makedirs(args.asm_dir, exist_ok=True)
    keys = list(kernels)
    print(f"\n## generated code (numba inspect_asm of the whole module; files in {args.asm_dir})")
    st = {k: asm_stats(kernels[k][0], os.path.join(args.asm_dir, f"{k[0]}_{k[1]}.s"))
          for k in keys}
    names = list(next(iter(st.values())).keys())
    print("| count | " + " | ".join(f"{a} {b}" for a, b in keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for nm in names:
        print(f"| {nm} | " + " | ".join(str(st[k][nm]) for k in keys) + " |")

    # ---- measurements
    Y0, P = grid(args.n)
    N = Y0.shape[0]
    t_end = args.t_end
    h_max = t_end / 10.0
    max_steps = 10**8
    print(f"\n## throughput: {N} trajectories ({args.n} x {args.n} grid, A in [0.01, 2], "
          f"B in [0.05, 10]), sigma = r = 10, IC (pi/B, 0, 0, 0), t_end {t_end:g}, "
          f"h_max {h_max:g}, 1 thread, best of {args.repeat}")
    for tol in args.tols.split(","):
        rtol, atol = (float(v) for v in tol.split(":"))
        print(f"\n### rtol {rtol:g}, atol {atol:g}  (load {open('/proc/loadavg').read().split()[0]})")
        res = {}
        feats_res = {}
        print("| kernel | sine / log-exp | best s | all runs s | traj/s | steps (acc+rej) | "
              "ns/step | lane utilisation | x scalar-libm |")
        print("|---|---|---|---|---|---|---|---|---|")
        base = None
        for key in keys:
            kern, lanes = kernels[key]
            times = []
            for _ in range(args.repeat):
                dt, oy, oi, ot, stats = run(kern, Y0, P, t_end, rtol, atol, h_max,
                                            max_steps, lanes)
                times.append(dt)
            res[key] = (oy, oi, ot)
            best = min(times)
            steps = int(oi[:, 1].sum() + oi[:, 2].sum())
            if key == ("scalar", "libm"):
                base = best
            util = f"{steps / (stats[0] * lanes):.3f}" if lanes else ""
            if key[0].endswith(("x", "xb")):
                feats_res[key] = run.last_features
                util += f" (scalar event calls on {stats[2] / oi[:, 1].sum():.3f} of accepted steps)"
            ratio = f"{base / best:.2f}" if base else ""
            print(f"| {key[0]} | {key[1]} | {best:.3f} | "
                  f"{', '.join(f'{v:.3f}' for v in times)} | {N / best:.1f} | {steps} | "
                  f"{best / steps * 1e9:.1f} | {util} | {ratio} |", flush=True)
        if prod is not None:
            times = []
            for _ in range(args.repeat):
                dt, py, pacc, psteps = run_production(prod, Y0, P, t_end, rtol, atol, h_max,
                                                      max_steps)
                times.append(dt)
            best = min(times)
            ratio = f"{base / best:.2f}" if base else ""
            print(f"| production integrate_batch_kernel (features, no Lyapunov, 1 thread) | "
                  f"libm | {best:.3f} | {', '.join(f'{v:.3f}' for v in times)} | "
                  f"{N / best:.1f} | {int(psteps)} | {best / psteps * 1e9:.1f} | | {ratio} |")
            if ("scalar", "libm") in res:
                same_acc = int((pacc == res[("scalar", "libm")][1][:, 1]).sum())
                same_y = int(np.all(py.view(np.int64) == res[("scalar", "libm")][0].view(np.int64),
                                    axis=1).sum())
                print(f"\nproduction vs scalar-libm: same accepted steps {same_acc}/{N}, "
                      f"bitwise same final state {same_y}/{N}")
            PF, PR, lay = run_production.last
            for key, (of, ring) in feats_res.items():
                if key[1] != "libm":
                    continue
                same = [int((of[:, 0] == PF[:, lay.V_MIN]).sum()),
                        int((of[:, 1] == PF[:, lay.V_MAX]).sum()),
                        int((of[:, 2] == PF[:, lay.N_MAXIMA]).sum())]
                rows_ok = 0
                for j in range(N):
                    m = int(min(of[j, 2], 64))
                    rows_ok += int(np.array_equal(np.sort(ring[j, :m, 0]), np.sort(PR[j, :m, 0])))
                print(f"{key[0]}-libm features vs production: same V_MIN {same[0]}/{N}, V_MAX "
                      f"{same[1]}/{N}, N_MAXIMA {same[2]}/{N}, same ring-buffer times {rows_ok}/{N}")
        # ---- equality checks
        print()
        for cname in combos:
            sy, si, stt = res[("scalar", cname)]
            for key in keys:
                if key[1] != cname or key[0] == "scalar":
                    continue
                ly, li, lt = res[key]
                same_i = int(np.all(si == li, axis=1).sum())
                same_y = int(np.all(sy.view(np.int64) == ly.view(np.int64), axis=1).sum())
                same_t = int((stt.view(np.int64) == lt.view(np.int64)).sum())
                print(f"{key[0]}-{cname} vs scalar-{cname}: same (status, accepted, rejected) "
                      f"{same_i}/{N}, bitwise same final state {same_y}/{N}, same t_final "
                      f"{same_t}/{N}")
        if ("scalar", "libm") in res:
            sy, si, _ = res[("scalar", "libm")]
            for cname in combos:
                if cname == "libm":
                    continue
                py_, pi_, _ = res[("scalar", cname)]
                bit = int(np.all(sy.view(np.int64) == py_.view(np.int64), axis=1).sum())
                vis = np.any(np.abs(py_ - sy) > 1e-6 * (1.0 + np.abs(sy)), axis=1)
                print(f"{cname} vs libm (scalar kernels): bitwise same final state {bit}/{N}, "
                      f"visibly different (|dy| > 1e-6 (1 + |y|) in some component) "
                      f"{int(vis.sum())}/{N}, same accepted-step count "
                      f"{int((si[:, 1] == pi_[:, 1]).sum())}/{N}, status ok "
                      f"{int((si[:, 0] == 0).sum())}/{N} (libm) {int((pi_[:, 0] == 0).sum())}/{N}")
                dv = np.abs(py_[:, 0] - sy[:, 0]) / t_end
                print(f"   mean speed x(t_end)/t_end differs by > 1e-3: {int((dv > 1e-3).sum())}/{N}"
                      f", by > 1e-2: {int((dv > 1e-2).sum())}/{N}")
                if vis.any():
                    j = np.nonzero(vis)[0]
                    print("   visibly different at (A, B):",
                          ", ".join(f"({P[k, 2]:.3f}, {P[k, 3]:.3f})" for k in j[:60]),
                          "..." if len(j) > 60 else "")
            acc = si[:, 1]
            print(f"accepted steps per trajectory (scalar-libm): min {acc.min()}, median "
                  f"{int(np.median(acc))}, max {acc.max()}, mean {acc.mean():.0f}; rejected "
                  f"total {si[:, 2].sum()}")


if __name__ == "__main__":
    main()
