"""A vectorisable sine and cosine for numba: one branch-free reduction, fdlibm's kernels.

numba compiles ``math.sin`` to a call into glibc. LLVM cannot vectorise that call (this
llvmlite has no SVML), so a loop over SIMD lanes that needs sin(B x) stays scalar. The
functions here are arithmetic and selects, without branches, so a loop that calls them
vectorises. They are inlined into the caller (``jit.inlined``) and use no fastmath.

* ``sincos(x)`` returns (sin x, cos x) from one reduction. The lane integrator's variational
  equations need cos(B x) at the argument of sin(B x). ``sin_cos`` is ``sincos`` with NaN
  beyond the validity range, and ``sin`` and ``cos`` are its halves, so a caller that takes
  both from one ``sin_cos`` (a model's ``rhs_jvp_at``) gets the same bits for half the work.
* Reduction, Cody-Waite by pi/2 with FMAs. n = round(x 2/pi), and y = x - n pi/2 becomes a
  double-double y0 + y1 through the split ``HALF_PI_HI + HALF_PI_MID + HALF_PI_LO``:
  * ``x - n HALF_PI_HI`` is exact in one fma;
  * a second fma splits ``n HALF_PI_MID`` exactly into two doubles;
  * a TwoSum gathers the rest.

  For |x| < 2^30, the error of y is below |n| 1e-48 + 2^-106 |y|. Every double in [1, 2^30)
  has |x - k pi/2| >= 6.1e-19. That bound comes from the continued fraction of pi/2 and is
  checked in tests/test_sincos.py. So the relative error of y is below 2^-69.
* Kernels: fdlibm's minimax polynomials ``__kernel_sin(y0, y1)`` (degree 13) and
  ``__kernel_cos(y0, y1)`` (degree 14) on [-pi/4, pi/4], evaluated with FMAs. The quadrant
  n mod 4 is read from the bits of the rounded product, and selects use it to pick the pair
  and the signs.

Error bound, for |x| < SINCOS_MAX_ARG = 2^30 (about 1.07e9): **below 1 ulp from the true
value**, and **at most 1 ulp from glibc's math.sin/math.cos**. Measured against the true
value: at most 0.79 ulp on 10^7 random arguments (long double reference), and 0.67 ulp on
4e3 arguments that include the hardest doubles to reduce (exact reference). Against glibc:
10^8 random arguments, plus the hardest doubles below 105414350. Above 105414350, glibc
switches to another reduction and is itself up to 2 ulp wrong at the hardest doubles, where
sincos stays below 1 ulp. sin(+-0) = +-0, sin(x) = x for tiny and subnormal x, and NaN or
+-inf gives NaN.

Validity range. The arguments that occur are B x with B <= ~50 and |x| <= (speed ~10) t_end.
That is below 5e7 for t_end up to 1e5, 20 times inside the range. For |x| >= SINCOS_MAX_ARG,
``sincos`` returns unspecified values: it degrades gradually, and the reduction is
meaningless from |x| ~ 2^51.

``sincos_checked`` is correct for every x: below 1 ulp in range, glibc's math.sin and
math.cos outside it. Its branch stops vectorisation. So a lane loop calls ``sincos`` and
flags out-of-range lanes cheaply, with ``big = max(big, abs(x))`` or an ``or`` of
``not in_range(x)`` in the same vectorised loop. On the rare pass where a lane is flagged, it
recomputes that lane with ``sincos_checked`` in scalar code. ``in_range`` is False for NaN
and +-inf, and ``sincos_checked`` then returns NaN.

The kernels' coefficients and structure are fdlibm's (FreeBSD msun ``k_sin.c``, ``k_cos.c``),
under this permissive notice:

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
    Developed at SunSoft, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this software is freely granted,
    provided that this notice is preserved.
"""

from __future__ import annotations

import math

import numba as nb
from llvmlite import ir
from numba.extending import intrinsic

from .jit import inlined

__all__ = ["SINCOS_MAX_ARG", "cos", "float_bits", "fma", "in_range", "sin", "sin_cos", "sincos",
           "sincos_checked", "two_sum"]

SINCOS_MAX_ARG = 2.0**30
"""For |x| below this, ``sincos`` has an error below 1 ulp (see the module docstring)."""

TWO_OVER_PI = 6.36619772367581382433e-01     # 2/pi rounded (fdlibm's invpio2)
ROUND_SHIFT = 6755399441055744.0             # 1.5 * 2^52: (t + ROUND_SHIFT) has ulp 1
HALF_PI_HI = 1.5707963267948966192e+00       # pi/2 rounded to a double
HALF_PI_MID = 6.1232339957367660360e-17      # pi/2 - HALF_PI_HI, rounded
HALF_PI_LO = -1.4973849048591698329e-33      # pi/2 - HALF_PI_HI - HALF_PI_MID, rounded

# fdlibm __kernel_sin: sin(y) ~ y + S1 y^3 + S2 y^5 + ... + S6 y^13 on [-pi/4, pi/4]
SIN_S1 = -1.66666666666666324348e-01
SIN_S2 = 8.33333333332248946124e-03
SIN_S3 = -1.98412698298579493134e-04
SIN_S4 = 2.75573137070700676789e-06
SIN_S5 = -2.50507602534068634195e-08
SIN_S6 = 1.58969099521155010221e-10
# fdlibm __kernel_cos: cos(y) ~ 1 - y^2/2 + C1 y^4 + C2 y^6 + ... + C6 y^14 on [-pi/4, pi/4]
COS_C1 = 4.16666666666666019037e-02
COS_C2 = -1.38888888888741095749e-03
COS_C3 = 2.48015872894767294178e-05
COS_C4 = -2.75573143513906633035e-07
COS_C5 = 2.08757232129817482790e-09
COS_C6 = -1.13596475577881948265e-11


