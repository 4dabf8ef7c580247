"""Tests for pilotwave.stability against independent references.

References: numpy eigenvalues of the models' own Jacobians at ``model.equilibrium``, the paper's
closed forms (eqs. 4-6, App. A) written out here, numpy's polynomial roots, the product formula
for the discriminant, and the paper's statements of the Descartes cases.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from pilotwave import stability
from pilotwave.cli import main
from pilotwave.errors import ParameterError
from pilotwave.model import FULL, LOWMEMORY, Params, equilibrium

RNG_SEED = 20240607
ODD_K = (1, 3, -1, 7)
EVEN_K = (0, 2, -2, 4)


def random_params(rng: np.random.Generator, r_max: float = 40.0) -> Params:
    return Params(sigma=rng.uniform(0.5, 40.0), r=rng.uniform(0.0, r_max),
                  A=rng.uniform(0.1, 3.0), B=rng.uniform(0.1, 10.0))


def paper_cubic(p: Params, k: int) -> np.ndarray:
    """Eq. (4), written out independently of the module."""
    s = (-1) ** k
    AB = p.A * p.B
    return np.array([1.0, p.sigma + 1.0, p.sigma * (1.0 - p.r - s * AB), -s * AB * p.sigma])


def paper_r_c(p: Params) -> float:
    return 1.0 + p.A * p.B * p.sigma / (p.sigma + 1.0)


def assert_same_spectrum(got: np.ndarray, want: np.ndarray, rtol: float) -> None:
    """Every eigenvalue matched to a distinct one within rtol times the spectral scale."""
    assert len(got) == len(want)
    tol = rtol * max(1.0, float(np.abs(want).max()))
    remaining = list(want)
    for z in got:
        i = int(np.argmin([abs(z - w) for w in remaining]))
        assert abs(z - remaining[i]) <= tol, (got, want)
        remaining.pop(i)


def real_positive_count(roots: np.ndarray) -> int:
    return int(np.sum((roots.imag == 0) & (roots.real > 0)))


# --------------------------------------------------------------------------------------------
# Jacobian and eigenvalues


@pytest.mark.parametrize("k", ODD_K + EVEN_K)
def test_eigenvalues_match_numpy_eigvals_of_model_jacobian(k: int) -> None:
    rng = np.random.default_rng(RNG_SEED + k)
    for _ in range(40):
        p = random_params(rng)
        want = np.linalg.eigvals(FULL.jacobian(p, equilibrium(p, k)))
        got = stability.eigenvalues(p, k)
        assert_same_spectrum(got, want, rtol=1e-10)
        assert np.all(np.diff(got.real) <= 0.0)  # descending real part
        assert -1.0 in got


@pytest.mark.parametrize("k", (1, 2))
def test_jacobian_is_the_papers_matrix(k: int) -> None:
    p = Params(sigma=10.0, r=15.0, A=1.0, B=5.0)
    s = (-1) ** k
    want = np.array([[0, 1, 0, 0], [s * 50.0, -10, 10, 0], [0, 15, -1, 0], [0, 0, 0, -1]])
    np.testing.assert_array_equal(stability.jacobian(p, k), want)
    np.testing.assert_array_equal(stability.jacobian(p, k, "lowmemory"),
                                  [[0, 1], [s * 50.0, 10.0 * (15.0 / math.e - 1.0)]])


@pytest.mark.parametrize("k", (1, 2))
def test_characteristic_polynomial_is_det_of_jacobian(k: int) -> None:
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        p = random_params(rng)
        poly = stability.characteristic_polynomial(p, k)
        np.testing.assert_allclose(poly.factor, paper_cubic(p, k), rtol=1e-14)
        np.testing.assert_allclose(poly.coefficients, np.polymul([1.0, 1.0], paper_cubic(p, k)),
                                   rtol=1e-14)
        np.testing.assert_allclose(poly.coefficients, np.poly(stability.jacobian(p, k)),
                                   rtol=1e-10, atol=1e-10 * p.sigma * (1 + p.r))
        low = stability.characteristic_polynomial(p, k, "lowmemory")
        assert low.coefficients == low.factor and low.trivial_roots == ()
        np.testing.assert_allclose(
            low.factor, [1.0, p.sigma * (1 - p.r / math.e), -(-1) ** k * p.sigma * p.A * p.B],
            rtol=1e-14)


# --------------------------------------------------------------------------------------------
# The odd-k boundary, eqs. (5)-(6)


def test_odd_k_threshold_is_r_c() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(50):
        sigma, A, B = rng.uniform(0.5, 40.0), rng.uniform(0.1, 3.0), rng.uniform(0.1, 10.0)
        r_c = 1.0 + A * B * sigma / (sigma + 1.0)
        assert stability.critical_r(sigma, A, B) == pytest.approx(r_c, rel=1e-15)

        def max_re(r: float) -> float:
            return stability.analyze(Params(sigma, r, A, B), k=1).max_real_part

        assert max_re(r_c * (1 - 1e-6)) < 0.0 < max_re(r_c * (1 + 1e-6))
        assert max_re(0.0) < 0.0 and max_re(0.5 * r_c) < 0.0 and max_re(2.0 * r_c) > 0.0
        r_star = brentq(max_re, 0.5 * r_c, 1.5 * r_c, xtol=1e-14, rtol=1e-15)
        assert abs(r_star - r_c) < 1e-9 * r_c


def test_complex_pair_at_r_c_is_plus_minus_i_omega() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(50):
        p0 = random_params(rng)
        p = Params(p0.sigma, paper_r_c(p0), p0.A, p0.B)
        omega = math.sqrt(p.A * p.B * p.sigma / (p.sigma + 1.0))
        res = stability.analyze(p, k=1)
        assert res.omega == pytest.approx(omega, rel=1e-14)
        assert stability.onset_frequency(p.sigma, p.A, p.B) == pytest.approx(omega, rel=1e-14)
        tol = 1e-9 * max(1.0, omega)
        assert abs(res.eigenvalues[0] - 1j * omega) < tol
        assert abs(res.eigenvalues[1] + 1j * omega) < tol
        assert res.r_c == pytest.approx(p.r, rel=1e-15)


def test_even_k_always_has_a_positive_real_root() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    for i in range(100):
        p = random_params(rng, r_max=1.0 if i % 2 else 40.0)
        for k in EVEN_K:
            res = stability.analyze(p, k)
            assert real_positive_count(res.eigenvalues) == 1
            assert not res.stable and res.max_real_part > 0.0
            assert math.isnan(res.r_c) and math.isnan(res.omega)
            assert res.to_json()["r_c"] is None and res.to_json()["omega"] is None


def test_zero_AB_has_a_zero_root_and_is_not_stable() -> None:
    for p in (Params(10.0, 0.5, 0.0, 5.0), Params(10.0, 0.5, 1.0, 0.0)):
        for k in (1, 2):
            res = stability.analyze(p, k)
            assert res.max_real_part == 0.0 and not res.stable
            assert res.r_c == 1.0 and res.omega == 0.0
            assert res.descartes.zero_roots == 1


def test_stability_map_broadcasts_and_matches_critical_r() -> None:
    sigma = np.linspace(0.5, 40.0, 30)[:, None]
    A, B = 1.0, 5.0
    r_c = stability.critical_r(sigma, A, B)
    assert r_c.shape == (30, 1)
    rel = np.array([1 - 1e-6, 1 + 1e-6])
    m = stability.stability_map(sigma, r_c * rel, A, B)
    assert m.shape == (30, 2)
    assert np.all(m[:, 0] < 0) and np.all(m[:, 1] > 0)
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(20):
        p = random_params(rng)
        for k in (1, 2):
            want = np.roots(paper_cubic(p, k)).real.max()
            got = stability.stability_map(p.sigma, p.r, p.A, p.B, k)
            assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("bad", [{"sigma": [1.0, 0.0]}, {"r": [1.0, np.nan]},
                                 {"B": [np.inf, 1.0]}, {"A": -1.0}, {"sigma": "x"}])
def test_vectorised_functions_validate(bad: dict) -> None:
    args = {"sigma": 1.0, "r": 1.0, "A": 1.0, "B": 1.0} | bad
    with pytest.raises(ParameterError):
        stability.stability_map(**args)
    if "r" not in bad:
        with pytest.raises(ParameterError):
            stability.critical_r(args["sigma"], args["A"], args["B"])


# --------------------------------------------------------------------------------------------
# Discriminant and Descartes


def product_discriminant(roots: np.ndarray) -> float:
    return float(np.prod([(a - b) ** 2 for i, a in enumerate(roots) for b in roots[i + 1:]]).real)


@pytest.mark.parametrize("k", (1, 2))
def test_discriminant_sign_agrees_with_roots(k: int) -> None:
    rng = np.random.default_rng(RNG_SEED + 4 + k)
    seen = {True: 0, False: 0}
    for i in range(400):
        # Small AB often gives three real roots, larger AB a complex pair.
        scale = 10.0 ** rng.uniform(-4, 1)
        p = Params(rng.uniform(0.5, 40.0), rng.uniform(0.0, 40.0),
                   scale * rng.uniform(0.1, 3.0), rng.uniform(0.1, 10.0))
        a1, a2, a3 = paper_cubic(p, k)[1:]
        terms = [a1**2 * a2**2, 4 * a2**3, 4 * a1**3 * a3, 27 * a3**2, 18 * a1 * a2 * a3]
        delta = stability.discriminant(p, k)
        if abs(delta) < 1e-8 * sum(abs(t) for t in terms):
            continue  # near a double root the sign is round-off
        roots = np.roots(paper_cubic(p, k))
        all_real = bool(np.all(np.abs(roots.imag) <= 1e-12 * np.abs(roots).max()))
        assert (delta > 0) == all_real
        assert stability.analyze(p, k).roots_real == all_real
        assert delta == pytest.approx(product_discriminant(roots), rel=1e-6)
        seen[all_real] += 1
    if k % 2:
        assert seen[True] > 20 and seen[False] > 20
    else:  # p(-inf) < 0 <= p(-1) = sigma r, p(0) = -AB sigma < 0: three real roots
        assert seen[False] == 0 and seen[True] > 300


def test_papers_odd_k_discriminant_formula() -> None:
    p = Params(sigma=10.0, r=15.0, A=1.0, B=5.0)
    a1, a2, a3 = 11.0, 10.0 * (1 - 15 + 5), 50.0
    want = a1**2 * a2**2 - 4 * a2**3 - 4 * a1**3 * a3 - 27 * a3**2 + 18 * a1 * a2 * a3
    assert stability.discriminant(p, 1) == pytest.approx(want, rel=1e-15)


def test_descartes_cases_of_the_paper() -> None:
    rng = np.random.default_rng(RNG_SEED + 5)
    for _ in range(200):
        p = random_params(rng)
        odd = stability.descartes_case(p, 1)
        if p.r < 1 + p.A * p.B:
            assert odd.positive_real_roots == (0,) and odd.negative_real_roots == (3, 1)
            assert odd.case == "trough (odd k), r < 1 + AB"
        else:
            assert odd.positive_real_roots == (2, 0) and odd.negative_real_roots == (1,)
            assert odd.case == "trough (odd k), r > 1 + AB"
        even = stability.descartes_case(p, 2)
        assert even.positive_real_roots == (1,) and even.negative_real_roots == (2, 0)
        for k, case in ((1, odd), (2, even)):
            roots = np.roots(paper_cubic(p, k))
            assert real_positive_count(roots) in case.positive_real_roots
            assert int(np.sum((roots.imag == 0) & (roots.real < 0))) in case.negative_real_roots


# --------------------------------------------------------------------------------------------
# Low-memory model


@pytest.mark.parametrize("k", (1, 2, -3))
def test_lowmemory_eigenvalues_match_numpy(k: int) -> None:
    rng = np.random.default_rng(RNG_SEED + 6)
    for _ in range(100):
        p = random_params(rng, r_max=10.0)
        y = np.array([equilibrium(p, k)[0], 0.0])
        want = np.linalg.eigvals(LOWMEMORY.jacobian(p, y))
        assert_same_spectrum(stability.eigenvalues(p, k, "lowmemory"), want, rtol=1e-10)


def test_lowmemory_threshold_is_e_for_odd_k() -> None:
    rng = np.random.default_rng(RNG_SEED + 7)
    for _ in range(50):
        p = random_params(rng)

        def analyze_at(r: float, k: int = 1) -> stability.StabilityResult:
            return stability.analyze(Params(p.sigma, r, p.A, p.B), k, "lowmemory")

        assert analyze_at(math.e * (1 - 1e-9)).stable
        assert not analyze_at(math.e * (1 + 1e-9)).stable
        at = analyze_at(math.e)
        w = math.sqrt(p.A * p.B * p.sigma)
        assert at.r_c == math.e and at.omega == pytest.approx(w, rel=1e-14)
        np.testing.assert_allclose(at.eigenvalues, [1j * w, -1j * w], atol=1e-12 * max(1, w))
        assert not analyze_at(p.r, k=2).stable


# --------------------------------------------------------------------------------------------
# Validation


@pytest.mark.parametrize("k", [1.0, 1.5, True, "1", None])
def test_non_integer_k_is_rejected(k: object) -> None:
    with pytest.raises(ParameterError, match="k"):
        stability.analyze(Params(1.0, 1.0, 1.0, 1.0), k=k)  # type: ignore[arg-type]


def test_unknown_model_is_rejected() -> None:
    with pytest.raises(ParameterError, match="model"):
        stability.analyze(Params(1.0, 1.0, 1.0, 1.0), model="foo")


def test_numpy_integer_k_is_accepted() -> None:
    res = stability.analyze(Params(1.0, 1.0, 1.0, 1.0), k=np.int64(3))
    assert res.k == 3 and isinstance(res.to_json()["k"], int)


any_float = st.floats(allow_nan=True, allow_infinity=True)


@settings(max_examples=300, deadline=None)
@given(sigma=any_float, r=any_float, A=any_float, B=any_float,
       k=st.one_of(st.integers(-10**6, 10**6), st.floats(), st.booleans()),
       model=st.sampled_from(["full", "lowmemory", "nonsense"]))
def test_random_input_gives_valid_result_or_parameter_error(sigma, r, A, B, k, model) -> None:
    try:
        res = stability.analyze(Params(sigma, r, A, B), k=k, model=model)
    except ParameterError:
        return
    assert len(res.eigenvalues) == (4 if model == "full" else 2)
    assert np.all(np.isfinite(res.eigenvalues))
    assert res.stable == (res.max_real_part < 0.0)
    assert res.max_real_part == res.eigenvalues.real.max()
    json.dumps(res.to_json(), allow_nan=False)  # strict JSON: NaN is emitted as null


# --------------------------------------------------------------------------------------------
# Command line


def run_cli(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(["stability", *args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


PAPER_POINT = ("--sigma", "10", "--r", "15", "--A", "1", "--B", "5")


def test_cli_json(capsys: pytest.CaptureFixture) -> None:
    code, out, _ = run_cli(capsys, *PAPER_POINT, "--json")
    assert code == 0
    assert out.count("\n") == 1
    data = json.loads(out)
    assert {"eigenvalues", "stable", "r_c", "omega", "discriminant", "max_real_part", "k",
            "model", "descartes", "parameters", "characteristic_polynomial"} <= set(data)
    assert data["stable"] is False and data["r_c"] == pytest.approx(1 + 50 / 11)
    assert all(len(z) == 2 for z in data["eigenvalues"]) and len(data["eigenvalues"]) == 4


def test_cli_even_k_and_lowmemory_json(capsys: pytest.CaptureFixture) -> None:
    code, out, _ = run_cli(capsys, *PAPER_POINT, "--k", "2", "--json")
    assert code == 0 and json.loads(out)["omega"] is None
    code, out, _ = run_cli(capsys, *PAPER_POINT, "--model", "lowmemory", "--json")
    data = json.loads(out)
    assert code == 0 and data["model"] == "lowmemory" and data["r_c"] == pytest.approx(math.e)


def test_cli_human_summary(capsys: pytest.CaptureFixture) -> None:
    code, out, err = run_cli(capsys, *PAPER_POINT)
    assert code == 0 and "unstable" in out and "r_c" in out and err == ""


@pytest.mark.parametrize("bad", [
    ("--sigma", "0", "--r", "5", "--A", "1", "--B", "5"),
    ("--sigma", "nan", "--r", "5", "--A", "1", "--B", "5"),
    ("--sigma", "1", "--r", "5", "--A", "1", "--B", "inf"),
    ("--sigma", "1", "--r", "-1", "--A", "1", "--B", "5"),
    (*PAPER_POINT, "--model", "foo"),
    (*PAPER_POINT, "--k", "1.5"),
    ("--sigma", "1", "--r", "5", "--a", "1", "--B", "5"),  # option names are case-sensitive
])
def test_cli_bad_input_exits_2_with_one_line(capsys: pytest.CaptureFixture, bad: tuple) -> None:
    code, out, err = run_cli(capsys, *bad, "--json")
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.strip()


def test_vectorised_maps_match_the_scalar_functions():
    """stability_map / discriminant_map (used for Fig. 2) against analyze / discriminant."""
    from pilotwave.stability import discriminant, discriminant_map, eigenvalues, stability_map

    for sigma, r, A, B in [(5.0, 20.0, 1.0, 5.0), (10.0, 3.0, 0.5, 0.5), (0.5, 1.2, 2.0, 1.0)]:
        p = Params(sigma, r, A, B)
        for k in (1, 2):
            assert np.isclose(float(discriminant_map(sigma, r, A, B, k)), discriminant(p, k),
                              rtol=1e-12)
            lam = eigenvalues(p, k)
            cubic = lam[np.abs(lam + 1) > 1e-9]
            assert np.isclose(float(stability_map(sigma, r, A, B, k)), max(cubic.real), atol=1e-9)
    # the paper's alpha_1..alpha_3 for odd k
    sigma, r, AB = 3.0, 7.0, 2.0
    a1, a2, a3 = sigma + 1, sigma * (1 - r + AB), AB * sigma
    paper = a1**2 * a2**2 - 4 * a2**3 - 4 * a1**3 * a3 - 27 * a3**2 + 18 * a1 * a2 * a3
    assert np.isclose(float(discriminant_map(sigma, r, AB, 1.0, 1)), paper)
