"""Small modules named after their concepts (issue 15): none over MAX_LINES lines, counting
docstrings and comments. A module that grows past it is split along a concept, not trimmed."""

from pathlib import Path

#: The ceiling of one module, in lines.
MAX_LINES = 400
PACKAGE = Path(__file__).resolve().parents[1] / "src" / "tetherdyn"


def test_no_module_over_the_ceiling():
    sizes = {f.relative_to(PACKAGE).as_posix(): len(f.read_text().splitlines())
             for f in PACKAGE.rglob("*.py")}
    assert len(sizes) > 100
    over = {name: n for name, n in sizes.items() if n > MAX_LINES}
    assert not over, over
