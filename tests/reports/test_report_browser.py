"""The design report and the figures index in a real headless browser.

Debian's Chromium (``/usr/bin/chromium``, installed by ``.ci/run``) driven by Playwright,
launched by the ``browser`` fixture of ``tests/conftest.py`` (as for
``tests/explore/test_explore.py``): without Chromium (or Playwright) these tests fail in CI
(CI=true) and skip locally, with the reason. Checked: the page renders with
no console error, its title and heading name the mission and the verdict, every image has
loaded (``naturalWidth > 0``), and the browser's print to PDF (``page.pdf()``, print CSS)
gives a valid PDF of several A4 pages.
"""

from __future__ import annotations

import math
import re

import pytest
from conftest import UI_TIMEOUT, need_browser

#: ~15 s: a report built, rendered and printed in Chromium; CI runs these with the slow checks
pytestmark = pytest.mark.slow

#: The report's browser: a desktop window (:func:`conftest.browser`).
BROWSER_OPTIONS = {"viewport": {"width": 1200, "height": 1000}}
#: A4 in PostScript points, and the slack allowed on each side of a page's media box.
A4 = (595.0, 842.0)
A4_SLACK = 2.0


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    need_browser()
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission
    from tetherdyn.reports.design_report import write_report

    m = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10),
                name="TSS browser", stop_ramp=120.0)
    d = design(m)
    out = tmp_path_factory.mktemp("browser") / "rep"
    return d, write_report(d, out, dpi=60, map_grid=30)


def _images(page) -> list[list]:
    return page.evaluate("Array.from(document.images).map(i => "
                         "[i.getAttribute('src'), i.complete, i.naturalWidth])")


def _pages(pdf: bytes) -> list[tuple[float, float]]:
    """(width, height) of every page's media box, points."""
    assert pdf.startswith(b"%PDF-") and b"%%EOF" in pdf[-1024:]
    boxes = re.findall(rb"/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+)\s*\]", pdf)
    return [(float(w), float(h)) for w, h in boxes]


def test_report_renders_images_load_and_it_prints_to_pdf(page, report, tmp_path):
    from playwright.sync_api import expect

    d, index = report
    verdict = "GO" if d.go else "NO-GO"
    page.goto(index.as_uri(), wait_until="load", timeout=UI_TIMEOUT)
    expect(page.locator("h1")).to_contain_text("TSS browser", timeout=UI_TIMEOUT)
    assert page.title() == f"Retrieval design: TSS browser — {verdict}"
    assert page.locator("h1 .verdict").inner_text() == verdict
    rows = page.locator("#checks tbody tr")
    assert rows.count() == len(d.checks)
    images = _images(page)
    assert [i[0] for i in images] == ["history.png", "map.png", "window.png"]
    assert all(ok and width > 0 for _, ok, width in images), images
    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    pdf = page.pdf(format="A4", print_background=True)
    sizes = _pages(pdf)
    assert len(sizes) >= 3, sizes  # text, then the figures section on a page of its own
    for w, h in sizes:
        assert abs(w - A4[0]) <= A4_SLACK and abs(h - A4[1]) <= A4_SLACK
    assert page.errors == []


def test_print_media_keeps_tables_and_figures_whole(page, report):
    _, index = report
    page.goto(index.as_uri(), wait_until="load", timeout=UI_TIMEOUT)
    page.emulate_media(media="print")
    styles = page.evaluate("""() => ['table', 'figure', 'tr', 'h2'].map(sel => {
        const s = getComputedStyle(document.querySelector(sel));
        return [sel, s.breakInside, s.breakAfter];
    })""")
    got = {sel: (inside, after) for sel, inside, after in styles}
    assert got["table"][0] == got["figure"][0] == got["tr"][0] == "avoid", got
    assert got["h2"][1] == "avoid", got
    assert page.locator("nav").is_hidden()  # the contents are for the screen


def test_figures_index_shows_pdf_figures_by_their_previews(page, tmp_path):
    need_browser()
    from matplotlib.figure import Figure

    from tetherdyn.reports.figures import TITLES, Written, _save, write_index

    written = []
    for name in ("fig2_bifurcation", "fig6_map"):
        fig = Figure(figsize=(2.5, 2))
        fig.add_subplot().plot([0, 1], [1, 0])
        _save(fig, tmp_path / f"{name}.pdf", 60)
        _save(fig, tmp_path / f"{name}.preview.png", 60)
        written.append(Written(name, f"{name}.pdf", "caption", {"c~": 0.3}, TITLES[name],
                               f"{name}.preview.png"))
    index = write_index(tmp_path, written, {"format": "pdf"})
    page.goto(index.as_uri(), wait_until="load", timeout=UI_TIMEOUT)
    images = _images(page)
    assert [i[0] for i in images] == ["fig2_bifurcation.preview.png", "fig6_map.preview.png"]
    assert all(ok and width > 0 for _, ok, width in images), images
    toc = page.locator("ol.toc a").all_inner_texts()
    assert toc == [TITLES["fig2_bifurcation"], TITLES["fig6_map"]]
    assert page.errors == []
