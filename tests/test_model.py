"""Tests for pilotwave.model: initial conditions (docs/models.md), validation at the boundary,
and the right-hand sides against their Jacobians.

References are independent of the code under test: the ICs are written out from docs/models.md,
the Jacobian-vector products are checked against central finite differences of ``rhs`` and
against ``model.jacobian``, and the hypothesis test only accepts a valid result or a
``ParameterError``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from pilotwave.errors import ParameterError
from pilotwave.model import FULL, LOWMEMORY, InitialCondition, Params, get_model
from pilotwave.simulation import trajectory
from pilotwave.solvers import layout as L
from pilotwave.solvers.presets import SolverSettings, resolve_settings

POINTS = [(10.0, 10.0, 1.0, 5.0), (20.0, 15.0, 1.0, 5.0), (35.0, 35.0, 1.0, 5.0),
          (4.5, 19.5, 1.0, 5.0), (10.0, 10.0, 0.6, 1.55)]


# ---------------------------------------------------------------- initial conditions (full)

@pytest.mark.parametrize("sigma, r, A, B", POINTS)
def test_stationary_ic_is_exactly_pi_over_B(sigma, r, A, B):
    p = Params(sigma, r, A, B)
    y = FULL.initial_state(p, InitialCondition("stationary"))
    assert y.dtype == np.float64 and y.shape == (4,)
    # exactly math.pi / B, nothing added: the round-off of sin(B * pi/B) is the only perturbation
    assert y[0] == math.pi / B
    assert y[1] == 0.0 and y[2] == 0.0 and y[3] == 0.0
    assert abs(math.sin(B * y[0])) < 1e-15


@pytest.mark.parametrize("sigma, r, A, B", POINTS)
def test_walker_ic(sigma, r, A, B):
    p = Params(sigma, r, A, B)
    y = FULL.initial_state(p, InitialCondition("walker"))
    u = math.sqrt(r - 1.0)
    assert y[0] == math.pi / B
    assert y[1] == u and y[2] == u and y[3] == r - 1.0


@pytest.mark.parametrize("x0, X0", [(0.3, 1.0), (None, 3.0), (-2.5, -0.7), (0.0, 0.0)])
def test_custom_ic(x0, X0):
    p = Params(10.0, 10.0, 1.0, 5.0)
    y = FULL.initial_state(p, InitialCondition("custom", x0=x0, X0=X0))
    expected_x = math.pi / 5.0 if x0 is None else x0
    assert y[0] == expected_x
    assert y[1] == X0 and y[2] == X0 and y[3] == X0 ** 2


@pytest.mark.parametrize("kind, kw", [("stationary", {}), ("walker", {}),
                                      ("custom", {"x0": 0.3, "X0": 1.0})])
def test_perturbation_adds_to_X_only(kind, kw):
    p = Params(10.0, 10.0, 1.0, 5.0)
    base = FULL.initial_state(p, InitialCondition(kind, **kw))
    pert = FULL.initial_state(p, InitialCondition(kind, perturbation=1e-8, **kw))
    assert pert[1] == base[1] + 1e-8
    assert pert[0] == base[0] and pert[2] == base[2] and pert[3] == base[3]


# ---------------------------------------------------------------- initial conditions (low-memory)

def test_lowmemory_ics():
    p = Params(2.0, 5.0, 0.5, 2.0)
    assert list(LOWMEMORY.initial_state(p, InitialCondition("stationary"))) == [math.pi / 2.0, 0.0]
    y = LOWMEMORY.initial_state(p, InitialCondition("custom", x0=0.3, X0=1.5))
    assert list(y) == [0.3, 1.5]
    y = LOWMEMORY.initial_state(p, InitialCondition("custom", X0=-1.0))
    assert list(y) == [math.pi / 2.0, -1.0]
    pert = LOWMEMORY.initial_state(p, InitialCondition("stationary", perturbation=1e-8))
    assert pert[1] == 1e-8
    with pytest.raises(ParameterError) as e:
        LOWMEMORY.initial_state(Params(2.0, 2.0, 0.5, 2.0), InitialCondition("walker"))
    assert e.value.name == "r"


def test_lowmemory_walker_ic():
    p = Params(2.0, 5.0, 0.5, 2.0)
    # walker: the positive root of v = (r/e) sin v (the free low-memory walker)
    w = LOWMEMORY.initial_state(p, InitialCondition("walker"))
    assert w[0] == math.pi / 2.0
    assert w[1] > 0.0 and abs(5.0 / math.e * math.sin(w[1]) - w[1]) < 1e-14


# ---------------------------------------------------------------- validation

@pytest.mark.parametrize("name, kw", [
    ("sigma", dict(sigma=0.0)), ("sigma", dict(sigma=-1.0)), ("sigma", dict(sigma=math.nan)),
    ("sigma", dict(sigma=math.inf)), ("r", dict(r=-0.1)), ("r", dict(r=math.nan)),
    ("r", dict(r=-math.inf)), ("A", dict(A=-1e-9)), ("A", dict(A=math.inf)),
    ("B", dict(B=-1.0)), ("B", dict(B=math.nan)), ("sigma", dict(sigma="ten")),
])
def test_params_validation_names_the_parameter(name, kw):
    args = dict(sigma=10.0, r=10.0, A=1.0, B=5.0)
    args.update(kw)
    with pytest.raises(ParameterError) as e:
        Params(**args)
    assert e.value.name == name
    assert name in str(e.value)


@pytest.mark.parametrize("kind, kw, name", [
    ("custom", dict(X0=math.nan), "X0"), ("custom", dict(X0=math.inf), "X0"),
    ("custom", dict(x0=-math.inf, X0=1.0), "x0"), ("custom", {}, "X0"),
    ("stationary", dict(perturbation=math.nan), "perturbation"),
    ("bogus", {}, "ic"), ("stationary", dict(X0=1.0), "ic"),
])
def test_ic_validation(kind, kw, name):
    with pytest.raises(ParameterError) as e:
        InitialCondition(kind, **kw)
    assert e.value.name == name


@pytest.mark.parametrize("kind", ["stationary", "walker"])
def test_B_zero_with_an_ic_that_needs_pi_over_B(kind):
    p = Params(10.0, 10.0, 1.0, 0.0)   # B = 0 itself is allowed ...
    with pytest.raises(ParameterError) as e:   # ... but pi/B is not
        FULL.initial_state(p, InitialCondition(kind))
    assert e.value.name == "B"
    with pytest.raises(ParameterError):
        trajectory(p, kind, t_end=1.0)
    # an explicit x0 does not need pi/B
    y = FULL.initial_state(p, InitialCondition("custom", x0=0.5, X0=1.0))
    assert y[0] == 0.5


@pytest.mark.parametrize("r", [1.0, 0.5, 0.0])
def test_walker_needs_r_above_one(r):
    with pytest.raises(ParameterError) as e:
        FULL.initial_state(Params(10.0, r, 1.0, 5.0), InitialCondition("walker"))
    assert e.value.name == "r"


def test_unknown_model_and_preset():
    with pytest.raises(ParameterError) as e:
        get_model("lorenz96")
    assert e.value.name == "model"
    p = Params(10.0, 10.0, 1.0, 5.0)
    with pytest.raises(ParameterError) as e:
        trajectory(p, model="nope", t_end=1.0)
    assert e.value.name == "model"
    with pytest.raises(ParameterError) as e:
        trajectory(p, preset="fast", t_end=1.0)
    assert e.value.name == "preset"


@pytest.mark.parametrize("kw, name", [
    (dict(t_end=0.0), "t_end"), (dict(t_end=-1.0), "t_end"), (dict(t_end=math.nan), "t_end"),
    (dict(t_end=math.inf), "t_end"), (dict(dt_out=0.0), "dt_out"), (dict(dt_out=-0.1), "dt_out"),
    (dict(dt_out=2.0), "dt_out"), (dict(dt_out=math.nan), "dt_out"),
    (dict(rtol=0.0), "rtol"), (dict(rtol=1.0), "rtol"), (dict(atol=-1.0), "atol"),
    (dict(rtol=math.nan), "rtol"), (dict(max_step=0.0), "max_step"),
])
def test_trajectory_validation(kw, name):
    args = dict(t_end=1.0, dt_out=0.1)
    args.update(kw)
    with pytest.raises(ParameterError) as e:
        trajectory(Params(10.0, 10.0, 1.0, 5.0), "stationary", **args)
    assert e.value.name == name


# ---------------------------------------------------------------- right-hand sides

def full_rhs_reference(y, p):
    """Eq. (3) written out again."""
    s, r, A, B = p
    x, X, Y, Z = y
    return np.array([X, s * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z])


def lowmemory_rhs_reference(y, p):
    """Eq. (8) written out again."""
    s, r, A, B = p
    return np.array([y[1], s * ((r / math.e) * math.sin(y[1]) + A * math.sin(B * y[0]) - y[1])])


def call_rhs(model, y, p):
    out = np.empty(model.dim)
    model.rhs(np.asarray(y, float), p, out)
    return out


def call_jvp(model, y, p, v):
    out = np.empty(model.dim)
    model.jvp(np.asarray(y, float), p, np.asarray(v, float), out)
    return out


@pytest.mark.parametrize("model, ref", [(FULL, full_rhs_reference),
                                        (LOWMEMORY, lowmemory_rhs_reference)])
def test_rhs_matches_the_equations(model, ref):
    rng = np.random.default_rng(1)
    for _ in range(20):
        params = Params(*rng.uniform([0.5, 0, 0, 0.1], [40, 40, 3, 10]))
        p = model.pack(params)
        y = rng.normal(size=model.dim) * 3
        np.testing.assert_allclose(call_rhs(model, y, p), ref(y, p), rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("model", [FULL, LOWMEMORY])
def test_jvp_matches_finite_differences_and_jacobian(model):
    rng = np.random.default_rng(2)
    for _ in range(20):
        params = Params(*rng.uniform([0.5, 0, 0, 0.1], [40, 40, 3, 10]))
        p = model.pack(params)
        y = rng.normal(size=model.dim) * 2
        v = rng.normal(size=model.dim)
        jv = call_jvp(model, y, p, v)
        eps = 1e-6
        fd = (call_rhs(model, y + eps * v, p) - call_rhs(model, y - eps * v, p)) / (2 * eps)
        # central differences: error ~ eps^2 |f'''| ~ 1e-12 * sigma * A * B^3
        scale = 1.0 + np.max(np.abs(jv))
        assert np.max(np.abs(jv - fd)) < 1e-6 * scale
        J = model.jacobian(params, y)
        np.testing.assert_allclose(jv, J @ v, rtol=1e-13, atol=1e-13 * scale)


def test_jacobian_at_trough_is_the_papers_matrix():
    params = Params(10.0, 10.0, 1.0, 5.0)
    for k in (1, 2, 3):
        J = FULL.jacobian(params, np.array([k * math.pi / 5.0, 0, 0, 0]))
        expected = np.array([[0, 1, 0, 0], [(-1) ** k * 5.0 * 10.0, -10, 10, 0],
                             [0, 10, -1, 0], [0, 0, 0, -1]], dtype=float)
        np.testing.assert_allclose(J, expected, atol=1e-13)


# ---------------------------------------------------------------- random input at the API

WILD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, -1e300, math.nan, math.inf,
                     -math.inf, 5.0, 10.0, 0.5]),
    st.floats(min_value=-50.0, max_value=50.0),
)
POSITIVE = st.one_of(WILD, st.floats(min_value=1e-3, max_value=40.0))
# bounded step budget: huge sigma or r give tiny step caps; a valid result may then be a
# trajectory that stops with STATUS_MAX_STEPS, which is fine, but must come back quickly
FUZZ_SETTINGS = SolverSettings(preset="default", rtol=1e-6, atol=1e-9, linear_step_cap=True,
                               max_steps=20_000)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sigma=POSITIVE, r=POSITIVE, A=POSITIVE, B=POSITIVE,
       kind=st.sampled_from(["stationary", "walker", "custom", "other"]),
       x0=st.one_of(st.none(), WILD), X0=st.one_of(st.none(), WILD),
       perturbation=st.one_of(st.just(0.0), WILD),
       model=st.sampled_from(["full", "lowmemory", "bad"]))
def test_random_input_gives_a_result_or_parameter_error(sigma, r, A, B, kind, x0, X0,
                                                        perturbation, model):
    try:
        params = Params(sigma, r, A, B)
        ic = InitialCondition(kind, x0=x0, X0=X0, perturbation=perturbation)
        tr = trajectory(params, ic, model=model, t_end=1.0, dt_out=0.25, preset=FUZZ_SETTINGS)
    except ParameterError as e:
        assert e.name and e.name in str(e)
        event(f"ParameterError {e.name}")
        return
    event(f"integrated, status {int(tr.feature('status'))}")
    # a valid result: finite start, samples on the grid, a status code from the layout
    status = int(tr.feature("status"))
    assert status in (L.STATUS_OK, L.STATUS_NONFINITE, L.STATUS_UNDERFLOW, L.STATUS_MAX_STEPS)
    assert tr.samples.shape == (5, tr.model.dim)
    assert np.all(np.isfinite(tr.samples[0]))
    if status == L.STATUS_OK:
        assert tr.feature("t_final") == 1.0
        assert np.all(np.isfinite(tr.final_state))


@settings(max_examples=100, deadline=None)
@given(t_end=st.one_of(WILD, st.floats(min_value=1e-3, max_value=3.0)),
       dt_out=st.one_of(st.none(), WILD, st.floats(min_value=1e-2, max_value=3.0)),
       preset=st.sampled_from(["paper", "default", "reference", "ode45", ""]),
       rtol=st.one_of(st.none(), WILD, st.floats(min_value=1e-12, max_value=0.1)),
       atol=st.one_of(st.none(), WILD, st.floats(min_value=1e-14, max_value=1e-2)))
def test_random_solver_options_give_a_result_or_parameter_error(t_end, dt_out, preset, rtol, atol):
    # keep the output grid small: the sample array is allocated up front
    if (dt_out is not None and isinstance(t_end, float) and math.isfinite(t_end)
            and math.isfinite(dt_out) and 0 < dt_out and t_end > 1e4 * dt_out):
        return
    if isinstance(t_end, float) and math.isfinite(t_end) and t_end > 10.0:
        t_end = 10.0 + (t_end % 1.0)     # valid and bounded runtime; huge t_end has its own test
    try:
        # the options are validated here and by ``trajectory``; the step budget is bounded so
        # that a valid but absurd tolerance (atol = 1e-300 with rtol = 1e-14 takes ~1e7 steps
        # to t = 10) costs a second, not minutes per example (a budget stop is a valid result)
        solver = dataclasses.replace(resolve_settings(preset, rtol, atol), max_steps=200_000)
        tr = trajectory(Params(10.0, 10.0, 1.0, 5.0), InitialCondition("custom", X0=1.0),
                        t_end=t_end, dt_out=dt_out, preset=solver)
    except ParameterError as e:
        assert e.name in str(e)
        return
    status = int(tr.feature("status"))
    if t_end < 1e-300:
        # a denormal t_end: the step cap t_end/10 rounds to 0, reported as a step underflow
        assert status in (L.STATUS_OK, L.STATUS_UNDERFLOW)
        return
    if status == L.STATUS_MAX_STEPS:
        assert tr.feature("steps_accepted") + tr.feature("steps_rejected") == 200_000
        assert solver.atol < 1e-9 or solver.rtol < 1e-9   # only tight tolerances get here
        return
    assert status == L.STATUS_OK
    assert tr.feature("t_final") == t_end
    assert np.all(np.isfinite(tr.final_state))


def test_huge_X0_is_rejected():
    """X0**2 overflows for |X0| > 1.3e154: a ParameterError, not an infinite Z0."""
    with pytest.raises(ParameterError) as e:
        trajectory(Params(1.0, 0.0, 0.0, 1.0),
                   InitialCondition("custom", X0=1.3407807929942597e154), t_end=1.0)
    assert e.value.name == "X0"


def test_huge_t_end_without_samples_stops_on_the_step_budget():
    # with the step cap (default preset) no budget reaches t = 1e300: refused up front
    capped = SolverSettings(preset="default", rtol=1e-6, atol=1e-9, max_steps=1000)
    with pytest.raises(ParameterError, match="cannot be reached"):
        trajectory(Params(10.0, 10.0, 1.0, 5.0), InitialCondition("custom", X0=1.0),
                   t_end=1e300, dt_out=None, preset=capped)
    # without it (max step t_end/10, as ode45) the kernel stops on its budget, exactly
    s = SolverSettings(preset="paper", rtol=1e-3, atol=1e-6, linear_step_cap=False,
                       max_steps=1000)
    tr = trajectory(Params(10.0, 10.0, 1.0, 5.0), InitialCondition("custom", X0=1.0),
                    t_end=1e300, dt_out=None, preset=s)
    assert int(tr.feature("status")) == L.STATUS_MAX_STEPS
    assert tr.feature("steps_accepted") + tr.feature("steps_rejected") == 1000