@intrinsic
def _llvm_fma(typingctx, a, b, c):
    sig = nb.types.float64(nb.types.float64, nb.types.float64, nb.types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        f = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(f, args)
    return sig, codegen


@intrinsic
def float_bits(typingctx, x):
    """The IEEE 754 bit pattern of a float64 as an int64 (a bitcast; numba code only)."""
    sig = nb.types.int64(nb.types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return sig, codegen


@inlined
def fma(a: float, b: float, c: float) -> float:
    """a * b + c with a single rounding (``llvm.fma.f64``; ``vfmadd`` on x86-64 with FMA).

    An exactly specified IEEE 754 operation, not a fastmath contraction: the result is the
    same on every machine (LLVM calls libm's fma where the CPU has none, which is slow)."""
    return _llvm_fma(a, b, c)


@inlined
def two_sum(a: float, b: float) -> tuple[float, float]:
    """(s, e) with s = fl(a + b) and s + e = a + b exactly (Knuth's TwoSum)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@inlined
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x), branch-free, each with an error below 1 ulp for |x| < 2^30.

    The result is unspecified for |x| >= SINCOS_MAX_ARG (use ``sincos_checked``, or test
    ``in_range``). NaN and +-inf give (NaN, NaN), and sin(-0.0) = -0.0."""
    t = fma(x, TWO_OVER_PI, ROUND_SHIFT)
    fn = t - ROUND_SHIFT                     # n = round(x 2/pi), as a double
    q = float_bits(t)                        # low bits of t are n mod 2^51 (two's complement)
    r1 = fma(-fn, HALF_PI_HI, x)             # exact
    p2h = fn * HALF_PI_MID
    p2l = fma(fn, HALF_PI_MID, -p2h)         # p2h + p2l = n HALF_PI_MID exactly
    s, e1 = two_sum(r1, -p2h)                # s + e1 = r1 - p2h exactly
    lo = fma(-fn, HALF_PI_LO, e1 - p2l)
    y0 = s + lo                              # y0 + y1 = x - n pi/2, |y0| <= ~pi/4
    y1 = (s - y0) + lo
    z = y0 * y0
    w = z * z
    # fdlibm __kernel_sin(y0, y1, 1)
    v = z * y0
    rs = fma(z * w, fma(z, SIN_S6, SIN_S5), fma(z, fma(z, SIN_S4, SIN_S3), SIN_S2))
    ks = y0 - fma(-v, SIN_S1, fma(z, fma(-v, rs, 0.5 * y1), -y1))
    # fdlibm __kernel_cos(y0, y1)
    rc = fma(w * w, fma(z, fma(z, COS_C6, COS_C5), COS_C4),
             z * fma(z, fma(z, COS_C3, COS_C2), COS_C1))
    hz = 0.5 * z
    wc = 1.0 - hz
    kc = wc + (((1.0 - wc) - hz) + fma(z, rc, -(y0 * y1)))
    # quadrant n mod 4 = 0, 1, 2, 3: (sin, cos) = (ks, kc), (kc, -ks), (-ks, -kc), (-kc, ks)
    odd = (q & 1) != 0
    sn = kc if odd else ks
    cs = ks if odd else kc
    sn = -sn if (q & 2) != 0 else sn
    cs = -cs if ((q + 1) & 2) != 0 else cs
    sn = x if x == 0.0 else sn               # keep the sign of zero (y0 + lo gives +0)
    return sn, cs


@inlined
def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x), branch-free, each below 1 ulp for |x| < 2^30, and (NaN, NaN) beyond: a
    model's equations get a NaN, and its trajectory the status "non-finite", instead of a wrong
    number. ``sin`` and ``cos`` are its halves, so a caller that needs both (a model's equations
    with their variational equations) pays for one reduction and gets the same bits."""
    s, c = sincos(x)
    ok = in_range(x)
    return (s if ok else math.nan), (c if ok else math.nan)


@inlined
def sin(x: float) -> float:
    """sin x: the first half of ``sin_cos`` (below 1 ulp for |x| < 2^30, NaN beyond)."""
    return sin_cos(x)[0]


@inlined
def cos(x: float) -> float:
    """cos x: the second half of ``sin_cos``."""
    return sin_cos(x)[1]


@inlined
def in_range(x: float) -> bool:
    """True where ``sincos(x)`` is valid: |x| < SINCOS_MAX_ARG (False for NaN and +-inf)."""
    return abs(x) < SINCOS_MAX_ARG


@inlined
def sincos_checked(x: float) -> tuple[float, float]:
    """(sin x, cos x) for every x: ``sincos`` where ``in_range(x)``, else math.sin/math.cos.

    In range, the error is below 1 ulp. Outside it, the result is exactly glibc's. NaN and
    +-inf give NaN. It has a branch, so it is for the scalar fix-up of flagged lanes, not for
    lane loops."""
    if in_range(x):
        return sincos(x)
    return math.sin(x), math.cos(x)
