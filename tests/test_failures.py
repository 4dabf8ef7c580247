"""Failures are failures (issue 14, item 5): a run that ends on step-size underflow, the step
budget, non-finite values or a start that cannot be integrated is class ``failed`` with its
reason in the flags (``diverged`` only for a state growing without bound); single-point
commands exit 3 naming the reason and the option; a budget that cannot reach t_end is refused
up front; a sweep counts its failures and goes on."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from pilotwave.analysis import Behavior, Flag, RunConfig, classify, evaluate_points
from pilotwave.analysis.classify import UNBOUNDED_STATE, failure_flags
from pilotwave.budget import with_budget
from pilotwave.cli import main
from pilotwave.errors import ParameterError
from pilotwave.model import InitialCondition, Params, get_model
from pilotwave.simulation import trajectory
from pilotwave.solvers import layout as L
from pilotwave.solvers.presets import max_step_for, resolve_settings

PARAMS = ["--sigma", "10", "--r", "10", "--A", "1", "--B", "5"]


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def features(status, steps, final):
    n = len(status)
    f = {k: np.full(n, 0.5) for k in ("max_abs_X", "max_abs_X_early", "max_abs_X_late", "X_min",
                                       "X_max", "mean_velocity", "lyapunov", "x_shift_per_period",
                                       "x_window_start", "x_final")}
    f["mean_velocity"] = np.zeros(n)            # a back-and-forth orbit when it ran to t_end
    f.update(status=np.array(status), n_maxima=np.full(n, 10), maxima_per_period=np.ones(n, int),
             wavelength=np.full(n, 1.0))
    f["failure"] = failure_flags(np.array(status), np.array(steps), np.array(final))
    return f


def test_each_kernel_status_maps_to_failed_with_its_reason():
    big = 10 * UNBOUNDED_STATE
    status = [L.STATUS_OK, L.STATUS_NONFINITE, L.STATUS_UNDERFLOW, L.STATUS_MAX_STEPS,
              L.STATUS_NONFINITE, L.STATUS_UNDERFLOW, L.STATUS_NONFINITE]
    steps = [100, 100, 100, 100, 0, 50, 7]
    final = [[1, 0.1], [1, 2.0], [1, 2.0], [1, 2.0], [1, np.nan], [1e300, 3.0], [1, -big]]
    beh, flags = classify(features(status, steps, final))
    assert beh[0] == Behavior.back_and_forth
    assert list(beh[1:6]) == [Behavior.failed] * 5
    assert flags[1] == Flag.non_finite and flags[2] == Flag.step_underflow
    assert flags[3] == Flag.step_budget and flags[4] == Flag.non_finite | Flag.bad_start
    assert flags[5] == Flag.step_underflow     # a large position is no divergence
    assert beh[6] == Behavior.diverged and flags[6] == Flag.non_finite | Flag.unbounded


def test_a_spent_step_budget_is_failed_not_diverged(capsys):
    """A budget above the up-front estimate t_end / h_max but below the steps the tolerance
    needs: the run stops at t < t_end, class failed, exit 3 naming --max-steps."""
    settings = resolve_settings("default", rtol=1e-10)
    p = Params(10, 10, 1, 5)
    model = get_model("full")
    h_max = max_step_for(model, p, model.initial_state(p, InitialCondition("stationary")), 200.0,
                         settings)
    full = trajectory(p, t_end=200.0, dt_out=None, preset=settings)
    needed = int(full.feature("steps_accepted") + full.feature("steps_rejected"))
    budget = (int(200.0 / h_max) + 1 + needed) // 2
    assert 200.0 / h_max < budget < needed
    out = evaluate_points({k: np.array([v]) for k, v in p.as_dict().items()},
                          RunConfig(t_end=200.0, settings=with_budget(
                              resolve_settings("default", rtol=1e-10), budget)))
    assert out["behavior"][0] == Behavior.failed and out["flags"][0] == Flag.step_budget
    assert out["t_final"][0] < 200.0 and out["status"][0] == L.STATUS_MAX_STEPS
    rc, stdout, err = cli(["classify", *PARAMS, "--t-end", "200", "--rtol", "1e-10",
                           "--max-steps", budget, "--json"], capsys)
    assert rc == 3 and json.loads(stdout)["behavior"] == "failed", (rc, err)
    assert err.count("\n") == 1 and "step budget" in err and "--max-steps" in err, err
    rc, _, err = cli(["simulate", *PARAMS, "--t-end", "200", "--rtol", "1e-10",
                      "--max-steps", budget], capsys)
    assert rc == 3 and err.count("\n") == 1 and "--max-steps" in err, err


@pytest.mark.parametrize("args, words", [
    (["simulate", *PARAMS, "--max-step", "1e-15"], ["t_end", "at least", "steps"]),
    (["classify", *PARAMS, "--t-end", "1e12", "--dt-out", "1e5"], ["--max-steps", "1.84e+13"]),
    (["sweep", "--vary", "A=0:1:2", "--B", "5", "--sigma", "10", "--r", "10", "--t-end", "1e12",
      "--dt-out", "1e5", "--store", "never.zarr"], ["--max-steps"]),
    (["classify", "--sigma", "1e300", "--r", "1e300", "--A", "1", "--B", "5"], ["t_end"]),
])
def test_a_budget_that_cannot_reach_t_end_is_refused_up_front(args, words, capsys, tmp_path,
                                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    rc, out, err = cli(args, capsys)
    assert rc == 2 and err.count("\n") == 1 and out == "", (rc, err)
    assert time.perf_counter() - t0 < 5.0
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "never.zarr").exists()
    with pytest.raises(ParameterError):
        trajectory(Params(10, 10, 1, 5), t_end=1e12, dt_out=None)


def test_a_start_that_cannot_be_integrated_is_failed_exit_3(capsys):
    """sigma = r = 1e300 (the issue's example): no step can be taken; without the linear step
    cap (preset paper) the budget check passes and the kernel reports the start."""
    out = evaluate_points({"sigma": np.array([1e300, 10.0]), "r": np.array([1e300, 10.0]),
                           "A": np.array([1.0, 1.0]), "B": np.array([5.0, 5.0])},
                          RunConfig(t_end=100.0, settings=resolve_settings("paper")))
    assert out["behavior"][0] == Behavior.failed
    assert out["flags"][0] & Flag.bad_start and out["steps_accepted"][0] == 0
    assert out["behavior"][1] != Behavior.failed
    rc, _, err = cli(["classify", "--sigma", "1e300", "--r", "1e300", "--A", "1", "--B", "5",
                      "--t-end", "100", "--preset", "paper"], capsys)
    assert rc == 3 and err.count("\n") == 1 and "start cannot be integrated" in err, err


def test_a_sweep_counts_its_failures_and_goes_on(tmp_path, capsys):
    store = tmp_path / "f.zarr"
    rc, out, err = cli(["sweep", "--vary", "sigma=10,1e300", "--vary", "r=10,1e300", "--A", "1",
                        "--B", "5", "--t-end", "100", "--preset", "paper", "--store", store,
                        "--json"], capsys)
    assert rc == 0, err
    js = json.loads(out)
    assert js["counts"]["failed"] >= 1 and js["counts"]["diverged"] == 0
    assert f"{js['counts']['failed']} of 4 trajectories failed" in err
    from pilotwave.sweep import open_store

    ds = open_store(store)
    failed = ds.behavior.values == Behavior.failed
    assert failed[1, 1] and not failed[0, 0]
    assert np.all(ds.flags.values[failed] & (Flag.bad_start | Flag.non_finite))
