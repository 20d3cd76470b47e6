"""Issue 29, the documentation: the gallery and "Getting started" cover every figure the
``figures`` command makes, and the built site loads nothing from the network (MathJax from
the site itself, no CDN script or style sheet), so it reads offline."""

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


def test_the_remote_pattern_finds_a_cdn_script():
    page = ('<script src="https://cdn.jsdelivr.net/npm/mathjax@4/tex-mml-chtml.js"></script>'
            '<link rel="stylesheet" href="https://cdn.datatables.net/x/y.min.css"/>'
            '<a href="https://www.sphinx-doc.org/">Sphinx</a>')
    assert len(REMOTE.findall(page)) == 2  # a plain link is no fetch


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
    theory = (BUILT / "theory.html").read_text(encoding="utf-8")
    script = re.search(r"<script[^>]+src=\"([^\"]*mathjax[^\"]*)\"", theory)
    assert script and not script.group(1).startswith("http"), script
    assert (BUILT / "theory.html").parent.joinpath(script.group(1)).resolve().exists()
