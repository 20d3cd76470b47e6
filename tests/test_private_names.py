"""No private name crosses a package boundary (issue 24): a module of one ``tetherdyn``
subpackage imports from another only public names of public modules. The check parses
every module's imports (absolute and relative) and fails on a new crossing; the package's
own top-level helpers (``tetherdyn._version``, ``tetherdyn._lazy``) are the root's, shared
by every subpackage, and not a crossing."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
#: The root package's own private modules, shared by every subpackage.
ROOT_HELPERS = {"tetherdyn._version", "tetherdyn._lazy"}


def _private(part: str) -> bool:
    return part.startswith("_") and not part.startswith("__")


def crossings(src: Path = SRC) -> list[tuple[str, str, str]]:
    """(importing module, imported module, name) of every private name imported from
    another subpackage, or from a private module of another subpackage."""
    out = []
    for path in sorted((src / "tetherdyn").rglob("*.py")):
        parts = path.relative_to(src).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        package = ".".join(parts[:2]) if len(parts) > 2 else module
        here = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = here.rsplit(".", node.level - 1)[0] if node.level > 1 else here
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            if not target.startswith("tetherdyn.") or target in ROOT_HELPERS:
                continue
            target_package = ".".join(target.split(".")[:2])
            if target_package == package:
                continue
            for alias in node.names:
                full = f"{target}.{alias.name}"
                if _private(alias.name) or any(_private(p) for p in target.split(".")[1:]):
                    out.append((module, target, alias.name))
                elif full.split(".")[1:2] and _private(full.split(".")[-1]):
                    out.append((module, target, alias.name))
    return out


def test_the_check_finds_a_crossing(tmp_path):
    pkg = tmp_path / "tetherdyn"
    (pkg / "a").mkdir(parents=True)
    (pkg / "b").mkdir()
    for p in (pkg, pkg / "a", pkg / "b"):
        (p / "__init__.py").write_text("")
    (pkg / "a" / "m.py").write_text("from tetherdyn.b.n import _hidden, shown\n"
                                    "from ..b._priv import x\nfrom . import _own\n")
    (pkg / "b" / "n.py").write_text("_hidden = shown = 1\n")
    assert crossings(tmp_path) == [("tetherdyn.a.m", "tetherdyn.b.n", "_hidden"),
                                   ("tetherdyn.a.m", "tetherdyn.b._priv", "x")]


def test_no_private_name_crosses_a_package():
    found = crossings()
    assert not found, "private names imported across packages:\n" + "\n".join(
        f"  {m} imports {n} from {t}" for m, t, n in found)
