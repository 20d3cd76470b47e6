"""Issue 30's edge inputs: user text drawn by matplotlib (a mission name with ``$``), huge
integers, TOML files (a BOM, their size), integers in messages, the chunk size's bounds."""

from __future__ import annotations

import dataclasses
import math
import shutil
import subprocess

import pytest
from conftest import assert_one_error_line, invoke_cli

from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission

MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                  length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10),
                  name="plain")


@pytest.fixture(scope="module")
def planned():
    return design(MISSION)


# each name is a whole report PDF (~3-7 s): with the slow checks (the default suite keeps
# the report's PDF in test_pdf.py and test_report.py)
@pytest.mark.parametrize("name", [pytest.param("a $x$ b $y$", marks=pytest.mark.slow),
                                  pytest.param("cost $x^$", marks=pytest.mark.slow),
                                  pytest.param(r"back\slash $\alpha$", marks=pytest.mark.slow)])
def test_a_mission_name_is_drawn_literally_in_the_report_pdf(name, planned, tmp_path,
                                                             monkeypatch):
    """Issue 30.9: two ``$`` were typeset as mathtext, and ``cost $x^$`` failed with a
    ParseFatalException. Every Text holding the name is literal, and the PDF shows it."""
    from matplotlib.text import Text

    from tetherdyn.plots import document
    from tetherdyn.reports.design_report import write_report

    drawn: list[Text] = []
    real = document.write_pdf

    def recording(path, pages, **kw):
        real(path, pages, **kw)  # every page, text and figures, is drawn before
        for fig in pages:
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


# --------------------------------------------------------------------------- grid, chunks

def test_c_points_at_the_cap_is_accepted_by_the_default_c_axis():
    """Crash list: ``--c-points 1000000`` was refused with "must be at most 1,000,000, got
    1e+06" (the default axis adds c~ = 0 and drops it): the cap is on the points asked."""
    from tetherdyn.core import limits
    from tetherdyn.maps.inputs import build_grid

    n = limits.MAX_AXIS_POINTS
    _, c = build_grid(10.0, None, n, (0.0, 1.0), 1)
    assert c.size == n and c[0] > 0.0
    with pytest.raises(ValueError, match=f"at most {n:,}, got {n + 1:,}$"):
        build_grid(10.0, None, n + 1, (0.0, 1.0), 1)


def test_c_points_at_the_cap_on_the_command_line_is_not_refused_as_too_many(tmp_path):
    """Past the axis check, what stops a 10^6 x 1000 map is the work cap, in its words."""
    out = tmp_path / "m.zarr"
    result = invoke_cli("map", "--c-points", "1000000", "--theta0-points", "1000", "--out", out,
                        "--quiet")
    assert_one_error_line(result, "--max-steps")
    assert "at most 1,000,000" not in result.stderr and not out.exists()


@pytest.mark.parametrize(("grid", "chunks", "words"), [
    ((1000, 1000), (1, 10), "cut the 1000 x 1000 map into 100,000 chunks"),
    ((40, 40), (1, 1), "into 1,600 chunks; more than 1,024 chunks need at least 2,048 cells"),
])
def test_chunks_too_small_for_their_number_are_refused(grid, chunks, words):
    """Crash list: 100,000 chunks of 10 cells took 2 GB and 18 minutes of bookkeeping."""
    import numpy as np

    from tetherdyn.maps.inputs import make_sweep

    th, c = np.linspace(-1.0, 1.0, grid[1]), np.linspace(0.3, 0.6, grid[0])
    with pytest.raises(ValueError, match=words):
        make_sweep(th, c, 10.0, chunks=chunks)


def test_small_chunks_stay_allowed_where_they_are_few_or_the_default():
    import numpy as np

    from tetherdyn.maps.inputs import MAX_SMALL_CHUNKS, MIN_CHUNK_CELLS, make_sweep

    th, c = np.linspace(-1.0, 1.0, 32), np.linspace(0.3, 0.6, 32)
    assert make_sweep(th, c, 10.0, chunks=(1, 1)).n_chunks == MAX_SMALL_CHUNKS  # 1,024
    # a map smaller than MIN_CHUNK_CELLS may be cut finely, up to MAX_SMALL_CHUNKS chunks
    assert make_sweep(th[:8], c[:8], [2.0, 5.0, 10.0], chunks=(1, 1)).n_chunks == 192
    # the default chunks of any grid shape hold MIN_CHUNK_CELLS cells once they are many
    for n_c, n_th in ((1, 10**6), (16, 10**5), (1000, 1000), (10**5, 3)):
        sw = make_sweep(np.linspace(-1.0, 1.0, n_th), np.linspace(0.3, 0.6, n_c), 10.0,
                        max_steps=None)
        rows, cols = sw.base.chunks
        assert sw.n_chunks <= MAX_SMALL_CHUNKS or rows * cols >= MIN_CHUNK_CELLS


def test_a_sweep_of_many_maps_counts_every_map_s_chunks(tmp_path):
    out = tmp_path / "s.zarr"
    result = invoke_cli("sweep", "--ratio", "2:10:200", "--c-range", "0.3", "0.6",
                        "--c-points", "8", "--theta0-points", "8", "--chunks", "1", "1",
                        "--quiet", "--out", out)
    assert_one_error_line(result, "200 maps of 8 x 8 into 12,800 chunks")
    assert "use larger --chunks" in result.stderr and not out.exists()
    # the whole map a chunk: 200 chunks, any size
    ok = invoke_cli("sweep", "--ratio", "2:10:200", "--c-range", "0.3", "0.6", "--c-points",
                    "8", "--theta0-points", "8", "--chunks", "8", "8", "--quiet", "--out",
                    tmp_path / "ok.nc")
    assert ok.exit_code == 0, ok.stderr


def test_map_chunks_too_small_are_one_error_line(tmp_path):
    out = tmp_path / "m.zarr"
    result = invoke_cli("map", "--c-points", "1000", "--theta0-points", "1000", "--chunks",
                        "1", "10", "--quiet", "--out", out)
    assert_one_error_line(result, "into 100,000 chunks")
    assert "--chunks" in result.stderr and not out.exists()


def test_a_huge_integer_step_cap_is_one_value_error():
    """limits.check_cap: 10**400 is no float; one ValueError naming the cap, no OverflowError
    (the CLI's click type refuses it before)."""
    import tetherdyn as td

    with pytest.raises(ValueError, match="max_steps must be a number >= 1 of at most"):
        td.simulate(0.3, 10.0, 0.2, max_steps=10**400)
