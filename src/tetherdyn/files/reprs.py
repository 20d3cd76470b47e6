"""Text shown to people: the result classes' reprs, and any text read from a file, a store
or the environment made safe to print.

- Reprs: a short plain one (at most :data:`MAX_REPR` characters, the decision or type
  first) and a notebook's HTML one (``_repr_html_``: the decision first, in its colour,
  then a table of the quantities with their units).
- :func:`printable`: one line, no control characters (a newline in a lock file's host
  would forge a second ``error:`` line, an ANSI escape would recolour or rewrite the
  terminal). The command line passes every ``error:`` and ``note:`` line through it, and
  the lock's messages pass each field read from a lock file.

Stdlib only, so that every layer's result class (core, dynamics, mission) can use it.
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable
from typing import Any

#: The longest plain repr, characters.
MAX_REPR = 400
#: Colours of a verdict on the HTML card: good, bad (the report's CSS colours).
GOOD, BAD = "#006d2c", "#b30000"


def number(value: Any, unit: str = "", digits: int = 4) -> str:
    """A value as text: 4 significant figures and its unit, None as a dash, flags yes/no.

    Examples
    --------
    >>> number(0.20575842, "rad"), number(None), number(True), number(2155), number("spins")
    ('0.2058 rad', '—', 'yes', '2155', 'spins')
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = f"{value:.{digits}g}" if math.isfinite(value) else str(value)
        return f"{text} {unit}".strip()
    return str(value)


def plain(name: str, head: str, fields: Iterable[tuple[str, str]]) -> str:
    """``name(head, key=value, ...)``, fields dropped from the end until it is at most
    :data:`MAX_REPR` characters.

    Examples
    --------
    >>> plain("Equilibrium", "lower, unstable focus", [("theta", "0.2058 rad")])
    'Equilibrium(lower, unstable focus, theta=0.2058 rad)'
    >>> len(plain("X", "y", [(f"k{i}", "v" * 30) for i in range(50)])) <= MAX_REPR
    True
    """
    parts = [head, *(f"{k}={v}" for k, v in fields)]
    while len(parts) > 1 and len(f"{name}({', '.join(parts)})") > MAX_REPR:
        parts.pop()
    text = f"{name}({', '.join(parts)})"
    return text if len(text) <= MAX_REPR else text[: MAX_REPR - 4] + "...)"


def card(title: str, decision: str, good: bool | None, rows: Iterable[tuple[str, str]],
         note: str = "") -> str:
    """A notebook's HTML of a result: its title, the decision first (green when ``good``,
    red when not, black when None), then a table of (quantity, value with its unit).

    Examples
    --------
    >>> page = card("Design", "GO: fly the exponential law", True, [("t_r", "3 h")])
    >>> page.index("GO: fly") < page.index("<table"), GOOD in page
    (True, True)
    >>> "&lt;b&gt;" in card("x", "<b>", None, [])
    True
    """
    colour = "inherit" if good is None else GOOD if good else BAD
    body = "".join(f"<tr><td style='text-align:left'>{html.escape(k)}</td>"
                   f"<td style='text-align:left'>{html.escape(v)}</td></tr>" for k, v in rows)
    extra = f"<p style='margin:0.2em 0'>{html.escape(note)}</p>" if note else ""
    return (f"<div class='tetherdyn-result'><p style='margin:0.2em 0'><strong>"
            f"{html.escape(title)}</strong></p><p style='margin:0.2em 0;color:{colour};"
            f"font-weight:bold'>{html.escape(decision)}</p>{extra}"
            f"<table><tbody>{body}</tbody></table></div>")


