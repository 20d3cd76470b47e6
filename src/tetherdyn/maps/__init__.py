"""Retrieval maps and sweeps: the compiled kernels, the engines, boundaries and map files.

Every name loads on first use (numba, zarr and xarray are slow to import).
"""

from __future__ import annotations

from tetherdyn._lazy import lazy_exports

_LAZY = {
    "MapSpec": "spec",
    "make_spec": "inputs",
    "retrieval_map": "api",
    "warm_up": "block",
    "SweepSpec": "spec",
    "make_sweep": "inputs",
    "sweep": "api",
    "boundaries": "boundary",
    "open_map": "outputs",
    "write_map": "outputs",
    "spatial_map": "spatial",
    "write_spatial_map": "spatial",
    "phi_map": "spatial",
    "write_phi_map": "spatial",
    "sweep3d": "spatial_sweep",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY)

__all__ = list(_LAZY)
