"""Plain JSON values: NaN/inf as null, numpy scalars and arrays as numbers and lists, and
nested dicts as JSON text for NetCDF attributes; and the one encoding of flags and booleans
in every file tetherdyn writes (:func:`flag_attrs`, :func:`cf_booleans`).

Flags (CF 1.10 section 3.5): an integer variable with ``flag_values`` of its own type,
``flag_meanings`` (one word per value, space-separated), a ``long_name`` and no ``units``.
A boolean is the flag int8 0/1, ``flag_meanings`` "false true" (or a more telling pair),
with the attribute ``dtype = "bool"`` by which xarray hands it back as booleans."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

#: The ``flag_meanings`` of a boolean stored as int8 0/1 (unless a writer gives its own pair).
BOOLEAN_MEANINGS = "false true"


def flag_attrs(meanings: dict[int, str] | str, dtype: Any = np.int8) -> dict[str, Any]:
    """The CF flag attributes of a code: ``flag_values`` (of the variable's ``dtype``) and
    ``flag_meanings``; a string of two words is a boolean's pair (0, 1).

    Parameters
    ----------
    meanings : dict or str
        Code -> one word; or "false true" (a boolean: 0 then 1).
    dtype : numpy dtype
        The stored variable's integer type (int8 by default).

    Returns
    -------
    dict

    Examples
    --------
    >>> a = flag_attrs({-1: "spinning_retrograde", 0: "oscillating", 1: "spinning_prograde"})
    >>> a["flag_values"].tolist(), a["flag_meanings"].split()[0]
    ([-1, 0, 1], 'spinning_retrograde')
    >>> flag_attrs(BOOLEAN_MEANINGS)["flag_values"].tolist()
    [0, 1]
    """
    if isinstance(meanings, str):
        meanings = dict(enumerate(meanings.split()))
    if not meanings or any(not w or " " in w for w in meanings.values()):
        raise ValueError(f"flag meanings are single words, got {meanings!r}")
    codes = sorted(meanings)
    return {"flag_values": np.array(codes, dtype),
            "flag_meanings": " ".join(meanings[k] for k in codes)}


def cf_booleans(ds: Any) -> Any:
    """``ds`` with every boolean data variable stored as a CF flag: int8 0/1, its
    ``flag_values`` [0, 1] and ``flag_meanings`` ("false true" where the writer gave none),
    and ``dtype = "bool"`` so that xarray reads it back as booleans (what it does itself for
    NetCDF, and not for Zarr, which stores booleans natively: :func:`flag_attrs` for both).

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    xarray.Dataset
        A shallow copy; other variables as they were.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = cf_booleans(xr.Dataset({"tumbled": ("i", [True, False])}))
    >>> ds["tumbled"].dtype, ds["tumbled"].attrs["flag_meanings"], ds["tumbled"].attrs["dtype"]
    (dtype('int8'), 'false true', 'bool')
    """
    out = ds.copy()
    for name, var in ds.data_vars.items():
        if var.dtype != bool:
            continue
        attrs = {**flag_attrs(BOOLEAN_MEANINGS), **var.attrs, "dtype": "bool"}
        attrs["flag_values"] = np.array([0, 1], np.int8)
        attrs.pop("units", None)
        out[name] = var.astype(np.int8).assign_attrs(attrs)
        out[name].encoding = {k: v for k, v in var.encoding.items() if k != "dtype"}
    return out


def json_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    """``attrs`` as plain JSON values (arrays as lists), as Zarr stores them.

    Unlike :func:`json_ready` (the command line's and the explorer's JSON: NaN becomes null)
    the values are kept as they are, NaN included, which Zarr's attributes hold.

    Parameters
    ----------
    attrs : dict

    Returns
    -------
    dict

    Examples
    --------
    >>> import numpy as np
    >>> json_attrs({"flag_values": np.array([0, 1], np.int8)})
    {'flag_values': [0, 1]}
    """
    return json.loads(json.dumps(attrs, default=lambda o: o.tolist()))


def json_ready(value: Any) -> Any:
    """Plain JSON values: finite floats, None for NaN, lists for tuples and arrays.

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, numpy arrays and scalars.

    Returns
    -------
    object
        The same structure in plain JSON types.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.files.jsonable import json_ready
    >>> json_ready({"a": (1.0, float("nan")), "b": np.arange(2)})
    {'a': [1.0, None], 'b': [0, 1]}
    """
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
