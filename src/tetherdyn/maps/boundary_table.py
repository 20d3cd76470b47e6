"""The table of class boundaries as a CSV file that says what its numbers are.

The file opens with ``#`` comment lines: what it is, the unit of every column, the meaning of
each state name, and the map's parameters; then one header row of column names and one row
per boundary, with the states by name (``oscillating``, ``spinning_prograde``,
``spinning_retrograde``) rather than by code. Read it with
``pandas.read_csv(path, comment="#")`` (or the csv module, skipping lines that start with
``#``).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from tetherdyn._version import __version__

from .schema import STATE_NAMES, STATE_NAMES_3D

#: The unit of every column a boundaries table may have ("1": nondimensional).
COLUMN_UNITS = {
    "ratio": "1 (R = L_i / L_f)",
    "omega0": "1 (initial d theta / d tau, tau = Omega t)",
    "phi0": "rad (initial angle out of the orbital plane; a 3-D sweep)",
    "c": "1 (c~ = c / Omega)",
    "theta0_boundary": "rad (initial angle where the state changes)",
    "state_below": "state name just below theta0_boundary",
    "state_above": "state name just above theta0_boundary",
    "bracket": "rad (how far the last iteration still moved the root)",
    "error": "rad (estimated error of theta0_boundary)",
    "method": "which integrator settled the root: fast, fast h=STEP or reference",
}
#: The map parameters echoed in the header.
ECHOED_ATTRS = ("ratio", "omega0", "law", "criterion", "hold", "step", "stop_ramp", "phi0",
                "phi_rate0")
#: Significant figures of a parameter in the header (a comment to read; the map file and
#: the data columns keep full precision).
HEADER_DIGITS = 6


def header_value(value: Any) -> str:
    """A parameter as the header shows it: a float rounded to :data:`HEADER_DIGITS`
    significant figures (shown as Python shows that float: 10.0, 62.8319), anything else
    as it is.

    Parameters
    ----------
    value
        The parameter.

    Returns
    -------
    str

    Examples
    --------
    >>> import math
    >>> header_value(20 * math.pi), header_value(10.0), header_value("uniform")
    ('62.8319', '10.0', 'uniform')
    """
    if isinstance(value, float | np.floating):  # rounded, then as Python shows a float
        return repr(float(f"{float(value):.{HEADER_DIGITS}g}"))
    return str(value)


def header_lines(table: Any, attrs: dict[str, Any] | None = None) -> list[str]:
    """The comment lines that open a boundaries CSV file.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`tetherdyn.maps.boundary.boundaries`.
    attrs : dict, optional
        The map's attrs, whose parameters are echoed.

    Returns
    -------
    list of str
        Lines starting with ``#``, without line ends.

    Examples
    --------
    >>> import pandas as pd
    >>> header_lines(pd.DataFrame(columns=["c", "theta0_boundary"]))[2]
    '# c: 1 (c~ = c / Omega)'
    """
    lines = [f"# tetherdyn {__version__}: class boundaries of a theta0-c~ retrieval map",
             "# columns and units:"]
    lines += [f"# {k}: {COLUMN_UNITS[k]}" for k in table.columns if k in COLUMN_UNITS]
    names = STATE_NAMES_3D if attrs and "phi_rate0" in attrs else STATE_NAMES  # a 3-D map's
    lines.append("# states: " + ", ".join(f"{name} ({code})"
                                          for code, name in enumerate(names)))
    echoed = [f"{k}={header_value(attrs[k])}" for k in ECHOED_ATTRS if attrs and k in attrs]
    if echoed:
        lines.append("# map: " + " ".join(echoed))
    return lines


def named_states(table: Any) -> Any:
    """A copy of ``table`` with the state columns as names instead of codes.

    Parameters
    ----------
    table : pandas.DataFrame

    Returns
    -------
    pandas.DataFrame

    Examples
    --------
    >>> import pandas as pd
    >>> named_states(pd.DataFrame({"state_below": [0], "state_above": [2]})).iloc[0].tolist()
    ['oscillating', 'spinning_retrograde']
    """
    out = table.copy()
    for k in ("state_below", "state_above"):
        if k in out:
            out[k] = [STATE_NAMES_3D[int(s)] for s in out[k]]  # 3: a 3-D map's
    return out


def write_csv(table: Any, path: str | os.PathLike[str], attrs: dict[str, Any] | None = None
              ) -> None:
    """Write a boundaries table to ``path`` as CSV: the header of :func:`header_lines`,
    then the table with the states named (:func:`named_states`).

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`tetherdyn.maps.boundary.boundaries`.
    path : str or os.PathLike
        The file (written as it is: make it atomic with
        :func:`tetherdyn.files.atomic.atomic_path`).
    attrs : dict, optional
        The map's attrs, whose parameters are echoed in the header.

    Examples
    --------
    >>> import os, tempfile, pandas as pd
    >>> path = os.path.join(tempfile.mkdtemp(), "b.csv")
    >>> write_csv(pd.DataFrame({"c": [0.3], "theta0_boundary": [1.1], "state_below": [0],
    ...                         "state_above": [1]}), path)
    >>> row = pd.read_csv(path, comment="#").to_dict("records")[0]
    >>> row["theta0_boundary"], row["state_below"], row["state_above"]
    (1.1, 'oscillating', 'spinning_prograde')
    """
    with open(path, "w", newline="") as fh:
        fh.write("\n".join(header_lines(table, attrs)) + "\n")
        named_states(table).to_csv(fh, index=False)  # floats as repr: exact round trip
