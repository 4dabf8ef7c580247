"""A vectorisable natural logarithm and exponential for numba: the step controller's two calls.

Each attempted Dormand-Prince step needs one log (of the squared error norm) and one exp (the
controller's step ratio), and each accepted step with the variational equations one more log
(the tangent vector's growth, for the Lyapunov exponent). ``math.log`` and ``math.exp`` compile
to glibc calls, which keep a loop over SIMD lanes scalar (no SVML in this llvmlite). The
functions here are arithmetic, bit operations and selects without branches, so a lane loop
that calls them vectorises. They use no fastmath (``fma`` is the exactly rounded IEEE
operation).

* ``log(x)``: fdlibm's ``e_log`` kernel after the exponent is read from the bits: x = 2^k m
  with m in [sqrt(2)/2, sqrt(2)), f = m - 1, s = f/(2 + f), and a degree-14 minimax polynomial
  in s. Valid for normal positive x: below 1 ulp from the true value, at most 1 ulp from
  glibc (tests/test_sincos.py checks 10^6 arguments over the whole normal range). Zero and
  subnormal x give about -709 instead of -inf or the true value (the controller clamps both to
  the same step ratio); negative, NaN or infinite x give unspecified finite numbers, so
  callers select those away.
* ``exp(y)``: y = n ln 2 + r with |r| <= ln 2 / 2 (Cody-Waite, two parts of ln 2), the degree-13
  Taylor polynomial of e^r by Horner's rule with FMAs, and 2^n from the exponent bits. y is
  clamped to [-700, 700], so the result is always a normal number. At most 1 ulp from glibc on
  that range.

The structure and the coefficients of the logarithm are fdlibm's (FreeBSD msun ``e_log.c``),
under this permissive notice:

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
    Developed at SunSoft, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this software is freely granted,
    provided that this notice is preserved.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import ir
from numba.extending import intrinsic

from .sincos import float_bits, fma
from .jit import inlined

__all__ = ["exp", "log"]

LN2_HI = 6.93147180369123816490e-01      # ln 2, upper 32 bits (exact products with k)
LN2_LO = 1.90821492927058770002e-10      # ln 2 - LN2_HI
INV_LN2 = 1.44269504088896338700e+00
ROUND_SHIFT = 6755399441055744.0         # 1.5 * 2^52: (t + ROUND_SHIFT) - ROUND_SHIFT rounds t
SQRT2 = 1.4142135623730951
LG1 = 6.666666666666735130e-01           # fdlibm's log polynomial
LG2 = 3.999999999940941908e-01
LG3 = 2.857142874366239149e-01
LG4 = 2.222219843214978396e-01
LG5 = 1.818357216161805012e-01
LG6 = 1.531383769920937332e-01
LG7 = 1.479819860511658591e-01
EXP_CLAMP = 700.0


@intrinsic
def bits_float(typingctx, n):
    """The float64 with the IEEE 754 bit pattern of an int64 (the inverse of ``float_bits``)."""
    sig = nb.types.float64(nb.types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return sig, codegen


@inlined
def log(x: float) -> float:
    """Natural logarithm of a normal positive x, branch-free (see the module docstring)."""
    bits = float_bits(x)
    k = ((bits >> 52) & 0x7FF) - 1023
    m = bits_float((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)     # [1, 2)
    big = m > SQRT2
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


@inlined
def exp(y: float) -> float:
    """e^y for y clamped to [-700, 700], branch-free (see the module docstring)."""
    y = min(max(y, -EXP_CLAMP), EXP_CLAMP)
    fn = fma(y, INV_LN2, ROUND_SHIFT) - ROUND_SHIFT
    r = fma(-fn, LN2_LO, fma(-fn, LN2_HI, y))
    p = 1.0 / 6227020800.0
    p = fma(p, r, 1.0 / 479001600.0)
    p = fma(p, r, 1.0 / 39916800.0)
    p = fma(p, r, 1.0 / 3628800.0)
    p = fma(p, r, 1.0 / 362880.0)
    p = fma(p, r, 1.0 / 40320.0)
    p = fma(p, r, 1.0 / 5040.0)
    p = fma(p, r, 1.0 / 720.0)
    p = fma(p, r, 1.0 / 120.0)
    p = fma(p, r, 1.0 / 24.0)
    p = fma(p, r, 1.0 / 6.0)
    p = fma(p, r, 0.5)
    p = fma(p, r, 1.0)
    p = fma(p, r, 1.0)
    return p * bits_float((np.int64(fn) + 1023) << 52)
