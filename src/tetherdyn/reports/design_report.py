"""The mission-design report: the page and the PDF written, with the figures, into a folder.

``write_report`` fills the Jinja2 template ``reports/templates/design_report.html.j2``
(package data; :mod:`.rendering`) from the page model of a
:class:`~tetherdyn.mission.design.Design` (:func:`tetherdyn.reports.report_page.report_context`)
and writes beside it the figures (PNG) and ``report.pdf`` (a rendered summary and the
figures, by :mod:`tetherdyn.plots.document`). Every number on the page and in the PDF is
formatted with its unit by :func:`tetherdyn.mission.units.format_quantity`. The page's print
CSS (A4 ``@page``, headings kept with what follows, no table or figure cut across pages)
makes a browser's "print to PDF" give clean pages as well.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tetherdyn import __version__
from tetherdyn.files import atomic as io
from tetherdyn.mission.design import Design

from .figures import check_out_dir
from .rendering import render_html
from .report_page import DEFAULT_MAP_GRID, report_context

#: Resolution of the report's PNG figures, dots per inch (print quality at column width).
DEFAULT_DPI = 200


def pdf_sections(ctx: dict[str, Any]) -> list[dict[str, Any]]:
    """The report's text as sections for :func:`tetherdyn.plots.document.text_pages`."""
    def table(rows: list[dict[str, Any]]) -> list[list[str]]:
        return [[r["label"], r["value"]] for r in rows]

    out = [{"title": "Decision", "paragraphs": [ctx["decision"]["headline"],
                                                 *ctx["decision"]["details"],
                                                 *(f"Warning: {w}." for w in ctx["warnings"])]},
           {"title": "Inputs", "head": ["Input", "Value", "Source"] if ctx["show_source"]
            else ["Input", "Value"],
            "rows": [[r["label"], r["value"], r["source"]] for r in ctx["inputs"]]
            if ctx["show_source"] else table(ctx["inputs"])},
           {"title": "Checks", "head": ["Check", "Requirement", "Result", "Verdict"],
            "rows": [[c["name"], c["required"], c["measured"], "PASS" if c["ok"] else "FAIL"]
                     for c in ctx["checks"]]},
           {"title": "Results", "head": ["Quantity", "Value"], "rows": table(ctx["outputs"])}]
    if ctx["compare"]:
        c = ctx["compare"]
        out.append({"title": "Comparison of reel-in laws", "paragraphs": [c["intro"]],
                    "head": c["head"], "rows": [[*r["cells"], "GO" if r["ok"] else "NO-GO"]
                                                for r in c["rows"]]})
    if ctx["fastest"]:
        f = ctx["fastest"]
        out.append({"title": "Fastest safe reel-in", "paragraphs": [f["intro"]],
                    "head": ["Quantity", "Value"], "rows": table(f["summary"])})
        if f["bands"]:
            out.append({"title": "Feasible bands of reel rate", "paragraphs":
                        [f["bands_intro"]], "head": f["head"],
                        "rows": [[*b["cells"], b["verdict"]] for b in f["bands"]]})
    if ctx["dispersion"]:
        s = ctx["dispersion"]
        out.append({"title": s["title"], "paragraphs": [s["intro"]],
                    "head": ["Quantity", "Value"], "rows": table(s["summary"])})
        out.append({"title": "Percentiles", "head": s["head"], "rows": s["rows"]})
    out.append({"title": "How this was computed", "head": ["", ""],
                "rows": table(ctx["method"])})
    return out


# --------------------------------------------------------------------------- writing


