"""Names a package exports but loads on first use (PEP 562), so that ``import tetherdyn``
and the CLI's quick commands do not pay for numba, zarr or xarray; names a module no longer
re-exports, and modules folded into another, still importable by their old names, with a
DeprecationWarning, for one release."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Callable, Sequence
from types import ModuleType

#: The release that removes the names and keys this one deprecates.
REMOVED_IN = "0.2"


def lazy_exports(package: str, table: dict[str, str]
                 ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package whose ``table`` names load lazily.

    ``dir()`` (and so tab completion) lists the public API: the static ``__all__`` (which
    linters and ``from package import *`` read), the lazy names and the subpackages.

    Parameters
    ----------
    package
        The package's ``__name__``.
    table
        Exported name -> submodule (relative to ``package``) that defines it; a name
        mapped to itself is that submodule (``"plots": "plots"``).

    Examples
    --------
    >>> get, names = lazy_exports("tetherdyn", {"sweep": "maps.api"})
    >>> get("sweep").__name__
    'sweep'
    >>> "sweep" in names()
    True
    """

    def __getattr__(name: str) -> object:
        if name in table:
            module = importlib.import_module(f".{table[name]}", package)
            # a subpackage exported under its own name ("plots": "plots") is the module
            return module if table[name] == name else getattr(module, name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        import sys
        import types

        own = vars(sys.modules[package])
        return sorted({*own.get("__all__", ()), *table,
                       *(k for k, v in own.items() if isinstance(v, types.ModuleType)),
                       *(k for k in own if k.startswith("__"))})

    return __getattr__, __dir__


def moved_names(module: str, moved: dict[str, str]) -> Callable[[str], object]:
    """The ``__getattr__`` of a module that no longer re-exports the names of ``moved``, or
    whose names were renamed: each still imports from it until :data:`REMOVED_IN`, from
    the module that defines it, with a DeprecationWarning that names where it is now.

    Parameters
    ----------
    module
        The module's ``__name__``.
    moved
        Name -> the module that defines it, or ``"module:new_name"`` for a name that was
        renamed (the module may be ``module`` itself).

    Examples
    --------
    >>> import warnings
    >>> get = moved_names("tetherdyn.old", {"sqrt": "math"})
    >>> with warnings.catch_warnings(record=True) as seen:
    ...     warnings.simplefilter("always")
    ...     root = get("sqrt")(4.0)
    >>> root
    2.0
    >>> print(seen[0].message)
    tetherdyn.old.sqrt is deprecated and will be removed in tetherdyn 0.2; import it from math
    >>> get = moved_names("tetherdyn.old", {"root": "math:sqrt"})
    >>> with warnings.catch_warnings(record=True) as seen:
    ...     warnings.simplefilter("always")
    ...     root = get("root")(9.0)
    >>> root, str(seen[0].message).split("; ")[1]
    (3.0, 'use math.sqrt')
    """

    def __getattr__(name: str) -> object:
        if name not in moved:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        home, _, new = moved[name].partition(":")
        where = f"use {home}.{new}" if new else f"import it from {home}"
        warnings.warn(f"{module}.{name} is deprecated and will be removed in tetherdyn "
                      f"{REMOVED_IN}; {where}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(home), new or name)

    return __getattr__


#: Modules folded into another (issue 24: modules sized by their concept): old dotted name
#: -> the module that now holds everything the old one defined. Each old name still imports,
#: as that module, with a DeprecationWarning, until :data:`REMOVED_IN`.
MOVED_MODULES: dict[str, str] = {
    "tetherdyn.files.text": "tetherdyn.files.reprs",
    "tetherdyn.numerics.dispersion": "tetherdyn.numerics.planar",
    "tetherdyn.core.angles": "tetherdyn.core.checks",
    "tetherdyn.core.out_of_plane": "tetherdyn.core.spatial",
    "tetherdyn.core.stop": "tetherdyn.core.laws",
    "tetherdyn.core.sweep_text": "tetherdyn.core.checks",
    "tetherdyn.dynamics.spatial_result": "tetherdyn.dynamics.spatial",
    "tetherdyn.dynamics.spatial_segment": "tetherdyn.dynamics.spatial",
    "tetherdyn.fidelity.beads_gap": "tetherdyn.fidelity.compare",
    "tetherdyn.fidelity.elastic_control": "tetherdyn.fidelity.elastic",
    "tetherdyn.fidelity.inertial3d": "tetherdyn.fidelity.inertial",
    "tetherdyn.maps.boundary_table": "tetherdyn.maps.boundary",
    "tetherdyn.maps.rootfind": "tetherdyn.maps.boundary",
    "tetherdyn.maps.spatial_phi": "tetherdyn.maps.spatial",
    "tetherdyn.maps.spatial_sweep_spec": "tetherdyn.maps.spatial_inputs",
    "tetherdyn.maps.units": "tetherdyn.maps.schema",
    "tetherdyn.mission.dispersion_outcomes": "tetherdyn.mission.dispersion_result",
    "tetherdyn.mission.feasibility": "tetherdyn.mission.search",
    "tetherdyn.mission.presets": "tetherdyn.mission.config",
    "tetherdyn.mission.unit_tables": "tetherdyn.mission.units",
    "tetherdyn.plots.optimize": "tetherdyn.plots.design",
    "tetherdyn.plots.phase": "tetherdyn.plots.runs",
    "tetherdyn.plots.simulation": "tetherdyn.plots.runs",
    "tetherdyn.plots.tension": "tetherdyn.plots.runs",
    "tetherdyn.reports.report_sections": "tetherdyn.reports.report_page",
}


class MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """The import hook of :data:`MOVED_MODULES`: ``import tetherdyn.core.stop`` gives the
    module that holds its names, and warns once, naming that module.

    Examples
    --------
    >>> import warnings
    >>> finder = MovedModuleFinder({"tetherdyn.old_math": "math"})
    >>> spec = finder.find_spec("tetherdyn.old_math")
    >>> with warnings.catch_warnings(record=True) as seen:
    ...     warnings.simplefilter("always")
    ...     module = finder.create_module(spec)
    >>> module.sqrt(9.0)
    3.0
    >>> print(seen[0].message)
    module tetherdyn.old_math is deprecated and will be removed in tetherdyn 0.2; import math
    >>> finder.find_spec("tetherdyn.core") is None
    True
    >>> import importlib, math, sys
    >>> sys.meta_path.append(finder)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     old = importlib.import_module("tetherdyn.old_math")
    >>> old is math, math.__spec__.name
    (True, 'math')
    >>> sys.meta_path.remove(finder)
    """

    def __init__(self, moved: dict[str, str]) -> None:
        self.moved = moved

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname not in self.moved:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        home = self.moved[spec.name]
        warnings.warn(f"module {spec.name} is deprecated and will be removed in tetherdyn "
                      f"{REMOVED_IN}; import {home}", DeprecationWarning, stacklevel=2)
        module = importlib.import_module(home)
        spec.loader_state = module.__spec__  # the import system sets the old name's spec on it
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the module is its home, already imported; its own spec (kept in
        the old name's ``loader_state``) goes back."""
        module.__spec__ = module.__spec__.loader_state


def install_moved_modules() -> None:
    """Put the :class:`MovedModuleFinder` of :data:`MOVED_MODULES` on ``sys.meta_path``
    (once; ``import tetherdyn`` calls it)."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedModuleFinder(MOVED_MODULES))
