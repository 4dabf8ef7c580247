"""No silent minutes: a line per store on stderr whether or not it is a terminal, a bar labelled
with the store that says when kernels compile, chunks small enough for the bar to move, a bar
for `animate`, and the report written by default."""

from __future__ import annotations

import importlib
import io
import itertools
from types import SimpleNamespace

import numba
import pytest

from pilotwave.paper import FIGURES
from pilotwave.sweep import progress

rp = importlib.import_module("pilotwave.paper.reproduce")
_fresh = itertools.count()


def fresh_function():
    """A numba function never compiled before (a new closure constant per call)."""
    k = float(next(_fresh))

    @numba.njit
    def f(x):
        return x * 2.0 + k

    return f


def test_on_compile_reports_a_real_compilation_once():
    events = []
    f = fresh_function()
    with progress.on_compile(lambda: events.append("start"), lambda s: events.append(s)):
        f(1.0)
        f(2.0)          # compiled already: no event
    assert events[0] == "start" and len(events) == 2 and events[1] > 0.0
    with progress.on_compile(lambda: events.append("again"), lambda s: None):
        f(3.0)
    assert "again" not in events


def test_bar_is_labelled_with_the_store_and_says_when_kernels_compile(monkeypatch):
    from rich.console import Console

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    with progress.labelled("fig5b"):
        bar = progress.make_progress(True, 1024, 0)
    assert isinstance(bar, progress.BarProgress) and bar._description == "fig5b"
    assert progress.make_progress(True, 4, 0)._description == "sweep"   # outside: the default
    bar = progress.BarProgress(1024, 0, "fig5b", console=Console(file=io.StringIO(),
                                                                   force_terminal=True))
    labels = []
    monkeypatch.setattr(bar, "_relabel", labels.append)
    with bar:
        assert progress.bar_is_live()
        fresh_function()(1.0)
        bar.advance(1)
    assert labels == [f"fig5b: {progress.COMPILING}", "fig5b"]
    assert not progress.bar_is_live()


@pytest.mark.parametrize("n, chunk", [(1024, 128), (768, 128), (120, 128), (4096, 512),
                                      (40000, 1024)])
def test_chunks_let_the_bar_move(n, chunk):
    assert rp.chunk_size_for(n) == chunk


def fake_report(spec, store, scheduler, progress, chunk_size, calls):
    calls.append(chunk_size)
    store.mkdir(parents=True, exist_ok=True)
    return SimpleNamespace(computed=0 if len(calls) > 1 else spec.size, dataset="ds")


def test_a_line_per_store_as_it_starts_and_ends_off_a_terminal(tmp_path, capsys, monkeypatch):
    import pilotwave.paper.runner as runner

    calls: list = []
    monkeypatch.setattr(runner, "run_sweep_report",
                        lambda spec, store, scheduler, progress, chunk_size:
                        fake_report(spec, store, scheduler, progress, chunk_size, calls))
    panel = FIGURES["fig5"].panels[1]
    opts = rp.Options(out=tmp_path, quick=True)
    assert rp.run_map(panel, opts) == "ds"
    err = capsys.readouterr().err.splitlines()
    assert err[0].endswith("fig5b: start, 1024 trajectories (fig5b-quick.zarr)")
    assert "fig5b: done, 1024 trajectories, 1024 computed in" in err[1]
    assert calls == [128]
    opts2 = rp.Options(out=tmp_path, quick=True)      # a second run reuses the store
    rp.run_map(panel, opts2)
    err = capsys.readouterr().err
    assert "reused from an earlier run" in err and calls[1] is None   # the store's own chunks
    rp.run_map(panel, opts2)                           # the same store again in one run: quiet
    assert capsys.readouterr().err == ""
    quiet = rp.Options(out=tmp_path, quick=True, progress=False)
    rp.run_map(panel, quiet)
    assert capsys.readouterr().err == ""


def test_reproduce_writes_the_report_by_default_and_says_where(tmp_path, capsys, monkeypatch):
    from pilotwave.plot.style import new_figure

    monkeypatch.setitem(rp.BUILDERS, "fig2", lambda spec, opts: new_figure(2.0, 2.0))
    monkeypatch.setattr("pilotwave.paper.report.write_report",
                        lambda opts, path, names: (path.write_text("# r\n"), path)[1])
    summary = rp.reproduce(tmp_path, only=["fig2"])
    assert summary["report"] == str(tmp_path / "report.md")
    assert (tmp_path / "report.md").read_text() == "# r\n"
    assert f"report written to {tmp_path / 'report.md'}" in capsys.readouterr().err
    assert "report" not in rp.reproduce(tmp_path / "b", only=["fig2"], report=False)


def test_animate_has_a_bar_of_frames(tmp_path, monkeypatch):
    import numpy as np
    import xarray as xr

    from pilotwave.plot import animate as anim

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    advanced = []
    made = []
    real = progress.make_progress

    def spy(enabled, total, completed, description=None, unit="traj"):
        made.append((total, description, unit))
        bar = real(enabled, total, completed, description, unit)
        bar.advance = advanced.append
        return bar

    monkeypatch.setattr(anim, "make_progress", spy)
    t = np.linspace(0, 10, 201)
    ds = xr.Dataset({"x": ("time", 0.3 * t), "X": ("time", np.full_like(t, 0.3)),
                     "Y": ("time", np.full_like(t, 0.3)), "Z": ("time", np.full_like(t, 0.09))},
                    coords={"time": t})
    ds.attrs.update(A=1.0, B=0.5, sigma=10.0, r=10.0)
    anim.animate(ds, tmp_path / "w.gif", frames=4, progress=True)
    assert made == [(4, "animate w.gif", "frames")] and sum(advanced) == 4


def test_reproduce_says_when_kernels_compile_off_a_terminal(tmp_path, capsys, monkeypatch):
    from pilotwave.plot.style import new_figure

    def builder(spec, opts):
        fresh_function()(1.0)
        fresh_function()(1.0)
        return new_figure(2.0, 2.0)

    monkeypatch.setitem(rp.BUILDERS, "fig2", builder)
    rp.reproduce(tmp_path, only=["fig2"], report=False)
    err = capsys.readouterr().err.splitlines()
    first = [e for e in err if progress.COMPILING in e]
    assert len(first) == 1 and first[0].startswith("pilotwave reproduce: fig2: ")
    assert any("compiling another kernel (once)" in e for e in err)
    assert sum("kernels compiled in" in e for e in err) == 2
