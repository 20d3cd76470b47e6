"""Files: output-path checks (:mod:`tetherdyn.files.checks`), atomic writes and output
folders (:mod:`.atomic`), one writer per output (:mod:`.locks`). Standard library and NumPy
only."""

from __future__ import annotations

from .atomic import atomic_path, staging_dir, write_netcdf
from .checks import check_output
from .locks import StoreInUse, exclusive
from .series import write_series

__all__ = [
    "StoreInUse",
    "atomic_path",
    "check_output",
    "exclusive",
    "staging_dir",
    "write_netcdf",
    "write_series",
]
