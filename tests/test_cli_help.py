"""What `--help` and the one-line errors tell a new user: flags take no value, the parameters a
command needs are marked required, both spellings of "behaviour" work, an unknown model lists
the model names, and a zero shift per period never prints as "-0"."""

from __future__ import annotations

import re

import pytest

from pilotwave.analysis.periodicity import signed_wavelengths
from pilotwave.cli import main

COMMANDS = ["simulate", "classify", "stability", "sweep", "plot", "reproduce", "animate", "ensemble"]
PARAMS = ["--sigma", "10", "--r", "10", "--A", "1", "--B", "5"]


def run(args, capsys, monkeypatch) -> tuple[int, str, str]:
    monkeypatch.setenv("COLUMNS", "200")    # one table row per option
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def option_rows(help_text: str) -> dict[str, str]:
    """The help table's row of each long option (the row that starts with it)."""
    rows = {}
    for line in help_text.splitlines():
        m = re.match(r"^[│|]\s*\*?\s*(--[A-Za-z0-9-]+)(.*)$", line)
        if m:
            rows[m.group(1)] = m.group(2)
    return rows


@pytest.mark.parametrize("command", COMMANDS)
def test_flags_show_no_value_and_options_do(command, capsys, monkeypatch):
    rc, out, _ = run([command, "--help"], capsys, monkeypatch)
    assert rc == 0
    rows = option_rows(out)
    assert "--help" in rows
    type_column = re.compile(r"^\s*(--[\w-]+\s+)?<[a-z]+>")   # "  <bool>  help..."
    for flag in ("--help", "--json", "--overwrite", "--quick", "--early-exit", "--normalise"):
        if flag in rows:
            assert not type_column.match(rows[flag]), (flag, rows[flag])
    valued = [o for o in ("--t-end", "--out", "--sigma", "--kind", "--over", "--lyapunov")
              if o in rows]
    assert valued and all(type_column.match(rows[o]) for o in valued), rows


@pytest.mark.parametrize("command", ["simulate", "classify", "animate", "stability"])
def test_one_point_commands_mark_the_parameters_required(command, capsys, monkeypatch):
    _, out, _ = run([command, "--help"], capsys, monkeypatch)
    required = {m.group(1) for m in re.finditer(r"^[│|]\s*\*\s*(--[A-Za-z]+)", out, re.M)}
    assert {"--sigma", "--r", "--A", "--B"} <= required, required
    out = ["--out", "w.gif"] if command == "animate" else []
    rc, _, err = run([command, *out, "--sigma", "10", "--r", "10", "--A", "1"], capsys, monkeypatch)
    assert rc == 2 and "--B" in err and err.count("\n") == 1


def test_sweep_does_not_require_what_it_may_vary(capsys, monkeypatch):
    _, out, _ = run(["sweep", "--help"], capsys, monkeypatch)
    assert not re.search(r"^[│|]\s*\*\s*--sigma", out, re.M)


@pytest.mark.parametrize("spelling", ["behaviour", "behavior"])
def test_plot_kind_takes_both_spellings(spelling, tmp_path, capsys, monkeypatch):
    """The kind is checked before the store is opened: an accepted kind gets as far as the
    missing store; a wrong one is refused by name."""
    rc, _, err = run(["plot", tmp_path / "none.zarr", "--out", tmp_path / "a.png", "--kind",
                      spelling], capsys, monkeypatch)
    assert rc == 2 and "does not exist" in err and "kind =" not in err
    rc, _, err = run(["plot", tmp_path / "none.zarr", "--out", tmp_path / "a.png", "--kind",
                      "behaviours"], capsys, monkeypatch)
    assert rc == 2 and "kind =" in err and "behavior" in err


@pytest.mark.parametrize("command", ["simulate", "classify", "sweep"])
def test_unknown_model_lists_the_names_first(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = [command, *PARAMS, "--model", "lorenz"]
    if command == "sweep":
        args = ["sweep", "--vary", "A=0:1:2", "--B", "5", "--sigma", "10", "--r", "10",
                "--store", "s.zarr", "--model", "lorenz"]
    rc, _, err = run(args, capsys, monkeypatch)
    assert rc == 2 and err.count("\n") == 1
    assert "full, lowmemory, multimode" in err and "[...]" not in err, err


@pytest.mark.parametrize("n, text", [(-0.0, "0"), (-1e-9, "0"), (0.4, "0"), (3.0, "+3"),
                                     (-2.0, "-2"), (-0.6, "-1"), (float("nan"), "n/a")])
def test_shift_per_period_never_prints_minus_zero(n, text):
    assert signed_wavelengths(n) == text


def test_json_shift_per_period_is_never_minus_zero(capsys, monkeypatch):
    """Fig. 3(d)'s back-and-forth orbit returns with x shifted by a tiny negative multiple of
    the wavelength: rounded, that is -0.0, which `--json` printed as such."""
    import json

    rc, out, _ = run(["classify", "--A", "1", "--B", "5", "--sigma", "8", "--r", "15", "--json"],
                     capsys, monkeypatch)
    res = json.loads(out)
    assert rc == 0 and res["behavior"] == "back_and_forth"
    assert res["x_shift_per_period"] < 0 and '"wavelengths_per_period": 0.0' in out


def test_times_are_kept_in_one_place(capsys, monkeypatch):
    """`reproduce --help` refers to the README's Times table instead of quoting a time, and
    the README states its times only in that table."""
    from pathlib import Path

    _, out, _ = run(["reproduce", "--help"], capsys, monkeypatch)
    assert "Times" in out and not re.search(r"\d+\s*(min|minutes|s)\b", out)
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    table = readme[readme.index("### Times"):]
    table = table[:table.index("\n\n", table.index("|"))]
    outside = readme.replace(table, "")
    assert not re.search(r"\d+\s*(min|minutes|h)\b", outside), "a time outside the Times table"
    assert table.count("| first line") == table.count("| second line") == 1
