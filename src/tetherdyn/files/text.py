"""Text from files, stores and the environment made safe to print: one line, no control
characters (a newline in a lock file's host would forge a second ``error:`` line, an ANSI
escape would recolour or rewrite the terminal).

:func:`printable` is the one helper: the command line passes every ``error:`` and ``note:``
line through it, and the lock's messages pass each field read from a lock file.
"""

from __future__ import annotations

from typing import Any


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
    >>> from tetherdyn.files.text import printable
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
