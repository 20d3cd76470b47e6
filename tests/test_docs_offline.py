"""Issue 29, the documentation: the gallery and "Getting started" cover every figure the
``figures`` command makes and the closed-loop (issue 25) and time-optimal (issue 26)
figures, and the built site loads nothing from the network (MathJax from the site itself,
no CDN script or style sheet), so it reads offline."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
BUILT = DOCS / "_build" / "html"
#: A script, style sheet or image the browser would fetch from the network.
REMOTE = re.compile(r"<(?:script|img|iframe)\b[^>]*\bsrc=[\"']https?://[^\"']+|"
                    r"<link\b[^>]*\bhref=[\"']https?://[^\"']+\.(?:css|js)\b[^\"']*", re.I)


def _names():
    from tetherdyn.reports.figures import TITLES

    return list(TITLES)


@pytest.mark.parametrize("name", _names())
def test_the_gallery_and_getting_started_cover_every_figure(name):
    number = int(re.match(r"fig(\d+)_", name).group(1))
    scripts = list((DOCS / "examples").glob(f"plot_fig{number:02d}_*.py"))
    assert len(scripts) == 1, (name, scripts)
    assert f"`{name}`" in (DOCS / "getting-started.md").read_text(encoding="utf-8")


#: The figures of issues 25 and 26, which are not ``figures``' own: every plotting function
#: of the closed-loop module, and the time-optimal profile's.
GALLERY_MODULE, GALLERY_EXTRA = "control", ("plot_optimum",)


def _plotters() -> list[str]:
    import importlib
    import inspect

    mod = importlib.import_module(f"tetherdyn.plots.{GALLERY_MODULE}")
    names = [n for n, f in vars(mod).items() if n.startswith("plot_")
             and inspect.isfunction(f) and f.__module__ == mod.__name__]
    return [*names, *GALLERY_EXTRA]


def _drawn_by(name: str, texts: dict[str, str]) -> list[str]:
    """The gallery scripts (of ``texts``: file name -> source) that call ``name``."""
    return [f for f, text in texts.items() if re.search(rf"\b{name}\(", text)]


def test_the_call_pattern_needs_a_call():
    texts = {"a.py": "from x import plot_optimum\nfig = plot_optimum(opt, e)",
             "b.py": "from x import plot_optimum  # imported, never drawn"}
    assert _drawn_by("plot_optimum", texts) == ["a.py"]


@pytest.mark.parametrize("name", _plotters())
def test_the_gallery_draws_the_closed_loop_and_time_optimal_figures(name):
    texts = {p.name: p.read_text(encoding="utf-8")
             for p in sorted((DOCS / "examples").rglob("plot_*.py"))}
    scripts = _drawn_by(name, texts)
    assert scripts, f"no gallery script draws {name}"
    started = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    assert all(s.removesuffix(".py") in started for s in scripts), scripts


def test_the_remote_pattern_finds_a_cdn_script():
    page = ('<script src="https://cdn.jsdelivr.net/npm/mathjax@4/tex-mml-chtml.js"></script>'
            '<link rel="stylesheet" href="https://cdn.datatables.net/x/y.min.css"/>'
            '<a href="https://www.sphinx-doc.org/">Sphinx</a>')
    assert len(REMOTE.findall(page)) == 2  # a plain link is no fetch


def test_scheduler_addresses_render_as_code_not_links():
    # docutils makes a link of any scheme://... in plain text (a --help text, a docstring)
    nodes = pytest.importorskip("docutils.nodes")
    import sys

    sys.path.insert(0, str(DOCS / "_ext"))
    from tetherdyn_docs import unlink_addresses

    para = nodes.paragraph()
    para += nodes.reference("tcp://HOST:PORT", "tcp://HOST:PORT", refuri="tcp://HOST:PORT")
    para += nodes.reference("https://dask.org", "https://dask.org", refuri="https://dask.org")
    doc = nodes.document(None, None)
    doc += para
    unlink_addresses(None, doc)
    assert [r["refuri"] for r in doc.findall(nodes.reference)] == ["https://dask.org"]
    assert [n.astext() for n in doc.findall(nodes.literal)] == ["tcp://HOST:PORT"]


@pytest.mark.slow
@pytest.mark.skipif(not (BUILT / "index.html").exists(),
                    reason="the docs are not built (.ci/run builds them before the slow tests)")
def test_the_built_docs_fetch_nothing_from_the_network():
    pages = sorted(BUILT.rglob("*.html"))
    assert len(pages) > 20
    remote = {str(p.relative_to(BUILT)): REMOTE.findall(p.read_text(encoding="utf-8",
                                                                    errors="replace"))
              for p in pages}
    assert not {k: v for k, v in remote.items() if v}
    # an address is no link (tcp://HOST:PORT in the CLI reference and docstrings)
    assert not [str(p) for p in pages if 'href="tcp://' in p.read_text(encoding="utf-8")]
    theory = (BUILT / "theory.html").read_text(encoding="utf-8")
    script = re.search(r"<script[^>]+src=\"([^\"]*mathjax[^\"]*)\"", theory)
    assert script and not script.group(1).startswith("http"), script
    assert (BUILT / "theory.html").parent.joinpath(script.group(1)).resolve().exists()
