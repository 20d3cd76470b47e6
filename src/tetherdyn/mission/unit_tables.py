"""Unit tables of JSON objects: a table of dotted keys (``"fastest.t_reel": "s"``; list
items without an index; ``"parent.*"`` for every child of ``parent``) gives the unit of each
numeric field of a result.

:func:`unit_map` lists the units of a JSON object's numeric fields (its ``units`` map),
:func:`missing_units` the fields a table forgets, and :func:`to_quantities` turns a result's
SI numbers into pint quantities (for a notebook user, through the registry of
:mod:`.units`, which parses and formats single quantities).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .units import registry


def _leaves(obj: Any, prefix: str = ""):
    """(dotted key, value) of every leaf of nested dicts and lists (lists add no index)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{prefix}{k}.")
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _leaves(v, prefix)
    else:
        yield prefix[:-1], obj


def _numeric(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _unit_of(key: str, table: dict[str, str]) -> str | None:
    """``table``'s unit for a dotted key, or for its parent's ``*`` (any child key)."""
    if key in table:
        return table[key]
    parent = key.rpartition(".")[0]
    return table.get(f"{parent}.*") if parent else None


def unit_map(obj: Any, table: dict[str, str]) -> dict[str, str]:
    """The ``units`` map of a JSON object: dotted key -> pint unit string of each numeric
    leaf found in ``table`` (``"1"`` for a pure number; list items share their key; a
    ``"parent.*"`` entry covers every child of ``parent``).

    Parameters
    ----------
    obj : dict or list
        The JSON object.
    table : dict
        Dotted key -> pint unit string.

    Returns
    -------
    dict
        Dotted key -> unit, for the numeric leaves (and nulls) ``table`` knows.

    Examples
    --------
    >>> unit_map({"t_reel": 5.0, "bands": [{"c_tilde_low": 0.1}], "go": True},
    ...          {"t_reel": "s", "bands.c_tilde_low": "1"})
    {'t_reel': 's', 'bands.c_tilde_low': '1'}
    """
    out: dict[str, str] = {}
    for key, value in _leaves(obj):
        unit = _unit_of(key, table)
        if (_numeric(value) or value is None) and unit is not None:
            out[key] = unit
    return out


def missing_units(obj: Any, table: dict[str, str]) -> list[str]:
    """Dotted keys of the numeric leaves of ``obj`` that ``table`` gives no unit.

    Parameters
    ----------
    obj : dict or list
        The JSON object.
    table : dict
        Dotted key -> pint unit string.

    Returns
    -------
    list of str
        The keys without a unit, sorted.

    Examples
    --------
    >>> missing_units({"t_reel": 1.0, "n": 3, "law": "uniform"}, {"t_reel": "s"})
    ['n']
    """
    return sorted({k for k, v in _leaves(obj) if _numeric(v) and _unit_of(k, table) is None})


def to_quantities(obj: Any, table: dict[str, str], prefix: str = "") -> Any:
    """``obj`` (nested dicts and lists of SI numbers) with every number whose dotted key is
    in ``table`` made a pint quantity of that unit; other values as they are.

    Parameters
    ----------
    obj : dict, list or number
        SI values.
    table : dict
        Dotted key -> pint unit string.
    prefix : str
        The dotted key of ``obj`` itself (with a trailing dot), for recursion.

    Returns
    -------
    dict, list or value
        ``obj`` with quantities.

    Examples
    --------
    >>> q = to_quantities({"t_reel": 5400.0, "state": "oscillating", "starts": 35},
    ...                   {"t_reel": "s", "starts": "1"})
    >>> q["t_reel"].to("min"), q["state"], q["starts"]  # a count stays an int
    (<Quantity(90.0, 'minute')>, 'oscillating', 35)
    """
    if isinstance(obj, dict):
        return {k: to_quantities(v, table, f"{prefix}{k}.") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_quantities(v, table, prefix) for v in obj)
    unit = _unit_of(prefix[:-1], table)
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool) and unit == "1":
        return int(obj)  # a count (evaluations, starts, nfev): a number, not a quantity
    if _numeric(obj) and unit is not None:
        return registry().Quantity(float(obj), unit)
    return obj
