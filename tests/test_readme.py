"""The README is a front page (issue 24): at most 300 lines, and every relative link in it
(Markdown links and images) names a file or folder of the repository."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 300
#: ``[text](target)`` and ``![alt](target)``; the target up to a space, ``)`` or ``#``.
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s#]*)(?:#[^)\s]*)?(?:\s+\"[^\"]*\")?\)")


def relative_targets(text: str) -> list[str]:
    """The link targets that are paths in the repository (not URLs, not in-page anchors)."""
    return [t for t in LINK.findall(text) if t and not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def test_the_link_pattern_finds_paths_and_skips_urls():
    text = ("[a](docs/a.md) ![b](docs/b.png) [c](docs/c.md#part) [d](https://x.org/y) "
            "[e](#anchor) [f](mailto:x@y.z)")
    assert relative_targets(text) == ["docs/a.md", "docs/b.png", "docs/c.md"]


def test_the_readme_has_at_most_300_lines():
    n = len(README.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines; move the detail into docs/"


def test_every_relative_link_of_the_readme_exists():
    targets = relative_targets(README.read_text(encoding="utf-8"))
    assert len(targets) > 10
    missing = [t for t in targets if not (ROOT / t).exists()]
    assert not missing, missing


def test_the_readme_points_nowhere_outside_the_repository():
    text = README.read_text(encoding="utf-8")
    assert "../" not in text


#: The quick start's two commands, byte for byte (a fresh clone runs exactly these).
QUICK_START = (
    "python3 -m venv .venv && .venv/bin/pip install . && .venv/bin/tetherdyn figures --out figures",
    "python3 -m venv .venv && .venv/bin/pip install '.[test]' && .venv/bin/python -m pytest",
)


def test_the_readme_keeps_the_two_quick_start_commands():
    lines = README.read_text(encoding="utf-8").splitlines()
    for command in QUICK_START:
        assert command in lines, command