def write_report(d: Design, out: str | os.PathLike[str], *, dpi: int = DEFAULT_DPI,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 map_grid: int = DEFAULT_MAP_GRID, force: bool = False,
                 dispersion: Any = None, fastest: Any = None,
                 compare: Sequence[Design] | Mapping[str, Mapping[str, Any]] = (),
                 given: dict[str, str] | None = None, name: str | None = None,
                 decision: Mapping[str, Any] | None = None) -> Path:
    """Write ``out/index.html``, its figures and ``out/report.pdf`` for design ``d``.

    Parameters
    ----------
    d
        The design of the mission as planned.
    out
        The report folder. A non-empty one needs ``force=True`` (``--force``); the files
        are made in a temporary folder beside ``out`` and moved there at the end, so a
        failure leaves ``out`` as it was.
    dpi
        Resolution of the PNG figures, dots per inch.
    map_grid
        Cells per side of the map figure.
    dispersion, fastest, compare, given, name, decision
        As for :func:`report_context`.

    Returns
    -------
    Path
        The page, ``out/index.html``.
    """
    check_out_dir(out, force=force, flag="--report")
    with io.staging_dir(out) as tmp:
        ds = _design_map(d, map_grid)
        figs = _figures(d, ds, dispersion)
        ctx = report_context(d, fastest=fastest, compare=compare, dispersion=dispersion,
                             map_attrs=dict(ds.attrs), map_grid=map_grid, given=given,
                             name=name, decision=decision)
        _write_files(tmp, figs, ctx, dpi)
    return Path(out) / "index.html"


#: A report figure: its file -> (draw into a figure, its size in inches).
_Figures = dict[str, tuple[Any, tuple[float, float]]]


def _design_map(d: Design, map_grid: int) -> Any:
    """The retrieval map of the design's R, theta0' and law on a square grid of
    ``map_grid`` cells a side."""
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.maps.inputs import square_grid

    th, cs = square_grid(map_grid)
    return retrieval_map(th, cs, d.ratio, d.omega0 / d.orbit_rate, law=d.mission.law,
                         stop_ramp=d.stop_ramp * d.orbit_rate)


def _figures(d: Design, ds: Any, dispersion: Any) -> _Figures:
    """The report's figures, each drawn once as the PNG and once on its A4 page of the
    PDF: the history, the map ``ds``, the start window and, with a dispersion, its
    histograms and starts."""
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.plots import WIDE
    from tetherdyn.plots.design import plot_design_map, plot_history, plot_window

    figs: _Figures = {
        "history.png": (lambda f: plot_history(d, fig=f), (WIDE, 4.8)),
        "map.png": (lambda f: plot_design_map(ds, d, ax=f.add_subplot()), (WIDE, 3.0)),
        "window.png": (lambda f: plot_window(d, ax=f.add_subplot()), (WIDE, 2.6))}
    if dispersion is not None:
        from tetherdyn.plots import dispersion as dplots

        local = retrieval_map(*dplots.start_grid(dispersion), d.ratio, d.omega0 / d.orbit_rate,
                              law=d.mission.law, stop_ramp=d.stop_ramp * d.orbit_rate)
        figs["dispersion.png"] = (lambda f: dplots.plot_dispersion_histograms(
            dispersion, d.mission.amplitude_limit, d.mission.tension_limit, fig=f),
            (WIDE, 4.0))
        figs["dispersion_starts.png"] = (lambda f: dplots.plot_dispersion_starts(
            local, d, dispersion, ax=f.add_subplot()), (WIDE, 3.0))
    return figs


def _write_files(out_dir: Path, figs: _Figures, ctx: dict[str, Any], dpi: int) -> None:
    """Write the figures (PNG at ``dpi``), ``report.pdf`` and ``index.html`` of the page
    model ``ctx`` into ``out_dir``, each atomically."""
    from tetherdyn.plots import figure, save
    from tetherdyn.plots.document import figure_page, text_pages, write_pdf

    for file, (draw, size) in figs.items():
        fig = figure(*size)
        draw(fig)
        with io.atomic_path(out_dir / file) as tmp:
            save(fig, tmp, format="png", dpi=dpi)
    captions = {f["file"]: f for f in ctx["figures"]}
    title = f"{ctx['title']} — {ctx['verdict']}"
    pages = text_pages(ctx["title"],
                       [ctx["subtitle"], f"tetherdyn {ctx['version']} · {ctx['created']}"],
                       pdf_sections(ctx), verdict=ctx["verdict"])
    for k, (file, (draw, size)) in enumerate(figs.items(), 1):
        cap = f"Figure {k}. {captions[file]['title']}. {captions[file]['caption']}"
        pages.append(figure_page(draw, size, cap, title, len(pages) + 1))  # footer as text
    with io.atomic_path(out_dir / "report.pdf") as tmp:
        write_pdf(tmp, pages, title=title, creator=f"tetherdyn {__version__}")
    with io.atomic_path(out_dir / "index.html") as tmp:
        tmp.write_text(render_html(ctx), encoding="utf-8")
