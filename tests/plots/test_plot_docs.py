"""The plotting functions' shared docstring entries and style helpers (issue 15).

The numpydoc entries every plotting function repeats (``ax``/``fig``, Returns) are written
once in :mod:`tetherdyn.plots._style` and filled in by ``plot_doc``; these tests read the
filled docstrings back with numpydoc's own parser, so a placeholder left unfilled, a
missing section or a documented parameter that is not in the signature fails here.
"""

from __future__ import annotations

import importlib
import inspect

import numpy as np
import pytest

from tetherdyn.plots import _style

MODULES = ("design", "dispersion", "document", "equilibria", "fidelity", "maps", "model",
           "runs", "spatial")


def _public_functions() -> list[tuple[str, object]]:
    out = []
    for name in MODULES:
        mod = importlib.import_module(f"tetherdyn.plots.{name}")
        for fname, f in vars(mod).items():
            # inspect.unwrap: lru_cache'd ones (document.text_width) too
            if (inspect.isfunction(inspect.unwrap(f)) and not fname.startswith("_")
                    and f.__module__ == mod.__name__):
                out.append((f"{name}.{fname}", f))
    return out


FUNCTIONS = _public_functions()
PLOTTERS = [(n, f) for n, f in FUNCTIONS if n.split(".")[1].startswith("plot_")]


def test_every_module_has_public_functions() -> None:
    # the discovery above finds what it should (a test over an empty list cannot fail)
    assert len(PLOTTERS) >= 20
    assert {"maps.plot_dataset", "runs.plot_simulation", "document.text_width"} <= {
        n for n, _ in FUNCTIONS}


@pytest.mark.parametrize(("name", "f"), FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_numpydoc_sections_match_the_signature(name: str, f: object) -> None:
    docscrape = pytest.importorskip("numpydoc.docscrape")
    doc = inspect.getdoc(f) or ""
    assert "%(" not in doc, f"{name}: a shared entry left unfilled"
    parsed = docscrape.FunctionDoc(f)
    documented = [n.strip() for p in parsed["Parameters"] for n in p.name.split(",")]
    assert documented == list(inspect.signature(f).parameters), name
    assert all(p.type for p in parsed["Parameters"]), f"{name}: a parameter without a type"
    assert parsed["Examples"], f"{name}: no Examples"
    if name.split(".")[1].startswith("plot_"):
        (ret,) = parsed["Returns"]
        assert ret.type == "matplotlib.figure.Figure" and ret.desc, name
        where = {"ax": "matplotlib.axes.Axes, optional",
                 "fig": "matplotlib.figure.Figure, optional"}
        for p in parsed["Parameters"]:
            if p.name in where:
                assert p.type == where[p.name], name


def test_plot_doc_fills_at_the_placeholder_indent_and_refuses_unknown_entries() -> None:
    def f(ax: object = None) -> None:
        """Draw.

        Parameters
        ----------
          %(ax)s
        """

    filled = _style.plot_doc()(f).__doc__
    assert filled == ("Draw.\n\nParameters\n----------\n"
                      "  ax : matplotlib.axes.Axes, optional\n"
                      "      Where to draw; a new figure by default.")

    def g() -> None:
        """%(axes)s"""

    with pytest.raises(ValueError, match=r"no shared docstring entry %\(axes\)s; known: ax"):
        _style.plot_doc()(g)


def test_cell_extent_puts_each_point_at_a_cell_centre() -> None:
    # hand values: points 0, 1, 2 -> cells [-0.5, 0.5], ..., [1.5, 2.5]; 10, 20 -> 5 .. 25
    assert _style.cell_extent(np.array([0.0, 1.0, 2.0]), np.array([10.0, 20.0])) == [
        -0.5, 2.5, 5.0, 25.0]
    # a lone point: a cell of zero width, not a division by zero
    assert _style.cell_extent(np.array([3.0]), np.array([1.0, 2.0])) == [3.0, 3.0, 0.5, 2.5]


def test_state_patches_are_the_map_colours() -> None:
    from matplotlib.colors import to_hex

    got = [(p.get_label(), to_hex(p.get_facecolor())) for p in
           _style.state_patches(undetermined=True)]
    assert got == [("oscillating", "#000000"), ("spinning", "#ffffff"),
                   ("undetermined", "#999999")]
    assert [p.get_label() for p in _style.state_patches()] == ["oscillating", "spinning"]
