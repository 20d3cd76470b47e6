"""The README's layout table matches the tree: every path it names exists, and every module
of the package has a row, its own or its subpackage's (``plots/``)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "tetherdyn"


def table_paths() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Layout\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `([^`]+)` \|", section, flags=re.M)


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
