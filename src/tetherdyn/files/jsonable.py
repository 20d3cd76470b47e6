"""Plain JSON values: NaN/inf as null, numpy scalars and arrays as numbers and lists, and
nested dicts as JSON text for NetCDF attributes."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # a type only: files sit below dynamics and never import it
    pass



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