def counts_kept(quantities: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    """``quantities`` with every count of ``summary`` (an int, not a flag: ``nfev``,
    ``status``) the int it is, not a dimensionless quantity.

    Examples
    --------
    >>> counts_kept({"nfev": "1 dimensionless", "c": "0.3 dimensionless"},
    ...             {"nfev": 2155, "c": 0.3})
    {'nfev': 2155, 'c': '0.3 dimensionless'}
    """
    return {k: summary[k] if isinstance(summary.get(k), int) and not isinstance(
        summary.get(k), bool) else v for k, v in quantities.items()}


def brief(value: Any, unit: str = "") -> str:
    """A field's value in a repr: :func:`number` for scalars, its size for a collection
    (never its elements: no arrays in a repr), a pair (an interval) as two numbers.

    Examples
    --------
    >>> import numpy as np
    >>> brief(np.zeros((3, 4))), brief({"a": 1}), brief((0.012345, 0.5)), brief(0.5, "s")
    ('<3 x 4 values>', '<1 key>', '(0.01235, 0.5)', '0.5 s')
    """
    if hasattr(value, "shape") and getattr(value, "ndim", 0) > 0:
        return f"<{' x '.join(str(n) for n in value.shape)} values>"
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        value = value.item()
    if isinstance(value, tuple) and len(value) == 2 and all(
            isinstance(v, (int, float)) for v in value):
        return f"({number(float(value[0]))}, {number(float(value[1]))})"
    if isinstance(value, dict):
        return f"<{len(value)} key{'s' * (len(value) != 1)}>"
    if isinstance(value, (list, tuple)):
        return f"<{len(value)} item{'s' * (len(value) != 1)}>"
    if isinstance(value, str) and len(value) > 60:
        return value[:57] + "..."
    if not isinstance(value, (bool, int, float, str)) and value is not None:
        return f"<{type(value).__name__}>"
    return number(value, unit)


def dataclass_repr(obj: Any, head: str, units: dict[str, str] | None = None,
                   first: Iterable[str] = ()) -> str:
    """``Name(head, field=value, ...)`` of a dataclass result in at most :data:`MAX_REPR`
    characters: the fields named in ``first``, then the others, scalars before collections
    (:func:`brief`: sizes, not elements), each number with its unit from ``units``; fields
    declared ``repr=False`` left out.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> import numpy as np
    >>> @dataclass
    ... class Run:
    ...     t: float
    ...     x: np.ndarray
    ...     n: int
    >>> dataclass_repr(Run(5400.0, np.zeros(3), 7), "done", {"t": "s"})
    'Run(done, t=5400 s, n=7, x=<3 values>)'
    """
    from dataclasses import fields

    units = units or {}
    shown = [f.name for f in fields(obj) if f.repr]
    order = [k for k in first if k in shown] + [k for k in shown if k not in first]
    values = {k: getattr(obj, k) for k in order}
    scalars = [k for k in order if k in first or (
        not isinstance(values[k], (dict, list, tuple)) and getattr(values[k], "ndim", 0) == 0)]
    rest = [k for k in order if k not in scalars]
    return plain(type(obj).__name__, head, [(k, brief(values[k], "" if units.get(k) == "1"
                                                    else units.get(k, "")))
                                            for k in scalars + rest])


# ---- untrusted text made printable ---------------------------------------------------
def printable(value: Any, width: int | None = None) -> str:
    """``value`` as one line of plain text, at most ``width`` characters.

    Parameters
    ----------
    value : object
        What to print (``str(value)``).
    width : int, optional
        Longest result; a longer one is cut, "..." marking the cut (None: any length).

    Returns
    -------
    str
        Every character that is not printable (newline, tab, ESC, other control and format
        characters) written as its Python escape (``\\n``, ``\\x1b``); the rest unchanged.

    Examples
    --------
    >>> from tetherdyn.files.reprs import printable
    >>> print(printable("host\\nerror: forged"))
    host\\nerror: forged
    >>> printable("\\x1b[31mred\\x1b[0m θ")
    '\\\\x1b[31mred\\\\x1b[0m θ'
    >>> printable("x" * 100, 10)
    'xxxxxxx...'
    """
    text = str(value)
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
                       for ch in text)
    if width is not None and len(text) > width:
        text = text[:max(0, width - 3)] + "..."
    return text
