"""A fuzz test over the command line (issue 14): whatever the options, every outcome is a
result (exit 0), a one-line bad-input error (exit 2) or a one-line named failure (exit 3),
never a traceback. Derandomised like every hypothesis test here (tests/conftest.py); the
values are bounded so that no example integrates for long."""

from __future__ import annotations

import contextlib
import io

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pilotwave.cli import main

NUMBERS = ["10", "5", "1", "0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "abc", "", "1e5"]
OPTIONS = {
    "--sigma": NUMBERS, "--r": NUMBERS, "--A": NUMBERS, "--B": NUMBERS,
    "--t-end": ["20", "5", "0", "-5", "1e12", "nan", "x"],
    "--dt-out": ["0.1", "0", "-1", "1e5", "1e-9"],
    "--max-step": ["1e-15", "0.05", "0", "-1"],
    "--max-steps": ["1", "100", "0", "-3", "x", "100000000000000"],
    "--ic": ["stationary", "walker", "custom", "bogus"],
    "--X0": ["1", "1e200", "nan"], "--x0": ["0", "1e308"],
    "--rtol": ["1e-3", "0", "1", "1e-20"], "--window": ["0.5", "1", "-1", "0.99999"],
    "--perturbation": ["0", "1e300", "nan"],
}
FLAGS = ["--json", "--no-lyapunov"]
VARY = ["A=0:1:2", "A=0:1:0", "Q=1:2:3", "A=1,1", "A=nan:1:2", "B=0.5:1:2", "sigma=5,10",
        "A=0:1:100000", "r=1:2", "A="]


def run(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    code = 0
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(args)
        except SystemExit as exc:
            code = 0 if exc.code is None else exc.code
    return code, err.getvalue()


def check(code: int, err: str, args: list[str]) -> None:
    assert code in (0, 2, 3), (code, args, err)
    assert "Traceback" not in err, (args, err)
    if code:
        lines = [ln for ln in err.splitlines() if not ln.startswith("pilotwave: warning:")]
        assert len(lines) == 1 and lines[0].startswith("pilotwave: error:"), (args, err)


options = st.lists(st.sampled_from(sorted(OPTIONS)), max_size=6, unique=True).flatmap(
    lambda names: st.tuples(*[st.tuples(st.just(n), st.sampled_from(OPTIONS[n])) for n in names]))


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                  HealthCheck.too_slow])
@given(command=st.sampled_from(["simulate", "classify"]), opts=options,
       flags=st.lists(st.sampled_from(FLAGS), max_size=2, unique=True))
def test_single_point_commands(command, opts, flags):
    args = [command, "--sigma", "10", "--r", "10", "--A", "1", "--B", "5", "--t-end", "20"]
    for name, value in opts:
        args += [name, value]
    if command == "simulate":
        args = [a for a in args if a != "--no-lyapunov"]
    args += [f for f in flags if command == "classify" or f == "--json"]
    check(*run(args), args)


@settings(max_examples=30, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                  HealthCheck.too_slow])
@given(vary=st.lists(st.sampled_from(VARY), min_size=0, max_size=2), opts=options,
       store=st.sampled_from(["new", "file", "plain_dir", "again"]))
def test_sweeps_and_readers(tmp_path_factory, vary, opts, store):
    d = tmp_path_factory.mktemp("fuzz")
    path = d / "s.zarr"
    if store == "file":
        path = d / "s.txt"
        path.write_text("x")
    elif store == "plain_dir":
        path.mkdir()
        (path / "keep.txt").write_text("mine")
    args = ["sweep", "--store", str(path), "--sigma", "10", "--r", "10", "--A", "1", "--B", "5",
            "--t-end", "20", "--chunk-size", "2"]
    for v in vary:
        args += ["--vary", v]
    for name, value in opts:
        if name not in ("--x0", "--X0", "--ic"):
            args += [name, value]
    check(*run(args), args)
    if store == "again":
        check(*run(args), args)
    for reader in (["plot", str(path), "--out", str(d / "m.png")], ["verify", str(path)],
                   ["ensemble", str(path), "--over", "A", "--json"]):
        check(*run(reader), reader)
    if store == "plain_dir":
        assert (path / "keep.txt").read_text() == "mine"
