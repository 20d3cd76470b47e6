"""Issue 29, the PDFs as a class: every page of ``report.pdf`` is A4 (figure pages too, by
``pdfinfo``), no PDF tetherdyn writes embeds a Type 3 font (``pdffonts``), every table fits
its page, verdicts are coloured, and an unnamed mission is not titled "mission".

``pdfinfo`` and ``pdffonts`` are poppler-utils (``.ci/run`` installs them)."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission

POPPLER = pytest.mark.skipif(shutil.which("pdffonts") is None or shutil.which("pdfinfo") is None,
                             reason="poppler-utils (pdfinfo, pdffonts) not installed")
#: A4 portrait in PostScript points, as pdfinfo prints it (to 1 pt).
A4 = (595.0, 842.0)
MISSION = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg", length_initial="20 km",
                  length_final="2 km", duration="3 h", amplitude_limit="10 deg", hold=0)


def page_sizes(path) -> list[tuple[float, float]]:
    out = subprocess.run(["pdfinfo", "-f", "1", "-l", "9999", str(path)], check=True,
                         capture_output=True, text=True).stdout
    return [(float(w), float(h)) for w, h in
            re.findall(r"Page\s+\d+ size:\s+([\d.]+) x ([\d.]+) pts", out)]


def font_types(path) -> list[str]:
    out = subprocess.run(["pdffonts", str(path)], check=True, capture_output=True,
                         text=True).stdout.splitlines()[2:]
    # name, then the type (one or two words) before the encoding
    return [" ".join(ln.split()[1:3]) for ln in out if ln.strip()]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from tetherdyn.reports.design_report import write_report

    out = tmp_path_factory.mktemp("rep") / "report"
    write_report(design(MISSION), out, dpi=40, map_grid=12)
    return out


@POPPLER
def test_text_and_figure_pages_are_a4_in_the_pdf(tmp_path):
    """The document's two kinds of page, a table and a figure drawn on its page, written
    as the report writes them: A4 by pdfinfo, TrueType by pdffonts (the whole report: the
    slow test below)."""
    import numpy as np

    from tetherdyn.core.equilibria import branches
    from tetherdyn.plots import plot_bifurcation
    from tetherdyn.plots.document import figure_page, text_pages, write_pdf

    br = branches(np.linspace(-0.75, 0.75, 31))
    pages = text_pages("Report", ["a subtitle"], [{"title": "Checks", "head": ["a", "b"],
                                                   "rows": [["x", "PASS"]]}], verdict="GO")
    pages.append(figure_page(lambda f: plot_bifurcation(br, ax=f.add_subplot()), (5.2, 2.6),
                             "Figure 1. Equilibria, $x_1^*$ literal.", "Report", 2))
    write_pdf(tmp_path / "r.pdf", pages, title="Report")
    sizes = page_sizes(tmp_path / "r.pdf")
    assert len(sizes) == 2
    assert all(abs(w - A4[0]) < 1.5 and abs(h - A4[1]) < 1.5 for w, h in sizes), sizes
    types = font_types(tmp_path / "r.pdf")
    assert types and not any("Type 3" in t for t in types), types


@POPPLER
@pytest.mark.slow
def test_every_report_page_is_a4_and_its_fonts_truetype(report):
    sizes = page_sizes(report / "report.pdf")
    assert len(sizes) >= 3 + 2  # text pages and one page per figure
    assert all(abs(w - A4[0]) < 1.5 and abs(h - A4[1]) < 1.5 for w, h in sizes), sizes
    types = font_types(report / "report.pdf")
    assert types and not any("Type 3" in t for t in types), types


@POPPLER
@pytest.mark.parametrize("fmt", ["pdf"])
def test_a_figure_pdf_embeds_no_type3_font(tmp_path, fmt):
    """The figures job's PDF (fig10-fig13 had Type 3): mathtext and text, TrueType only,
    whatever rcParams the caller has."""
    import matplotlib
    import numpy as np

    from tetherdyn.core.equilibria import branches
    from tetherdyn.plots import plot_bifurcation
    from tetherdyn.reports.figures import _save

    fig = plot_bifurcation(branches(np.linspace(-0.75, 0.75, 31)))
    with matplotlib.rc_context({"pdf.fonttype": 3}):  # the caller's setting is overridden
        _save(fig, tmp_path / f"fig2.{fmt}", 50)
    types = font_types(tmp_path / f"fig2.{fmt}")
    assert types and all("TrueType" in t for t in types), types


def _texts_inside(pages) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from tetherdyn.plots.document import MARGIN_X, PAGE

    for k, page in enumerate(pages, 1):
        FigureCanvasAgg(page).draw()
        renderer = page.canvas.get_renderer()
        width = PAGE[0] * page.dpi
        for t in page.texts:
            box = t.get_window_extent(renderer)
            assert box.x0 >= MARGIN_X * page.dpi * 0.9 - 1 or t.get_ha() == "center", (k, t)
            assert box.x1 <= width - MARGIN_X * page.dpi * 0.9 + 1, (k, t.get_text())


def test_every_table_fits_its_page_the_bands_table_included():
    """A table as wide as the fastest search's bands (nine columns, long cells) is wrapped
    within the margins, and so is every text of the report's pages."""
    from tetherdyn.plots.document import text_pages

    head = ["Band", "c̃ from", "c̃ to", "t_r from", "t_r to", "Worst amplitude",
            "Least tension", "Rate tolerance ±", "Verdict"]
    rows = [[str(k), "open, ≤ 0.0200000", "0.577971", "3444 s (57.4 min)", "99518 s (27.6 h)",
             "0.4363 rad (25°)", "0.2452 N", "±12.3 %", "PASS (fastest)"] for k in range(30)]
    pages = text_pages("Report", ["a subtitle"], [{"title": "Feasible bands", "head": head,
                                                    "rows": rows}], verdict="GO")
    _texts_inside(pages)


def test_verdicts_are_coloured():
    from tetherdyn.plots.document import VERDICT_COLOURS, text_pages

    rows = [["a", "PASS"], ["b", "FAIL"], ["c", "GO"], ["d", "NO-GO"], ["e", "pass mark"]]
    (page,) = text_pages("Report", [], [{"title": "Checks", "head": ["Check", "Verdict"],
                                         "rows": rows}], verdict="NO-GO")
    colour = {t.get_text(): t.get_color() for t in page.texts}
    for word in ("PASS", "FAIL", "GO"):
        assert colour[word] == VERDICT_COLOURS[word]
    assert colour["NO-GO"] == VERDICT_COLOURS["NO-GO"] and VERDICT_COLOURS["NO-GO"] != "k"
    assert colour["pass mark"] == "k"  # a cell that is no verdict stays black


def test_an_unnamed_mission_is_not_titled_mission():
    from tetherdyn.reports.rendering import render_html
    from tetherdyn.reports.report_page import report_context

    d = design(MISSION)
    ctx = report_context(d)
    assert ctx["title"] == "Retrieval design" and "mission" not in ctx["title"].lower()
    assert report_context(d, name="TSS-1R")["title"] == "Retrieval design: TSS-1R"
    assert "<title>Retrieval design — GO</title>" in render_html(ctx)
