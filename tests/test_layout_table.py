"""The layout table (``docs/layout.md``) matches the tree: every path it names exists, and
every module of the package has a row, its own or its subpackage's (``plots/``)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "tetherdyn"
LAYOUT = ROOT / "docs" / "layout.md"


def table_paths(text: str | None = None) -> list[str]:
    """The first column of the table's rows: ``| `path` | concept |``."""
    text = LAYOUT.read_text(encoding="utf-8") if text is None else text
    return re.findall(r"^\| `([^`]+)` \|", text, flags=re.M)


def test_the_row_pattern_reads_a_row_and_skips_the_header():
    text = "| module | concept |\n| --- | --- |\n| `maps/api.py` | maps |\nprose `x/` |\n"
    assert table_paths(text) == ["maps/api.py"]


def test_every_row_names_a_real_path():
    paths = table_paths()
    assert len(paths) > 20
    missing = [p for p in paths if not (PACKAGE / p).exists()]
    assert not missing, missing


def test_every_module_has_a_row():
    rows = set(table_paths())
    uncovered = []
    for f in sorted(PACKAGE.rglob("*.py")):
        rel = f.relative_to(PACKAGE).as_posix()
        if f.name.startswith("_") or "/" not in rel:
            continue  # private helpers and the top-level modules are not layout rows
        if rel not in rows and rel.split("/")[0] + "/" not in rows:
            uncovered.append(rel)
    assert not uncovered, uncovered
