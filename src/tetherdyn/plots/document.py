"""Pages of a printed document: text and tables drawn on A4 figures, and a PDF of them.

The design report's ``report.pdf`` (:mod:`tetherdyn.reports.design_report`) is written here, since
matplotlib's :class:`~matplotlib.backends.backend_pdf.PdfPages` is the PDF writer: summary
pages rendered from the report's sections (headings, paragraphs, tables whose header repeats
on a continued page, cells wrapped to fit), then one A4 page per figure, drawn on the page
itself (vector) with its caption under it: every page is A4.

Every string drawn here is the report's or the user's text (a mission's name, an input as
given), never matplotlib mathtext: it is drawn literally (:data:`LITERAL`), so ``$`` and
``\\`` in it show as typed (``cost $x^$`` neither fails nor typesets).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from tetherdyn.plots._style import FONT_EMBEDDING, figure

#: A4 portrait, inches.
PAGE = (8.27, 11.69)
#: Page margins, inches (left/right, top, bottom).
MARGIN_X, MARGIN_TOP, MARGIN_BOTTOM = 0.8, 0.8, 0.9
#: Type sizes, points: title, section heading, body and table text, page footer.
TITLE_SIZE, HEADING_SIZE, BODY_SIZE, FOOT_SIZE = 15.0, 11.5, 8.5, 7.0
#: Line height as a multiple of the type size.
LEADING = 1.45
#: Space between table columns, points.
COLUMN_GAP = 10.0
#: Caption type size under a figure, points.
CAPTION_SIZE = 7.0
FONT = "DejaVu Serif"
#: Colours of a verdict (a table cell or the title's badge), those of the HTML page's CSS:
#: its first word -> colour.
VERDICT_COLOURS = {"PASS": "#006d2c", "GO": "#006d2c", "FAIL": "#b30000",
                   "NO-GO": "#b30000"}


def verdict_colour(text: str) -> str | None:
    """The colour of a cell that is a verdict, else None.

    Parameters
    ----------
    text : str
        A cell: a verdict is PASS, FAIL, GO or NO-GO, alone or first (e.g. "PASS (fastest)").

    Returns
    -------
    str or None
        The colour (:data:`VERDICT_COLOURS`), as the HTML page's CSS has it.

    Examples
    --------
    >>> verdict_colour("PASS (fastest)"), verdict_colour("NO-GO"), verdict_colour("pass")
    ('#006d2c', '#b30000', None)
    """
    words = text.split()
    return VERDICT_COLOURS.get(words[0]) if words else None
POINTS = 72.0
#: Text properties of every string drawn on a page or under a figure: literal text, not
#: mathtext (as :func:`text_width` measures it).
LITERAL: dict[str, Any] = {"parse_math": False, "usetex": False}


@lru_cache(maxsize=4)
def _font(bold: bool) -> Any:
    from matplotlib.font_manager import FontProperties, findfont
    from matplotlib.ft2font import FT2Font

    return FT2Font(findfont(FontProperties(family=FONT, weight="bold" if bold else "normal")))


@lru_cache(maxsize=4096)
def text_width(text: str, size: float = BODY_SIZE, bold: bool = False) -> float:
    """Width of one line of ``text`` in the document's font (FreeType's layout of the
    string, as matplotlib's own renderers measure text).

    Parameters
    ----------
    text : str
        One line.
    size : float
        Type size, points.
    bold : bool
        The bold face.

    Returns
    -------
    float
        The width, points; 0 for blank text.

    Examples
    --------
    >>> text_width("   ")
    0.0
    >>> 0 < text_width("tether") < text_width("tethers") < text_width("tethers", 12.0)
    True
    """
    if not text.strip():
        return 0.0
    font = _font(bold)
    font.set_size(size, POINTS)  # at 72 dpi one pixel is one point
    font.set_text(text, 0.0)
    width, _ = font.get_width_height()  # in 1/64 pixel
    return width / 64.0


def wrap(text: str, width: float, size: float = BODY_SIZE, bold: bool = False) -> list[str]:
    """``text`` broken at spaces into lines of at most ``width`` points.

    Parameters
    ----------
    text : str
        The text; each newline starts a new line.
    width : float
        The widest line, points.
    size, bold : float, bool
        Type size (points) and face, as for :func:`text_width`.

    Returns
    -------
    list of str
        The lines (a word wider than ``width`` stays whole, on a line of its own).

    Examples
    --------
    >>> wrap("reel in the tether", 1.0)
    ['reel', 'in', 'the', 'tether']
    >>> wrap("reel in\\nthe tether", 1000.0)
    ['reel in', 'the tether']
    """
    lines: list[str] = []
    for para in text.split("\n"):
        words, line = para.split(" "), ""
        for w in words:
            cand = w if not line else f"{line} {w}"
            if line and text_width(cand, size, bold) > width:
                lines.append(line)
                line = w
            else:
                line = cand
        lines.append(line)
    return lines


class _Pages:
    """A cursor over A4 figures: lines placed top to bottom, a new page when one is full."""

    def __init__(self, footer: str) -> None:
        self.pages: list[Any] = []
        self.footer = footer
        self.y = 0.0
        self._new()

    def _new(self) -> None:
        fig = figure(*PAGE, layout=None)  # lines placed by hand: no layout engine
        self.pages.append(fig)
        self.y = MARGIN_TOP * POINTS
        fig.text(0.5, MARGIN_BOTTOM / 2 / PAGE[1], f"{self.footer} · page {len(self.pages)}",
                 ha="center", va="center", fontsize=FOOT_SIZE, color="0.35", family=FONT,
                 **LITERAL)

    @property
    def room(self) -> float:
        return (PAGE[1] - MARGIN_BOTTOM) * POINTS - self.y

    def need(self, height: float) -> bool:
        """Start a new page unless ``height`` points fit; True if a page was started."""
        if height > self.room:
            self._new()
            return True
        return False

    def line(self, x: float, text: str, size: float = BODY_SIZE, bold: bool = False,
             color: str = "k", advance: bool = True) -> float:
        """Put one line at ``x`` points from the left margin; return its height."""
        h = size * LEADING
        fig = self.pages[-1]
        fig.text((MARGIN_X * POINTS + x) / (PAGE[0] * POINTS), 1 - self.y / (PAGE[1] * POINTS),
                 text, ha="left", va="top", fontsize=size, family=FONT,
                 weight="bold" if bold else "normal", color=color, **LITERAL)
        if advance:
            self.y += h
        return h


def _column_widths(rows: list[list[str]], avail: float) -> list[float]:
    """Natural column widths, the widest columns narrowed (their cells wrapped) until the
    table fits ``avail`` points."""
    n = max(len(r) for r in rows)
    widths = [max(text_width(r[k], BODY_SIZE, bold=(i == 0 or verdict_colour(r[k]) is not None))
                  if k < len(r) else 0.0 for i, r in enumerate(rows)) for k in range(n)]
    total = avail - COLUMN_GAP * (n - 1)
    while sum(widths) > total:
        k = max(range(n), key=lambda j: widths[j])
        others = sum(widths) - widths[k]
        target = max(total - others, total / n)
        if target >= widths[k]:  # pragma: no cover - every column already at its share
            break
        widths[k] = target
    return widths


def _table(p: _Pages, head: list[str], rows: list[list[str]]) -> None:
    avail = (PAGE[0] - 2 * MARGIN_X) * POINTS
    has_head = any(h for h in head)
    widths = _column_widths(([head] if has_head else []) + rows, avail)
    xs = [sum(widths[:k]) + COLUMN_GAP * k for k in range(len(widths))]
    lh = BODY_SIZE * LEADING

    def put(cells: list[str], bold: bool) -> None:
        colours = [None if bold else verdict_colour(c) for c in cells]  # verdicts: bold
        wrapped = [wrap(c, widths[k], BODY_SIZE, bold or colours[k] is not None)
                   for k, c in enumerate(cells)]
        height = max(len(w) for w in wrapped) * lh
        if p.need(height + 2) and has_head and not bold:
            put(head, True)
        top = p.y
        for k, lines in enumerate(wrapped):
            p.y = top
            for ln in lines:
                p.line(xs[k], ln, bold=bold or colours[k] is not None,
                       color=colours[k] or "k")
        p.y = top + height + 2

    if has_head:
        p.need(3 * lh)
        put(head, True)
    for r in rows:
        put(r, False)
    p.y += lh * 0.6


def _lead_height(sec: dict[str, Any], avail: float) -> float:
    """The height (points) of a section's heading, paragraphs, and its table's header and
    first row: what must not be parted by a page break."""
    lh = BODY_SIZE * LEADING
    height = HEADING_SIZE * LEADING + BODY_SIZE * 0.5
    height += sum(len(wrap(para, avail)) * lh + BODY_SIZE * 0.4
                  for para in sec.get("paragraphs", []))
    rows = [list(r) for r in sec.get("rows") or []]
    if rows:
        head = list(sec.get("head", []))
        table = ([head] if any(head) else []) + rows[:1]
        widths = _column_widths(([head] if any(head) else []) + rows, avail)
        height += sum(max(len(wrap(c, widths[k], BODY_SIZE, True)) for k, c in enumerate(r))
                      * lh + 2 for r in table)
    return height + lh


def text_pages(title: str, subtitle: list[str], sections: list[dict[str, Any]],
               verdict: str | None = None) -> list[Any]:
    """A4 pages of a title and ``sections``.

    Parameters
    ----------
    title : str
        The document's title, on the first page (and in each page's footer).
    subtitle : list of str
        Lines under the title.
    sections : list of dict
        Each a dict with ``title`` and optionally ``paragraphs`` (list of str), ``head``
        (column titles; all empty for none) and ``rows`` (list of lists of str); a cell
        that is a verdict (PASS, FAIL, GO, NO-GO) is drawn bold in its colour
        (:func:`verdict_colour`).
    verdict : str, optional
        A verdict (GO, NO-GO) drawn under the title in its colour, and after the title in
        each page's footer.

    Returns
    -------
    list of matplotlib.figure.Figure
        The pages, A4 portrait (:data:`PAGE`, inches), as many as the text needs; a table
        continued on a new page repeats its header.

    Examples
    --------
    A table of 100 rows fills three pages; the second starts with the header again:

    >>> rows = [[f"row {k}", "a cell"] for k in range(100)]
    >>> pages = text_pages("Report", ["a subtitle"],
    ...                    [{"title": "Table", "head": ["name", "value"], "rows": rows}])
    >>> len(pages), [float(x) for x in pages[0].get_size_inches()]
    (3, [8.27, 11.69])
    >>> [t.get_text() for t in pages[1].texts[:3]]
    ['Report · page 2', 'name', 'value']
    """
    p = _Pages(f"{title} — {verdict}" if verdict else title)
    avail = (PAGE[0] - 2 * MARGIN_X) * POINTS
    for ln in wrap(title, avail, TITLE_SIZE, bold=True):
        p.line(0, ln, TITLE_SIZE, bold=True)
    if verdict:
        p.line(0, verdict, TITLE_SIZE, bold=True, color=verdict_colour(verdict) or "k")
    for s in subtitle:
        for ln in wrap(s, avail):
            p.line(0, ln, color="0.3")
    p.y += BODY_SIZE
    for sec in sections:
        # a heading stays with its paragraphs and its table's header and first row
        p.need(min(_lead_height(sec, avail), (PAGE[1] - MARGIN_TOP - MARGIN_BOTTOM) * POINTS
                   / 2))
        p.y += BODY_SIZE * 0.5
        p.line(0, sec["title"], HEADING_SIZE, bold=True)
        for para in sec.get("paragraphs", []):
            lines = wrap(para, avail)
            for ln in lines:
                p.need(BODY_SIZE * LEADING)
                p.line(0, ln)
            p.y += BODY_SIZE * 0.4
        if sec.get("rows"):
            _table(p, list(sec.get("head", [])), [list(r) for r in sec["rows"]])
    return p.pages


def figure_page(draw: Callable[[Any], Any], size: tuple[float, float], text: str,
                footer: str = "", number: int | None = None) -> Any:
    """An A4 page (:data:`PAGE`) holding one figure, drawn in place, with its caption.

    Parameters
    ----------
    draw : callable
        ``draw(fig)`` draws the figure into ``fig``, a
        :class:`~matplotlib.figure.SubFigure` across the page's text width at its top, as
        tall as ``size`` scaled to that width (e.g. ``lambda f: plot_history(d, fig=f)``).
    size : (float, float)
        The figure's own width and height, inches (its aspect ratio on the page).
    text : str
        The caption, under the figure in :data:`CAPTION_SIZE` points, literal text.
    footer : str
        The page footer (e.g. the document's title), with ``number``.
    number : int, optional
        The page number shown in the footer.

    Returns
    -------
    matplotlib.figure.Figure
        The page, A4 portrait, vector throughout.

    Examples
    --------
    >>> from tetherdyn.plots import plot_model
    >>> page = figure_page(lambda f: plot_model(ax=f.add_subplot()), (3.5, 3.2),
    ...                    "Fig. 1. The model.", "Report", 4)
    >>> [float(x) for x in page.get_size_inches()], len(page.subfigs)
    ([8.27, 11.69], 2)
    >>> sorted(t.get_text() for t in page.texts)
    ['Fig. 1. The model.', 'Report · page 4']
    """
    page = figure(*PAGE)
    width = PAGE[0] - 2 * MARGIN_X
    room = PAGE[1] - MARGIN_TOP - MARGIN_BOTTOM
    page.get_layout_engine().set(rect=(MARGIN_X / PAGE[0], MARGIN_BOTTOM / PAGE[1],
                                       width / PAGE[0], room / PAGE[1]))
    height = min(size[1] * width / size[0], 0.8 * room)
    top, _ = page.subfigures(2, 1, height_ratios=[height, room - height])
    draw(top)
    lines = wrap(text, width * POINTS, CAPTION_SIZE)
    page.text(MARGIN_X / PAGE[0], 1 - (MARGIN_TOP + height + 0.15) / PAGE[1],
              "\n".join(lines), ha="left", va="top", fontsize=CAPTION_SIZE, family=FONT,
              **LITERAL)
    if footer or number is not None:
        foot = " · ".join(x for x in (footer, "" if number is None else f"page {number}")
                          if x)
        page.text(0.5, MARGIN_BOTTOM / 2 / PAGE[1], foot, ha="center", va="center",
                  fontsize=FOOT_SIZE, color="0.35", family=FONT, **LITERAL)
    return page


def write_pdf(path: str | os.PathLike[str], pages: list[Any], *, title: str = "",
              creator: str = "") -> None:
    """Write ``pages`` to one PDF, each an A4 page as it is, fonts embedded as TrueType.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (the caller makes it atomic).
    pages : list of matplotlib.figure.Figure
        Full pages (:func:`text_pages`, :func:`figure_page`), saved at their own size: every
        page of the document is A4.
    title, creator : str
        PDF metadata.

    Examples
    --------
    >>> import os
    >>> import tempfile
    >>> from tetherdyn.plots import plot_model
    >>> page = figure_page(lambda f: plot_model(ax=f.add_subplot()), (3.5, 3.2), "The model.")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "report.pdf")
    ...     write_pdf(path, [*text_pages("Report", [], []), page])
    ...     with open(path, "rb") as f:
    ...         f.read(5)
    b'%PDF-'
    """
    import matplotlib
    from matplotlib.backends.backend_pdf import PdfPages

    with PdfPages(path, metadata={"Title": title, "Creator": creator}) as pdf:
        # the style crops saved figures ("savefig.bbox": "tight"); a page keeps its A4 size
        with matplotlib.rc_context({"savefig.bbox": "standard", **FONT_EMBEDDING}):
            for page in pages:
                pdf.savefig(page)
