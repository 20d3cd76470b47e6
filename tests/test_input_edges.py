"""Issue 30's edge inputs: user text drawn by matplotlib (a mission name with ``$``), huge
integers, TOML files (a BOM, their size), integers in messages, the chunk size's bounds."""

from __future__ import annotations

import dataclasses
import math
import shutil
import subprocess

import pytest
from conftest import assert_one_error_line, invoke_cli

from tetherdyn.mission.design import Mission, design

MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                  length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10),
                  name="plain")


@pytest.fixture(scope="module")
def planned():
    return design(MISSION)


@pytest.mark.parametrize("name", ["a $x$ b $y$", "cost $x^$", r"back\slash $\alpha$"])
def test_a_mission_name_is_drawn_literally_in_the_report_pdf(name, planned, tmp_path,
                                                             monkeypatch):
    """Issue 30.9: two ``$`` were typeset as mathtext, and ``cost $x^$`` failed with a
    ParseFatalException. Every Text holding the name is literal, and the PDF shows it."""
    from matplotlib.text import Text

    from tetherdyn.plots import document
    from tetherdyn.reports.design_report import write_report

    drawn: list[Text] = []
    real = document.write_pdf

    def recording(path, pages, figures, **kw):
        real(path, pages, figures, **kw)  # captions are added here, then saved
        for fig in [*pages, *(f for f, _ in figures)]:
            drawn.extend(fig.findobj(Text))

    monkeypatch.setattr(document, "write_pdf", recording)
    d = dataclasses.replace(planned, mission=dataclasses.replace(MISSION, name=name))
    out = tmp_path / "rep"
    write_report(d, out, dpi=40, map_grid=12)
    with_name = [t for t in drawn if name in t.get_text()]
    # the title, the footer of every page and the history figure's title at least
    assert len(with_name) >= 3
    assert all(not t.get_parse_math() for t in with_name)
    assert any(t.get_text().startswith(name) for t in with_name)  # the figure's title
    if shutil.which("pdftotext"):  # poppler-utils: the text as a reader copies it
        text = subprocess.run(["pdftotext", str(out / "report.pdf"), "-"], check=True,
                              capture_output=True, text=True).stdout
        assert name in text
    assert name in (out / "index.html").read_text(encoding="utf-8").replace("&#36;", "$")


# --------------------------------------------------------------------------- huge integers

BIG = 10**400


@pytest.mark.parametrize("args", [
    (BIG, 10, 0.1), (0.3, BIG, 0.1), (0.3, 10, BIG), (0.3, 10, 0.1, BIG),
])
def test_a_400_digit_integer_is_one_value_error_in_the_api(args):
    """Crash list: ``simulate(0.3, 10, 10**400)`` gave OverflowError (float() of it)."""
    import tetherdyn as td

    with pytest.raises(ValueError, match="must be a finite number, got an integer of 401 "
                                         "digits"):
        td.simulate(*args)


@pytest.mark.parametrize("axis", ["theta0", "c"])
def test_a_400_digit_integer_in_a_map_axis_is_one_value_error(axis):
    import tetherdyn as td

    grid = {"theta0": [0.1], "c": [0.3], axis: [0.1, BIG]}
    with pytest.raises(ValueError, match=f"{axis} must contain only finite numbers"):
        td.retrieval_map(grid["theta0"], grid["c"], 10.0)


@pytest.mark.parametrize(("command", "flag", "value", "words"), [
    ("map", "--c-points", str(BIG), "at most 1,000,000, got an integer of 401 digits"),
    ("map", "--theta0-points", str(BIG), "at most 1,000,000, got an integer of 401 digits"),
    ("sweep", "--c-points", str(BIG), "at most 1,000,000, got an integer of 401 digits"),
    ("map", "--theta0-points", "1000001", "at most 1,000,000, got 1,000,001"),
    ("map", "--c-points", "-" + str(BIG), "an integer >= 1, got a negative integer of 401 "
                                          "digits"),
])
def test_huge_and_capped_integers_are_one_error_line_written_as_integers(
        tmp_path, command, flag, value, words):
    out = tmp_path / ("m.nc" if command == "map" else "s.zarr")
    result = invoke_cli(command, "--c-range", "0.3", "0.5", flag, value, "--quiet",
                        "--out", out)
    assert_one_error_line(result, words)
    assert flag in result.stderr and not out.exists()
