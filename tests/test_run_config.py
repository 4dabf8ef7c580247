"""The Python API takes one RunConfig (issue 16, item 1): ``trajectory``/``simulate`` with
``config=`` run exactly what the equivalent keywords run, refuse a keyword given beside it, and
take the initial condition from the config's rule."""

from __future__ import annotations

import numpy as np
import pytest

from pilotwave.config import RunConfig, resolve_settings
from pilotwave.errors import ParameterError
from pilotwave.model import InitialCondition, Params
from pilotwave.simulation import simulate, trajectory

P = Params(sigma=10.0, r=10.0, A=1.0, B=2.0)


def test_config_runs_what_the_keywords_run():
    cfg = RunConfig(model="lowmemory", t_end=300.0, dt_out=0.5, window=0.25,
                    settings=resolve_settings("paper"))
    a = trajectory(P, config=cfg)
    b = trajectory(P, "stationary", model="lowmemory", t_end=300.0, dt_out=0.5, window=0.25,
                   preset="paper")
    assert a.model.name == "lowmemory" and a.t_end == 300.0 and a.t_window == 75.0
    np.testing.assert_array_equal(a.samples, b.samples)
    np.testing.assert_array_equal(a.features, b.features)
    da, db = simulate(P, config=cfg), simulate(P, model="lowmemory", t_end=300.0, dt_out=0.5,
                                                 window=0.25, preset="paper")
    np.testing.assert_array_equal(da.x.values, db.x.values)


def test_the_initial_condition_comes_from_the_config():
    cfg = RunConfig(ic="walker", perturbation=1e-3, t_end=50.0)
    a = trajectory(P, config=cfg)
    b = trajectory(P, InitialCondition("walker", perturbation=1e-3), t_end=50.0)
    np.testing.assert_array_equal(a.samples, b.samples)
    # an InitialCondition object is taken as it is
    c = trajectory(P, InitialCondition("custom", x0=0.3, X0=1.0), config=cfg)
    d = trajectory(P, InitialCondition("custom", x0=0.3, X0=1.0), t_end=50.0)
    np.testing.assert_array_equal(c.samples, d.samples)


@pytest.mark.parametrize("kw", [dict(t_end=100.0), dict(model="lowmemory"), dict(preset="paper"),
                                dict(rtol=1e-8), dict(lyapunov=True), dict(dt_out=None)])
def test_a_keyword_beside_config_is_refused(kw):
    name = next(iter(kw))
    with pytest.raises(ParameterError, match=name):
        trajectory(P, config=RunConfig(t_end=50.0), **kw)


def test_bad_config():
    with pytest.raises(ParameterError, match="config"):
        trajectory(P, config={"t_end": 50.0})
    with pytest.raises(ParameterError, match="ic"):
        trajectory(P, "walker", config=RunConfig(t_end=50.0))


def test_make_spec_takes_a_config():
    from pilotwave.sweep import make_spec

    cfg = RunConfig(model="lowmemory", ic="walker", t_end=300, window=0.25,
                    settings=resolve_settings("paper"), lyapunov=True)
    a = make_spec(["A=0:1:3"], B=2.0, sigma=10.0, r=10.0, config=cfg)
    b = make_spec(["A=0:1:3"], B=2.0, sigma=10.0, r=10.0, model="lowmemory", ic="walker",
                  t_end=300.0, window=0.25, preset="paper", lyapunov=True)
    assert a.to_json() == b.to_json()          # the same canonical spec (300 became 300.0)
    with pytest.raises(ParameterError, match="t_end"):
        make_spec(["A=0:1:3"], B=2.0, sigma=10.0, r=10.0, config=cfg, t_end=100.0)
    with pytest.raises(ParameterError, match="ic"):     # x0/X0 follow the config's rule
        make_spec(["X0=0:1:3"], A=1.0, B=2.0, sigma=10.0, r=10.0, config=cfg)
