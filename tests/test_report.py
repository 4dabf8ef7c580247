"""The reproduction report gives verdicts computed from the run: the same claim agrees or
differs as the maps change, a summary table heads it, figures not run are left out, and the
low-memory model's irregular cells are counted as integrator artefacts."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import xarray as xr

from pilotwave.analysis.classify import Behavior, cf_attrs
from pilotwave.paper import MapPanel
from pilotwave.stability import critical_r

rp = importlib.import_module("pilotwave.paper.reproduce")
report = importlib.import_module("pilotwave.paper.report")
verdicts = importlib.import_module("pilotwave.paper.verdicts")


def map_from(panel: MapPanel, rule) -> xr.Dataset:
    """A sweep over the panel's axes (40 points each) whose classes are ``rule(coords, panel)``."""
    coords = {a.name: np.linspace(a.start, a.stop, 40 if len(panel.axes) == 2 else 80)
              for a in panel.axes}
    dims = tuple(coords)
    mesh = dict(zip(dims, np.meshgrid(*coords.values(), indexing="ij")))
    shape = tuple(len(c) for c in coords.values())
    behavior = np.broadcast_to(np.asarray(rule(mesh, panel), dtype=np.int8), shape).copy()
    ds = xr.Dataset(coords=coords)
    ds["behavior"] = (dims, behavior, cf_attrs())
    v = np.where(behavior == Behavior.runaway, 2.7, 0.0)
    for name in ("mean_velocity", "sample_mean_velocity_run"):
        ds[name] = (dims, v)
    ds.attrs.update(model=panel.model, initial_condition=panel.ic, swept=" ".join(dims),
                    **panel.fixed)
    return ds


def trough_rule(mesh, panel):
    """Stationary where r < r_c (eq. 5), back-and-forth above: what the paper says of 3(b, c)."""
    f = {**panel.fixed, **mesh}
    stable = critical_r(f["sigma"], f["A"], f["B"]) > f["r"]
    return np.where(stable, Behavior.stationary, Behavior.back_and_forth)


def all_stationary(mesh, panel):
    return np.full(next(iter(mesh.values())).shape, Behavior.stationary)


def write(tmp_path, monkeypatch, names, rule):
    calls = []

    def fake_map(panel, opts):
        calls.append(panel.store_name)
        return map_from(panel, rule)

    monkeypatch.setattr(rp, "run_map", fake_map)       # the figures drawn
    monkeypatch.setattr(verdicts, "run_map", fake_map)  # the stores the report reads
    monkeypatch.setattr(report, "classify_point", lambda p, ic, cfg: {
        "behavior": "irregular", "lyapunov": 0.3, "maxima_per_period": 0, "period": np.nan,
        "wavelengths_per_period": np.nan})
    opts = rp.Options(out=tmp_path, quick=True, progress=False)
    text = report.write_report(opts, tmp_path / "report.md", names).read_text()
    return text, calls


def verdict(text: str, where: str, claim_start: str) -> str:
    """The verdict of the summary row of ``where`` whose claim starts with ``claim_start``."""
    summary = text[text.index("## Summary"):text.index("\n## ", text.index("## Summary") + 5)]
    for row in summary.splitlines():
        cells = [c.strip() for c in row.strip("|").split("|")]
        if len(cells) == 4 and cells[0] == where and cells[1].startswith(claim_start):
            return cells[2].strip("*")
    raise AssertionError(f"no summary row {where}: {claim_start}")


def test_verdicts_follow_the_maps(tmp_path, monkeypatch):
    good, _ = write(tmp_path / "a", monkeypatch, ["fig3"], trough_rule)
    bad, _ = write(tmp_path / "b", monkeypatch, ["fig3"], all_stationary)
    assert verdict(good, "Fig. 3(b)", "stationary below") == "agrees"
    assert verdict(good, "Fig. 3(b)", "unsteady above") == "agrees"
    assert verdict(good, "Fig. 3(b)", "only back-and-forth") == "agrees"
    assert verdict(good, "Fig. 3(a)", "a large region above r_c of runaway") == "differs"
    assert verdict(bad, "Fig. 3(b)", "unsteady above") == "differs"
    assert verdict(bad, "Fig. 3(b)", "stationary below") == "agrees"
    assert verdict(good, "Fig. 3(d)", "(1, 5, 8, 15) is back_and_forth") == "differs"
    assert verdict(good, "Fig. 3(f)", "(1, 5, 4.5, 19.5) is irregular") == "agrees"


def test_summary_first_and_only_the_figures_run(tmp_path, monkeypatch):
    text, calls = write(tmp_path, monkeypatch, ["fig8"], trough_rule)
    assert text.index("## Summary") < text.index("## Low-memory")
    assert "## (A, B) maps" not in text and "Named trajectories" not in text
    assert set(calls) == {"fig8"}              # no other store computed for the report
    assert "Quoted from docs/architecture.md (measured 2026-12-15" in text


def test_low_memory_irregular_cells_are_integrator_artefacts(tmp_path, monkeypatch):
    def rule(mesh, panel):
        beh = np.where(mesh["B"] < 5.0, Behavior.back_and_forth, Behavior.runaway)
        beh[0, 0] = beh[3, 4] = Behavior.irregular
        return beh

    text, _ = write(tmp_path, monkeypatch, ["fig8"], rule)
    assert "2 of 1600 cells were classified irregular" in text
    assert "integrator artefacts" in text
    section = text[text.index("## Low-memory"):]
    fractions = section[section.index("regular class:"):section.index("\n", section.index("regular class:"))]
    assert "irregular" not in fractions
    assert verdict(text, "Fig. 8", "only back-and-forth and runaway") == "agrees"


def test_fig7_gives_both_means_and_says_which_is_robust(tmp_path, monkeypatch):
    def rule(mesh, panel):
        return np.full(next(iter(mesh.values())).shape, Behavior.runaway)

    text, _ = write(tmp_path, monkeypatch, ["fig7"], rule)
    section = text[text.index("## Bragg"):]
    assert "whole run" in section and "window" in section and "robust" in section
    assert verdict(text, "Fig. 7(c, d)", "a smaller second dip") in ("agrees", "differs")


@pytest.mark.parametrize("fig", ["fig5", "fig6"])
def test_every_section_has_its_claims_in_the_summary(fig, tmp_path, monkeypatch):
    text, _ = write(tmp_path, monkeypatch, ["fig5", "fig6"], trough_rule)
    body_rows = [r for r in text[text.index("## Summary"):].splitlines()
                 if r.startswith(f"| Fig. {fig[3]}(") or r.startswith(f"| Figs. 5")]
    assert body_rows
    assert "checkerboard" in text


def test_summary_rows_have_four_cells(tmp_path, monkeypatch):
    """No '|' inside a cell (|X0| would split a Markdown table row)."""
    text, _ = write(tmp_path, monkeypatch, None, trough_rule)
    for row in text.splitlines():
        if row.startswith("| Fig"):
            assert len(row.strip("|").split("|")) in (4, 7, 8), row
