"""Retrieval maps and sweeps: the compiled kernels, the engines, boundaries and map files.

Every name loads on first use (numba, zarr and xarray are slow to import).
"""

from __future__ import annotations

_LAZY = {
    "MapSpec": "api",
    "make_spec": "api",
    "retrieval_map": "api",
    "warm_up": "api",
    "SweepSpec": "engines",
    "make_sweep": "engines",
    "sweep": "engines",
    "boundaries": "boundary",
    "open_map": "store",
    "write_map": "store",
    "spatial_map": "spatial",
    "write_spatial_map": "spatial",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = list(_LAZY)
