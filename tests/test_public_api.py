"""The public API is discoverable: every name in ``__all__`` and ``dir()`` resolves, lazily
where it pulls numba, zarr or xarray."""

import subprocess
import sys

import pytest

import tetherdyn

PACKAGES = ["tetherdyn", "tetherdyn.maps", "tetherdyn.dynamics"]


@pytest.mark.parametrize("name", PACKAGES)
def test_every_listed_name_resolves(name):
    import importlib

    pkg = importlib.import_module(name)
    public = [n for n in dir(pkg) if not n.startswith("_")]
    assert set(pkg.__all__) <= set(dir(pkg))
    for n in public:
        assert getattr(pkg, n) is not None, n
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        pkg.not_a_name  # noqa: B018


def test_lazy_names_are_listed_but_not_loaded():
    # A fresh interpreter: the names are in dir() while numba and zarr stay unloaded.
    code = ("import sys, tetherdyn as td; names = dir(td); "
            "print(all(n in names for n in ('retrieval_map', 'sweep', 'boundaries', "
            "'open_map', 'fastest', 'dispersion', 'Sigmas')), 'numba' in sys.modules, "
            "'zarr' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "False", "False"]
    assert tetherdyn.retrieval_map.__module__ == "tetherdyn.maps.api"


def test_the_design_tasks_are_in_the_namespace():
    # td.fastest and td.dispersion (issue 29) are the mission layer's own functions
    from tetherdyn.mission import dispersion as dispersion_module
    from tetherdyn.mission import fastest

    assert tetherdyn.fastest is fastest
    assert tetherdyn.dispersion is dispersion_module.dispersion
    assert callable(tetherdyn.dispersion) and tetherdyn.Sigmas is dispersion_module.Sigmas
    assert {"fastest", "dispersion", "Sigmas"} <= set(tetherdyn.__all__)
