"""Build helpers of the tetherdyn docs: a figure scraper and plain-text docstring fixes.

Kept in a module (not in ``conf.py``) so that Sphinx can pickle the configuration.
"""

from __future__ import annotations

import re
from typing import Any

# --- sphinx-gallery -------------------------------------------------------------------

_SAVED: set[int] = set()


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Save the matplotlib Figures an example made.

    tetherdyn's plotting functions build :class:`matplotlib.figure.Figure` objects directly
    (no pyplot, so no GUI backend), which the default scraper cannot see: this one saves
    every Figure bound to a variable of the example that it has not saved yet.
    """
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    figs = [v for v in block_vars["example_globals"].values()
            if isinstance(v, Figure) and id(v) not in _SAVED]
    paths = []
    for fig, path in zip(figs, block_vars["image_path_iterator"], strict=False):
        fig.savefig(path, dpi=110)
        _SAVED.add(id(fig))
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


# --- docstrings -----------------------------------------------------------------------

#: numpydoc section names: their content is numpydoc's to parse, and left as it is.
NUMPYDOC_SECTIONS = {"parameters", "returns", "yields", "receives", "raises", "warns",
                     "other parameters", "attributes", "methods", "see also", "notes",
                     "references", "examples", "warnings"}
_LIST_ITEM = re.compile(r"^(\s*)([-*+]|\d+\.|\(\w\))\s+")
_LITERAL = re.compile(r"(``.*?``|`[^`]*`_?|:\w+:`[^`]*`)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape(line: str) -> str:
    """Escape ``|`` (a substitution in reST, an absolute value in these docstrings) outside
    inline literals and roles."""
    parts = _LITERAL.split(line)
    return "".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def plain_text_blocks(lines: list[str]) -> list[str]:
    """Make the plain-text docstrings of the package valid reST without changing them.

    Many docstrings show equations as an indented block under a sentence (``x1' = x2``,
    tables of coefficients). In reST that is a block quote, which warns when its lines are
    not evenly indented and renders ``|x|`` or ``x*`` as markup. Such a block becomes a
    literal block (the sentence gets a ``::``), list continuations stay as they are, and
    ``|`` is escaped elsewhere. numpydoc sections (Parameters, Examples, ...) are left alone.
    """
    out: list[str] = []
    in_section = in_examples = False
    context = 0          # indentation of the running paragraph or list item text
    in_literal = False
    literal_indent = 0
    prev_blank = True
    for k, line in enumerate(lines):
        nxt = lines[k + 1] if k + 1 < len(lines) else ""
        stripped = line.strip()
        if stripped and re.fullmatch(r"-{3,}|={3,}", nxt.strip()) and not in_literal:
            in_section = stripped.lower() in NUMPYDOC_SECTIONS
            in_examples = stripped.lower() == "examples"
        if in_section:
            out.append(line if in_examples else _escape(line))
            continue
        if not stripped:
            out.append(line)
            prev_blank = True
            continue
        ind = _indent(line)
        if in_literal:
            if ind >= literal_indent:
                out.append(line)
                prev_blank = False
                continue
            in_literal = False
        if ind > context and out:
            # an indented display block: make it literal
            j = len(out) - 1
            while j >= 0 and not out[j].strip():
                j -= 1
            if j >= 0 and not out[j].rstrip().endswith("::"):
                out[j] = out[j].rstrip() + (":" if out[j].rstrip().endswith(":") else " ::")
            if not prev_blank:
                out.append("")
            in_literal, literal_indent = True, ind
            out.append(line)
            prev_blank = False
            continue
        m = _LIST_ITEM.match(line)
        if m:
            context = m.end()
        elif prev_blank or ind < context:
            context = ind
        if stripped.endswith("::"):
            # an explicit literal block follows
            out.append(_escape(line))
            j = k + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j < len(lines) and _indent(lines[j]) > ind:
                in_literal, literal_indent = True, _indent(lines[j])
            prev_blank = False
            continue
        out.append(_escape(line))
        prev_blank = False
    return out


def process_docstring(app: Any, what: str, name: str, obj: Any, options: Any,
                      lines: list[str]) -> None:
    lines[:] = plain_text_blocks(lines)
