"""Accuracy and code-generation tests of the vectorisable sine (``pilotwave.numerics.sincos``).

The references are independent of the module:

* glibc's ``math.sin``/``math.cos``. The bound is <= 1 ulp from them. Below 105414350 they
  are within about 0.52 ulp of the true value (see ``GLIBC_BRANRED`` for above).
* the true value, with a bound of < 1 ulp, from two references that are checked against each
  other. Long double ``sinl``/``cosl`` (x87, 64-bit significand) serves on 2e5 arguments,
  where numpy's longdouble has that precision. An exact big-integer evaluation (pi by
  Machin's formula, fixed-point Taylor series) serves on about 4000 arguments, including all
  the hardest doubles to reduce.

The hardest doubles come from the continued fraction of pi/2 2^(52-e). They are the doubles
closest to a multiple of pi/2 in each binade [2^e, 2^(e+1)). The same expansion gives a
certified lower bound on |x - k pi/2| below SINCOS_MAX_ARG, and that bound is what makes the
reduction's error negligible there (``test_reduction_error_is_negligible_below_the_limit``).

ULP distances compare the float64 bit patterns on a monotone integer line where +0 and -0
coincide. The signs of zeros are tested separately.
"""

from __future__ import annotations

import math
import platform
import re
import time
from fractions import Fraction

import numba as nb
import numpy as np
import pytest

from pilotwave.numerics import explog as E
from pilotwave.numerics import sincos as S

LIMIT = S.SINCOS_MAX_ARG
HALF_PI = math.pi / 2
# glibc (2.28 and later) reduces |x| >= 105414350 with __branred. At the hardest doubles to
# reduce there, its sin is up to ~2 ulp from the true value: 1.98 ulp at
# x = 115689413.36222704 (glibc 2.36), where sincos is 0.016 ulp from it. Comparisons with
# glibc on those arguments stop at this bound, and the exact reference covers them.
GLIBC_BRANRED = 105414350.0

# ---------------------------------------------------------------- ulp distance


SIGN = np.uint64(0x8000000000000000)
MAGNITUDE = np.uint64(0x7FFFFFFFFFFFFFFF)


@nb.njit(inline="always", error_model="numpy")
def _key(u):
    """Monotone uint64 key of a float64 bit pattern u (-0 and +0 get the same key)."""
    return SIGN - (u & MAGNITUDE) if u & SIGN else SIGN + u


@nb.njit(error_model="numpy")
def _ulp_distance_bits(ua, ub):
    out = np.empty(ua.shape[0], np.uint64)
    for i in range(ua.shape[0]):
        ka = _key(ua[i])
        kb = _key(ub[i])
        out[i] = ka - kb if ka > kb else kb - ka
    return out


def ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Number of float64 values between a and b, elementwise (finite, same shape)."""
    a = np.ascontiguousarray(a, np.float64)
    b = np.ascontiguousarray(b, np.float64)
    return _ulp_distance_bits(a.view(np.uint64), b.view(np.uint64))


@nb.njit(error_model="numpy")
def _evaluate(x, checked):
    n = x.shape[0]
    s, c, ms, mc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        s[i], c[i] = S.sincos_checked(x[i]) if checked else S.sincos(x[i])
        ms[i] = math.sin(x[i])
        mc[i] = math.cos(x[i])
    return s, c, ms, mc


def evaluate(x, checked=False):
    return _evaluate(np.ascontiguousarray(x, np.float64), checked)


# ---------------------------------------------------------------- exact reference

def _pi_scaled(bits: int) -> int:
    """pi 2^bits, truncated (error < 2^-bits + 1 unit), Machin: 16 atan(1/5) - 4 atan(1/239)."""
    g = bits + 30
    one = 1 << g

    def atan_inv(m: int) -> int:
        total = term = one // m
        k, m2, sign = 1, m * m, -1
        while term:
            term //= m2
            k += 2
            total += sign * (term // k)
            sign = -sign
        return total

    return (16 * atan_inv(5) - 4 * atan_inv(239)) >> 30


PI_BITS = 1500
PI_SCALED = _pi_scaled(PI_BITS)
PI = Fraction(PI_SCALED, 1 << PI_BITS)


def exact_sincos(x: float) -> tuple[Fraction, Fraction]:
    """sin x and cos x with a relative error below 2^-190 (finite x, |x| < 2^1000)."""
    if x == 0.0:
        return Fraction(0), Fraction(1)
    e = math.frexp(x)[1] - 1                  # |x| in [2^e, 2^(e+1))
    if abs(x) < 0.5:
        k, F = 0, 200 - e                     # no reduction; x 2^F is an integer
        Y = int(Fraction(x) * (1 << F))
    else:
        # |x - k pi/2| >= 2^-62 for every double: 264 fractional bits leave >= 200 bits of y
        F = 264
        N = F + max(e, 0) + 40
        A = PI_SCALED >> (PI_BITS - N)         # pi 2^N
        X = int(Fraction(x) * (1 << N))
        k = (2 * X + A // 2) // A              # round(x / (pi/2))
        Y = (X - k * A // 2) >> (N - F)
    one = 1 << F
    sn, cs = 0, 0
    term = Y                                   # y^(2j+1)/(2j+1)!
    j = 0
    while term:
        sn += term
        j += 1
        term = -(term * Y * Y >> (2 * F)) // ((2 * j) * (2 * j + 1))
    term = one
    j = 0
    while term:
        cs += term
        j += 1
        term = -(term * Y * Y >> (2 * F)) // ((2 * j - 1) * (2 * j))
    sn, cs = Fraction(sn, one), Fraction(cs, one)
    q = k % 4
    return [(sn, cs), (cs, -sn), (-sn, -cs), (-cs, sn)][q]


def ulps_from(f: float, exact: Fraction) -> float:
    """|f - exact| in units of the last place of exact (float64, subnormals included)."""
    if exact == 0:
        return 0.0 if f == 0 else math.inf
    mag = abs(exact)
    e = mag.numerator.bit_length() - mag.denominator.bit_length()
    if Fraction(2) ** e > mag:
        e -= 1                                 # now 2^e <= |exact| < 2^(e+1)
    ulp = Fraction(2) ** (max(e, -1022) - 52)
    return float(abs(Fraction(f) - exact) / ulp)


# ---------------------------------------------------------------- hard arguments

def _convergents(a: Fraction, qmax: int) -> list[tuple[int, int]]:
    """(p, q) of the continued-fraction convergents of a with q <= qmax."""
    out = []
    p0, q0, p1, q1 = 0, 1, 1, 0
    while True:
        t = a.numerator // a.denominator
        p0, q0, p1, q1 = p1, q1, t * p1 + p0, t * q1 + q0
        if q1 > qmax:
            return out
        out.append((p1, q1))
        if a == t:
            return out
        a = 1 / (a - t)


def reduction_lower_bound(e: int) -> Fraction:
    """A certified lower bound on |x - k pi/2| over doubles x in [2^e, 2^(e+1)), k >= 1.

    x = M 2^(e-52) with M in [2^52, 2^53), so |x - k pi/2| = 2^(e-52) |M - k alpha| with
    alpha = pi/2 2^(52-e). For every k < q_{n+1}, |k alpha - M| >= |q_n alpha - p_n| (best
    approximation by the convergents). Here q_n is the last convergent <= k_max."""
    alpha = PI / 2 * Fraction(2) ** (52 - e)
    k_max = math.ceil(Fraction(2) ** (e + 1) / (PI / 2))
    p, q = _convergents(alpha, k_max)[-1]
    # PI is pi truncated to 1500 bits: the bound's own error is far below its size
    return abs(q * alpha - p) * Fraction(2) ** (e - 52)


def hard_arguments(max_arg: float) -> np.ndarray:
    """Doubles in [1, max_arg) closest to multiples of pi/2, per binade, with neighbours."""
    xs = []
    e = 0
    while 2.0 ** e < max_arg:
        alpha = PI / 2 * Fraction(2) ** (52 - e)
        k_lo = math.floor(Fraction(2) ** e / (PI / 2))
        k_hi = math.ceil(Fraction(2) ** (e + 1) / (PI / 2))
        for _, q in _convergents(alpha, k_hi)[-4:]:
            for j in range(max(1, -(-k_lo // q)), min(k_hi // q, -(-k_lo // q) + 3) + 1):
                m = round(j * q * alpha)
                if 2**52 <= m < 2**53:
                    x = math.ldexp(m, e - 52)
                    if x < max_arg:
                        xs.extend(x + d * math.ulp(x) for d in range(-2, 3))
        e += 1
    xs = np.unique(np.array(xs))
    return np.concatenate([xs, -xs])


# ---------------------------------------------------------------- argument sets

def argument_sets() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20261215)
    n = 150_000
    sign = rng.choice([-1.0, 1.0], n)
    k_small = rng.integers(-600_000, 600_001, n)
    k_large = rng.integers(-int(LIMIT / HALF_PI) + 1, int(LIMIT / HALF_PI), 50_000)
    below = LIMIT - np.arange(1, 25_001) * math.ulp(LIMIT / 2)   # the last doubles below 2^30
    return {
        "|x| <= pi/4 uniform": rng.uniform(-math.pi / 4, math.pi / 4, n),
        "|x| <= 1e4 uniform": rng.uniform(-1e4, 1e4, n),
        "|x| <= 1e6 uniform": rng.uniform(-1e6, 1e6, n),
        "|x| in [1e-300, 1e6] log-uniform": sign * 10.0 ** rng.uniform(-300, 6, n),
        "|x| in [1, 2^30) log-uniform": sign[:100_000] * 2.0 ** rng.uniform(0, 30, 100_000),
        "within 1e-6 of k pi/2, |k| <= 6e5": k_small * HALF_PI + rng.uniform(-1e-6, 1e-6, n),
        "within 1e-6 of k pi/2, |x| < 2^30": k_large * HALF_PI + rng.uniform(-1e-6, 1e-6,
                                                                              50_000),
        "just below the limit": np.concatenate([below, -below,
                                                LIMIT * (1 - rng.uniform(0, 1e-3, 50_000))]),
        "hardest to reduce, [1, 105414350)": hard_arguments(GLIBC_BRANRED),
    }


@pytest.fixture(scope="module")
def sets():
    return argument_sets()


# ---------------------------------------------------------------- tests against glibc

def test_within_one_ulp_of_libm(sets):
    total = 0
    report = []
    for name, x in sets.items():
        assert np.all(np.abs(x) < LIMIT), name
        s, c, ms, mc = evaluate(x)
        ds, dc = ulp_distance(s, ms), ulp_distance(c, mc)
        report.append(f"{name}: n {len(x)}, max {ds.max()}/{dc.max()} ulp, "
                      f"differ {int((ds > 0).sum())}/{int((dc > 0).sum())}")
        assert ds.max() <= 1 and dc.max() <= 1, report[-1]
        # the checked variant is the same function in range
        s2, c2, _, _ = evaluate(x, checked=True)
        assert np.array_equal(s2.view(np.int64), s.view(np.int64))
        assert np.array_equal(c2.view(np.int64), c.view(np.int64))
        total += len(x)
    assert total >= 1_000_000
    print("\n".join(report))


def test_special_values():
    tiny = np.array([5e-324, 1e-320, 2.2250738585072014e-308, 1e-300, 1e-100, 1e-20, 1e-9,
                     2.0**-27, 2.0**-26])
    x = np.concatenate([[0.0, -0.0], tiny, -tiny])
    s, c, ms, mc = evaluate(x)
    assert np.array_equal(s.view(np.int64), ms.view(np.int64))     # sin(x) = x, sign of 0
    assert np.array_equal(np.signbit(s), np.signbit(x))
    assert np.array_equal(c, mc)
    assert S.sin(-0.0) == 0.0 and math.copysign(1.0, S.sin(-0.0)) == -1.0
    assert S.cos(-0.0) == 1.0 and S.sincos(0.0) == (0.0, 1.0)
    for v in (math.inf, -math.inf, math.nan):
        for f in (S.sincos, S.sincos_checked):
            assert all(math.isnan(r) for r in f(v)), (f, v)
        assert math.isnan(S.sin(v)) and math.isnan(S.cos(v))
        assert not S.in_range(v)
    assert S.fma(0.1, 10.0, -1.0) == 5.551115123125783e-17      # one rounding, not two
    assert S.fma(1.0 + 2**-30, 1.0 - 2**-30, -1.0) == -(2.0**-60)


def test_checked_is_libm_beyond_the_limit():
    rng = np.random.default_rng(5)
    above = LIMIT + np.arange(0, 25_000) * math.ulp(LIMIT)          # 2^30 and up
    huge = np.array([1e10, 1e15, 2.0**51, 2.0**52, 1e22, 1e100, 1e300, 1.7976931348623157e308])
    x = np.concatenate([above, -above, LIMIT * (1 + rng.uniform(0, 1e-3, 25_000)),
                        10.0 ** rng.uniform(9.04, 308, 25_000), huge, -huge])
    assert not np.any([S.in_range(v) for v in huge])
    assert S.in_range(np.nextafter(LIMIT, 0)) and not S.in_range(LIMIT)
    s, c, ms, mc = evaluate(x, checked=True)
    assert np.array_equal(s.view(np.int64), ms.view(np.int64))
    assert np.array_equal(c.view(np.int64), mc.view(np.int64))


# ---------------------------------------------------------------- tests against the true value

def _sample(sets, per_set, rng):
    return {name: (x if len(x) <= per_set else rng.choice(x, per_set, replace=False))
            for name, x in sets.items()}


@pytest.mark.skipif(np.finfo(np.longdouble).nmant < 63, reason="long double is not 80-bit")
def test_below_one_ulp_of_the_true_value_long_double(sets):
    """Against sinl/cosl (64-bit significand: their own error is ~1/2000 of a double ulp)."""
    sample = _sample(sets, 25_000, np.random.default_rng(1))
    worst = {}
    for name, x in sample.items():
        s, c, ms, mc = evaluate(x)
        xl = x.astype(np.longdouble)
        for label, got, ref in (("sin", s, np.sin(xl)), ("cos", c, np.cos(xl))):
            m, e = np.frexp(ref)
            ulp = np.ldexp(np.longdouble(1), np.maximum(e - 53, -1074))
            err = np.abs((got.astype(np.longdouble) - ref) / ulp).astype(np.float64)
            worst[(name, label)] = float(err.max())
    print("\n".join(f"{k}: {v:.3f} ulp" for k, v in worst.items()))
    assert max(worst.values()) < 1.0


def test_below_one_ulp_of_the_true_value_exact():
    """Against the exact big-integer reference, which is itself checked against glibc."""
    rng = np.random.default_rng(2)
    x = np.concatenate([
        rng.uniform(-math.pi / 4, math.pi / 4, 300), rng.uniform(-1e4, 1e4, 300),
        rng.choice([-1.0, 1.0], 300) * 2.0 ** rng.uniform(-1074, 30, 300),
        rng.integers(-2**29, 2**29, 300) * HALF_PI + rng.uniform(-1e-6, 1e-6, 300),
        LIMIT * (1 - rng.uniform(0, 1e-3, 200)),
        hard_arguments(LIMIT)])                               # all of them, to 2^30
    s, c, ms, mc = evaluate(x)
    ours = np.empty(len(x))
    libm = np.empty(len(x))
    for i in range(len(x)):
        es, ec = exact_sincos(float(x[i]))
        ours[i] = max(ulps_from(s[i], es), ulps_from(c[i], ec))
        libm[i] = max(ulps_from(ms[i], es), ulps_from(mc[i], ec))
    glibc_range = np.abs(x) < GLIBC_BRANRED
    print(f"\n{len(x)} arguments: max error {ours.max():.3f} ulp; glibc "
          f"{libm[glibc_range].max():.3f} ulp below {GLIBC_BRANRED:.0f}, "
          f"{libm[~glibc_range].max():.3f} ulp above")
    assert ours.max() < 1.0
    assert libm[glibc_range].max() < 0.6            # the reference agrees with glibc


@pytest.mark.skipif(np.finfo(np.longdouble).nmant < 63, reason="long double is not 80-bit")
def test_the_two_references_agree():
    rng = np.random.default_rng(3)
    hard = hard_arguments(LIMIT)
    x = np.concatenate([rng.uniform(-1e6, 1e6, 200), hard[rng.choice(len(hard), 200)],
                        10.0 ** rng.uniform(-300, 300, 100)])
    sl, cl = np.sin(x.astype(np.longdouble)), np.cos(x.astype(np.longdouble))
    for i in range(len(x)):
        es, ec = exact_sincos(float(x[i]))
        for ld, ex in ((sl[i], es), (cl[i], ec)):
            assert abs(Fraction(*ld.as_integer_ratio()) - ex) <= abs(ex) * Fraction(1, 2**60)


def test_reduction_error_is_negligible_below_the_limit():
    """The module's reduction error bound (|n| 1e-48 + 2^-106 |y|) relative to the smallest
    |x - k pi/2| of any double in [1, SINCOS_MAX_ARG). For |x| < 1, |y| >= min(|x|, pi/2 - 1)."""
    bounds = [reduction_lower_bound(e) for e in range(0, int(math.log2(LIMIT)))]
    smallest = float(min(bounds))
    assert 6e-19 < smallest < 6.3e-19             # at x = 45.553093477052, binade 2^5
    n_max = LIMIT / HALF_PI + 1
    assert n_max * 1e-48 / smallest < 2.0**-69
    # and the bound's inputs: pi/2 - HI - MID - LO is below 2^-163
    resid = PI / 2 - Fraction(S.HALF_PI_HI) - Fraction(S.HALF_PI_MID) - Fraction(S.HALF_PI_LO)
    assert abs(resid) < Fraction(2) ** -163
    assert float(PI / 2 - Fraction(S.HALF_PI_HI)) == S.HALF_PI_MID
    assert float(2 / PI) == S.TWO_OVER_PI


# ---------------------------------------------------------------- vectorisation

def _host_has(*features: str) -> bool:
    import llvmlite.binding as llvm
    flat = llvm.get_host_cpu_features().flatten().split(",")
    return all(f"+{f}" in flat for f in features)


def _functions(asm: str) -> dict[str, str]:
    """Function label -> body, from an assembly listing (local .L labels stay in the body)."""
    out: dict[str, list[str]] = {}
    body: list[str] = []
    for line in asm.splitlines():
        m = re.match(r"^([^\s.#][^\s:]*):", line)
        if m:
            body = out.setdefault(m.group(1), [])
        else:
            body.append(line)
    return {name: "\n".join(lines) for name, lines in out.items()}


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 asm only")
@pytest.mark.skipif(not _host_has("avx2", "fma"), reason="needs AVX2 and FMA")
def test_a_loop_of_sincos_vectorises():
    """A loop over x[i] that calls ``sincos`` compiles to packed FMAs and no call. Its trip
    count is known only at run time: LLVM inlines ``sincos`` (``jit.inlined``) after its
    function passes, which fully unroll a constant 16-iteration loop of bare calls first, so
    such a toy loop has nothing left to vectorise; the lane kernel's loops carry more than one
    call each and vectorise (tests/test_lanes.py counts their packed FMAs)."""

    @nb.njit(error_model="numpy")
    def lane_loop(x, s, c):
        for i in range(x.shape[0]):
            s[i], c[i] = S.sincos(x[i])

    x = np.linspace(-1e4, 1e4, 64)
    s, c = np.empty(64), np.empty(64)
    lane_loop(x, s, c)
    assert np.array_equal(s, np.array([S.sin(v) for v in x]))
    asm = lane_loop.inspect_asm(lane_loop.signatures[0])
    # the kernel itself, not the CPython wrapper that follows it
    bodies = _functions(asm)
    (kernel,) = [body for name, body in bodies.items()
                 if name.startswith("_ZN") and "lane_loop" in name and "cpython" not in name]
    packed_fma = len(re.findall(r"\bvfn?m(?:add|sub)\w*pd\s.*[yz]mm", kernel))
    packed = len(re.findall(r"\bv\w+pd\s.*[yz]mm", kernel))
    print(f"\nkernel: {packed_fma} packed FMAs, {packed} packed pd instructions on ymm/zmm")
    # 17 FMAs per sincos: at least one vector's worth
    assert packed_fma >= 17
    assert not re.search(r"\b(sin|cos)(@PLT)?\b", kernel)
    assert "call" not in kernel


# ---------------------------------------------------------------- 10^8 arguments (slow)

SM_GAMMA = np.uint64(0x9E3779B97F4A7C15)
SM_M1 = np.uint64(0xBF58476D1CE4E5B9)
SM_M2 = np.uint64(0x94D049BB133111EB)
N_CATEGORIES = 8


@nb.njit(inline="always", error_model="numpy")
def _unit(i, stream):
    """A uniform double in [0, 1) from (index, stream) (splitmix64)."""
    z = np.uint64(i) * np.uint64(4) + np.uint64(stream) + SM_GAMMA
    z = (z ^ (z >> np.uint64(30))) * SM_M1
    z = (z ^ (z >> np.uint64(27))) * SM_M2
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * 2.0**-53


@nb.njit(inline="always", error_model="numpy")
def _argument(i, cat):
    u = 2.0 * _unit(i, 0) - 1.0
    if cat == 0:
        return u * (math.pi / 4)
    if cat == 1:
        return u * 1e4
    if cat == 2:
        return u * 1e6
    if cat == 3:
        return u * 5e7                       # the range B x reaches with t_end = 1e5
    if cat == 4:
        return u * LIMIT
    if cat == 5:                             # log-uniform, |x| in [2^-30, 2^30)
        return math.copysign(2.0 ** (60.0 * _unit(i, 1) - 30.0), u)
    if cat == 6:                             # within 1e-6 of k pi/2, |x| < 2^30
        return math.floor(u * (LIMIT / HALF_PI - 1.0)) * HALF_PI + 1e-6 * (2.0 * _unit(i, 1) - 1.0)
    # through sincos_checked: log-uniform |x| in [1, 1e300], mostly beyond the limit
    return math.copysign(10.0 ** (300.0 * _unit(i, 1)), u)


@nb.njit(parallel=True, error_model="numpy")
def _max_ulp_chunked(n, chunk):
    n_chunks = (n + chunk - 1) // chunk
    worst = np.zeros((n_chunks, N_CATEGORIES, 2), np.uint64)
    differ = np.zeros((n_chunks, N_CATEGORIES, 2), np.int64)
    for ch in nb.prange(n_chunks):
        lo = ch * chunk
        m = min(chunk, n - lo)
        s, c, ms, mc = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
        for j in range(m):
            i = lo + j
            cat = i % N_CATEGORIES
            x = _argument(i, cat)
            if cat == N_CATEGORIES - 1:
                s[j], c[j] = S.sincos_checked(x)
            else:
                s[j], c[j] = S.sincos(x)
            ms[j] = math.sin(x)
            mc[j] = math.cos(x)
        ds = _ulp_distance_bits(s.view(np.uint64), ms.view(np.uint64))
        dc = _ulp_distance_bits(c.view(np.uint64), mc.view(np.uint64))
        for j in range(m):
            cat = (lo + j) % N_CATEGORIES
            worst[ch, cat, 0] = max(worst[ch, cat, 0], ds[j])
            worst[ch, cat, 1] = max(worst[ch, cat, 1], dc[j])
            differ[ch, cat, 0] += ds[j] != 0
            differ[ch, cat, 1] += dc[j] != 0
    return worst, differ


@pytest.mark.slow
def test_1e8_arguments_within_one_ulp_of_libm():
    _max_ulp_chunked(1000, 256)                            # compile
    t0 = time.perf_counter()
    worst, differ = _max_ulp_chunked(100_000_000, 1 << 16)
    dt = time.perf_counter() - t0
    worst = worst.max(axis=0)
    differ = differ.sum(axis=0)
    print(f"\n1e8 arguments in {dt:.1f} s on {nb.get_num_threads()} thread(s); per category "
          f"(sin, cos): max ulp {worst.tolist()}, differ {differ.tolist()}")
    assert worst.max() <= 1


# ---- the controller's log and exp (numerics/explog.py)

@nb.njit(cache=True)
def _log_exp(x, y, lo, ex):
    for i in range(x.size):
        lo[i] = E.log(x[i])
        ex[i] = E.exp(y[i])


def test_log_and_exp_within_one_ulp_of_glibc():
    """10^6 arguments each: log over the whole normal range and near 1, exp over its clamp
    range [-700, 700] and near 0 (the controller's arguments lie well inside both)."""
    rng = np.random.default_rng(11)
    n = 250_000
    x = np.concatenate([10.0 ** rng.uniform(-307, 308, n), rng.uniform(0.5, 2.0, n),
                        1.0 + rng.uniform(-1e-6, 1e-6, n), 2.0 ** rng.integers(-1020, 1020, n)])
    y = np.concatenate([rng.uniform(-700, 700, n), rng.uniform(-1, 1, n),
                        rng.uniform(-1e-8, 1e-8, n), rng.integers(-700, 700, n).astype(float)])
    lo, ex = np.empty_like(x), np.empty_like(y)
    _log_exp(x, y, lo, ex)
    for got, ref in ((lo, np.log(x)), (ex, np.exp(y))):
        d = np.abs(got.view(np.int64) - ref.view(np.int64))
        assert d.max() <= 1
    assert E.exp(-1e6) > 0.0 and np.isfinite(E.exp(1e6))     # clamped, never 0 or inf


def test_sin_is_nan_beyond_its_range():
    @nb.njit
    def both(x):
        return S.sin(x), S.cos(x)
    for x in (LIMIT, -LIMIT, 1e12, np.inf, np.nan):
        assert all(np.isnan(v) for v in both(x))
    x = np.nextafter(LIMIT, 0)
    assert both(x) == S.sincos(x)
