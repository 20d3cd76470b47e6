"""``ds.tetherdyn``: the xarray accessor of tetherdyn's map and sweep Datasets.

Registered when this module is imported, which every function that makes or opens a map
does (:func:`tetherdyn.retrieval_map`, :func:`tetherdyn.sweep`, :func:`tetherdyn.open_map`);
for a Dataset opened with xarray alone, ``import tetherdyn.maps.accessor`` first.

>>> import numpy as np, tetherdyn as td
>>> ds = td.retrieval_map(np.linspace(-1.5, 1.5, 8), np.linspace(0.05, 0.7, 6), 10.0)
>>> fig = ds.tetherdyn.plot()
>>> type(fig).__name__
'Figure'
"""

from __future__ import annotations

import importlib
from typing import Any

import xarray as xr


@xr.register_dataset_accessor("tetherdyn")
class MapAccessor:
    """tetherdyn's methods on a theta0-c~ map Dataset (``ds.tetherdyn.plot()``)."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds

    def plot(self, kind: str = "state", ax: Any = None) -> Any:
        """Draw the map; returns the matplotlib Figure.

        A sweep holds one map per (ratio, omega0): select one first, e.g.
        ``ds.isel(ratio=0, omega0=0).tetherdyn.plot()``.

        Parameters
        ----------
        kind
            "state" (oscillating black, spinning white, the equilibria as lines) or
            "amplitude" (the final libration amplitude, rad).
        ax
            A matplotlib Axes to draw into (default: a new figure).
        """
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (maps, below plots in the import-linter layers) never imports it statically.
        backend = importlib.import_module("tetherdyn.plots")
        return backend.plot_dataset(self._ds, kind=kind, ax=ax)

    def _shown(self) -> tuple[str, list[tuple[str, str]]]:
        """(the verdict: the share of starts that end oscillating, the quantities)."""
        from tetherdyn.files.reprs import number as n

        ds = self._ds
        if "state" not in ds:
            return "not a tetherdyn map (no 'state')", []
        osc = float((ds["state"] == 0).mean())
        rows = [("cells", n(int(ds["state"].size))),
                ("dims", " × ".join(f"{d} ({k})" for d, k in ds["state"].sizes.items()))]
        for key in ("ratio", "omega0", "law", "criterion", "hold"):
            if key in ds.attrs:
                value = ds.attrs[key]
                rows.append((key, n(float(value)) if isinstance(value, (int, float)) and
                             not isinstance(value, bool) else str(value)))
        for name in ("theta0", "c"):
            if name in ds.coords and ds[name].size:
                rows.append((name, f"{float(ds[name].min()):.4g} to "
                                   f"{float(ds[name].max()):.4g}"
                                   + (" rad" if name == "theta0" else "")))
        return f"{100 * osc:.1f} % of the starts end oscillating", rows

    def __repr__(self) -> str:
        """At most 400 characters, the oscillating share first.

        >>> import numpy as np, tetherdyn as td
        >>> ds = td.retrieval_map(np.linspace(-1.5, 1.5, 8), np.linspace(0.05, 0.7, 6), 10.0)
        >>> repr(ds.tetherdyn)[:48]
        'Map(8.3 % of the starts end oscillating, cells=4'
        """
        from tetherdyn.files.reprs import plain

        head, rows = self._shown()
        return plain("Map", head, rows)

    def _repr_html_(self) -> str:
        """A notebook's view of ``ds.tetherdyn``: the oscillating share first, then the
        map's size, parameters and axes (the Dataset itself keeps xarray's view)."""
        from tetherdyn.files.reprs import card

        head, rows = self._shown()
        return card("tetherdyn retrieval map", head, None, rows)
