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
            "amplitude" (the final libration amplitude, deg).
        ax
            A matplotlib Axes to draw into (default: a new figure).
        """
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (maps, below plots in the import-linter layers) never imports it statically.
        backend = importlib.import_module("tetherdyn.plots")
        return backend.plot_dataset(self._ds, kind=kind, ax=ax)
