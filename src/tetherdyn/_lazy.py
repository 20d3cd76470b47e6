"""Names a package exports but loads on first use (PEP 562), so that ``import tetherdyn``
and the CLI's quick commands do not pay for numba, zarr or xarray."""

from __future__ import annotations

import importlib
from collections.abc import Callable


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
