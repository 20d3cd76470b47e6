"""Issue 29, the command line's text as a class: tables name quantities for people (no code
names), in one style, within 100 columns; a progress line ends before any output line when
stderr and stdout are merged; ``simulate --out`` says what it wrote; units typed after a
space and degree values typed bare get a hint. In process (click's CliRunner)."""

from __future__ import annotations

import re

import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli

#: A code name: a word with an underscore (``oscillating_fraction``, ``tension_min``), or
#: one of the bare keys that read as code (``nfev``, ``c``).
CODE_NAME = re.compile(r"\b[a-z]+_[a-z_]+\b|^(nfev|c|ratio|margin|theta|omega0)$")
BOX = re.compile(r"[│┌┐└┘├┤┬┴┼]")


def run(*args: str):
    return CliRunner().invoke(cli, [str(a) for a in args])


def quantity_names(stdout: str) -> list[str]:
    """The first cell of each row of the two-column tables (two spaces part the cells)."""
    names = []
    for line in stdout.splitlines():
        cells = re.split(r"\s{2,}", line.strip())
        if len(cells) == 2 and not line.startswith("─") and cells[0] != "quantity":
            names.append(cells[0])
    return names


@pytest.mark.parametrize("args", [
    ("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--hold", "5"),
    ("equilibria", "--c", "0.3"),
    ("map", "--ratio", "10", "--c-points", "6", "--theta0-points", "6", "--quiet"),
])
def test_tables_name_quantities_for_people_in_one_style(args, tmp_path):
    extra = ("--out", str(tmp_path / "m.nc")) if args[0] == "map" else ()
    r = run(*args, *extra)
    assert r.exit_code == 0, r.output
    names = quantity_names(r.stdout)
    assert len(names) >= 6, r.stdout
    assert not [n for n in names if CODE_NAME.search(n)], names
    assert not BOX.search(r.stdout)  # one style: a heading rule, no box
    # the table itself within 100 columns (a title naming a long output path aside)
    assert max(len(line) for line in r.stdout.splitlines() if str(tmp_path) not in line) <= 100


def test_simulate_table_shows_the_energy_margin_and_evaluations_by_name():
    r = run("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2")
    names = quantity_names(r.stdout)
    assert "energy margin E − 3/2 (< 0 librates)" in names
    assert "right-hand-side evaluations" in names and "reel rate c~ = c/Ω" in names


def test_a_progress_line_ends_before_the_output(monkeypatch):
    """stderr and stdout merged (CliRunner's ``output``): the bar's last line ends with a
    newline, so the table's title starts a line of its own."""
    from tetherdyn.cli import render

    monkeypatch.setattr(render.Progress, "DELAY", 0.0)
    r = run("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--hold", "50")
    assert r.exit_code == 0
    assert "━" in r.stderr  # the bar was drawn
    assert r.stderr.endswith("\n")
    lines = r.output.splitlines()
    assert any(line.startswith("reel-in simulation:") for line in lines), r.output
    assert not [line for line in lines if "━" in line and "quantity" in line]


def test_line_ends_adds_the_missing_newline(capsys):
    from tetherdyn.cli.render import _LineEnds

    s = _LineEnds()
    s.write("\rbar 3/10")
    s.end_line()
    s.write("done\n")
    s.end_line()
    assert capsys.readouterr().err == "\rbar 3/10\ndone\n"


def test_simulate_out_says_what_it_wrote(tmp_path):
    out = tmp_path / "run.csv"
    r = run("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--out", out)
    assert r.exit_code == 0 and out.exists()
    (line,) = [ln for ln in r.stdout.splitlines() if ln.startswith("wrote ")]
    n = sum(1 for ln in out.read_text().splitlines() if ln and not ln.startswith("#")) - 1
    assert f"wrote {out}: the time series, {n} samples (CSV" in line


def test_a_unit_after_a_space_gets_a_hint():
    r = run("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "3", "deg")
    assert r.exit_code == 2
    assert "unexpected extra argument (deg)" in r.stderr
    assert "write a value and its unit without a space: --theta0 3deg" in r.stderr


@pytest.mark.parametrize("args", [
    ("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "12"),
    ("design", "--preset", "tss-1r", "--amplitude-limit", "10"),
])
def test_a_bare_angle_beyond_a_full_turn_is_refused_with_a_hint(args):
    r = run(*args)
    assert r.exit_code == 2 and r.stdout == ""
    (line,) = r.stderr.splitlines()
    assert line.startswith("error:") and f"did you mean {args[-1]}deg?" in line


def test_a_bare_limit_beyond_a_quarter_turn_is_warned_about():
    from tetherdyn.cli.design import check_angle_flags

    with pytest.raises(ValueError, match="did you mean 30deg"):
        check_angle_flags({"angle_error": "30"})
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--angle-error", "2",
                                 "--json"])
    assert "warning: --angle-error 2 is read as 2 rad (114.6 deg)" in r.stderr
    check_angle_flags({"amplitude_limit": "25deg", "angle_error": "0.02"})  # silent


def test_tss1r_preset_labels_the_length_planned_and_the_length_flown():
    r = run("design", "--preset", "list")
    (row,) = [ln for ln in r.stdout.split("tss-1r:")[1].split("\n\n")[0].splitlines()
              if ln.startswith("initial length")]
    assert "20.7 km" in row and row.endswith("flight (source): planned; ~19.7 km flown")
    r = run("design", "--preset", "tss-1r", "--hold", "0")
    (row,) = [ln for ln in r.stdout.splitlines() if ln.startswith("initial length")]
    assert row.endswith("preset tss-1r (planned; ~19.7 km flown)")
