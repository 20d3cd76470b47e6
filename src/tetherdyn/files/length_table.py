"""Read a tabulated length law (``--law table:FILE.csv``): checked columns, or one-line errors.

The file is CSV with ``#`` comment lines allowed anywhere and one header line naming the
columns ``time_s,length_m`` and optionally ``speed_m_s,accel_m_s2`` (both or neither), in
that order. :func:`tetherdyn.mission.optimize` writes this format (with a ``tension_N``
column beside, which is read past). The values are physical (s, m, m/s, m/s^2); the shape
of the profile is unit-free, so ``simulate`` and ``map`` take the same file and fly its
shape at their c~ and R (:class:`tetherdyn.core.laws.TableLaw`).

Refused, each with one line naming the file and the row: a missing or unknown column, a
non-number or NaN, fewer than 2 or more than :data:`MAX_ROWS` rows, times not strictly
increasing, a length that is not positive, a profile that reels both in and out (the map
engine's early exit needs a length that only shortens, or only lengthens), the same length
at both ends.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

#: The largest number of data rows a table may have.
MAX_ROWS = 100_000
#: The columns, in order: time and length are required, speed and accel go together.
REQUIRED = ("time_s", "length_m")
OPTIONAL = ("speed_m_s", "accel_m_s2")
#: Columns written beside the law's (read past).
EXTRA = ("tension_N",)
#: The largest file read (bytes): MAX_ROWS rows of five numbers, with room to spare.
MAX_BYTES = 64 << 20


@dataclass(frozen=True)
class LengthTable:
    """A checked table: time (s), length (m) and, when given, speed (m/s) and accel (m/s^2).

    >>> t = LengthTable(np.array([0.0, 1.0]), np.array([2.0, 1.0]), None, None, "x.csv")
    >>> t.duration, t.ratio
    (1.0, 2.0)
    """

    time: np.ndarray
    length: np.ndarray
    speed: np.ndarray | None
    accel: np.ndarray | None
    path: str

    @property
    def duration(self) -> float:
        """Time from the first row to the last (s)."""
        return float(self.time[-1] - self.time[0])

    @property
    def ratio(self) -> float:
        """R = L_i / L_f, first length over last (1)."""
        return float(self.length[0] / self.length[-1])


def _fail(path: str, what: str) -> ValueError:
    return ValueError(f"length table {path}: {what}")


def read_table(path: str | os.PathLike[str]) -> LengthTable:
    """Read and check a length table (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The CSV file.

    Returns
    -------
    LengthTable

    Raises
    ------
    ValueError
        One line naming the file and what is wrong with it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> _ = p.write_text("# a test\\ntime_s,length_m\\n0,100\\n10,50\\n20,10\\n")
    >>> read_table(p).ratio
    10.0
    >>> _ = p.write_text("time_s,length_m\\n0,100\\n0,50\\n")
    >>> read_table(p)
    Traceback (most recent call last):
    ...
    ValueError: length table ...t.csv: time_s must increase strictly (row 2: 0 s after 0 s)
    """
    name = os.fspath(path)
    try:
        size = os.path.getsize(name)
        if size > MAX_BYTES:
            raise _fail(name, f"{size} bytes, more than the {MAX_BYTES} a table may have")
        with open(name, encoding="utf-8") as fh:
            lines = [(k + 1, ln.strip()) for k, ln in enumerate(fh)]
    except OSError as exc:
        raise _fail(name, f"cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise _fail(name, "is not UTF-8 text") from None
    lines = [(k, ln) for k, ln in lines if ln and not ln.startswith("#")]
    if not lines:
        raise _fail(name, "has no header line (time_s,length_m[,speed_m_s,accel_m_s2])")
    header = [h.strip() for h in lines[0][1].split(",")]
    ncol = _columns(name, header)
    rows = lines[1:]
    if len(rows) < 2:
        raise _fail(name, f"needs at least 2 rows, has {len(rows)}")
    if len(rows) > MAX_ROWS:
        raise _fail(name, f"has {len(rows)} rows, more than the {MAX_ROWS} allowed")
    data = np.empty((len(rows), ncol))
    for i, (k, ln) in enumerate(rows):
        cells = ln.split(",")
        if len(cells) != len(header):
            raise _fail(name, f"line {k} has {len(cells)} values, the header {len(header)}")
        for j in range(ncol):
            try:
                v = float(cells[j])
            except ValueError:
                raise _fail(name, f"line {k}: {header[j]} {cells[j].strip()!r} is not a "
                                  "number") from None
            if not math.isfinite(v):
                raise _fail(name, f"line {k}: {header[j]} is {v} (not finite)")
            data[i, j] = v
    return _checked(name, data, ncol)


def _columns(name: str, header: list[str]) -> int:
    """The number of law columns (2 or 4), or a one-line error."""
    want = REQUIRED + OPTIONAL
    ncol = 4 if len(header) >= 4 and tuple(header[2:4]) == OPTIONAL else 2
    if tuple(header[:2]) != REQUIRED or any(h not in EXTRA for h in header[ncol:]):
        raise _fail(name, f"columns must be {','.join(REQUIRED)}[,{','.join(OPTIONAL)}] "
                          f"(then optionally {','.join(EXTRA)}), got {','.join(header)}")
    if ncol == 2 and any(h in want for h in header[2:]):
        raise _fail(name, "speed_m_s and accel_m_s2 go together, after time_s,length_m")
    return ncol


def _checked(name: str, data: np.ndarray, ncol: int) -> LengthTable:
    t, ell = data[:, 0], data[:, 1]
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0)) + 1
        raise _fail(name, f"time_s must increase strictly (row {k + 1}: {t[k]:g} s after "
                          f"{t[k - 1]:g} s)")
    if np.any(ell <= 0.0):
        k = int(np.argmax(ell <= 0.0))
        raise _fail(name, f"length_m must be positive (row {k + 1}: {ell[k]:g} m)")
    if ell[-1] == ell[0]:
        raise _fail(name, "the first and last lengths are equal: nothing is reeled")
    dl = np.diff(ell) * np.sign(ell[-1] - ell[0])
    if np.any(dl < 0.0):
        k = int(np.argmax(dl < 0.0)) + 1
        raise _fail(name, f"length_m must only shorten (or only lengthen) from the first row "
                          f"to the last (row {k + 1}: {ell[k]:g} m after {ell[k - 1]:g} m)")
    speed = accel = None
    if ncol == 4:
        speed, accel = data[:, 2].copy(), data[:, 3].copy()
        if np.any(speed * np.sign(ell[-1] - ell[0]) < 0.0):
            k = int(np.argmax(speed * np.sign(ell[-1] - ell[0]) < 0.0))
            raise _fail(name, f"speed_m_s has the wrong sign for the reel (row {k + 1}: "
                              f"{speed[k]:g} m/s)")
    return LengthTable(t - t[0], ell.copy(), speed, accel, name)


def write_table(path: str | os.PathLike[str], columns: list[np.ndarray], notes: list[str]
                ) -> None:
    """Write a length table atomically (:func:`tetherdyn.files.atomic.atomic_path`): the
    tetherdyn mark and ``notes`` on ``#`` lines, the header ``time_s,length_m,speed_m_s,
    accel_m_s2`` (and ``tension_N`` for a fifth column), one row per sample at full
    precision (17 significant digits).

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> write_table(p, [np.array([0.0, 10.0]), np.array([100.0, 10.0])], ["a note"])
    >>> read_table(p).ratio
    10.0
    """
    from .atomic import atomic_path
    from .checks import CSV_MARK

    names = (*REQUIRED, *OPTIONAL, *EXTRA)[:len(columns)]
    data = np.column_stack(columns)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(f"{CSV_MARK}length table\n")
        fh.writelines(f"# {line}\n" for line in notes)
        fh.write(",".join(names) + "\n")
        fh.writelines(",".join(f"{v:.17g}" for v in row) + "\n" for row in data)
