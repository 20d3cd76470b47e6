"""The public API is discoverable: every name in ``__all__`` and ``dir()`` resolves, lazily
where it pulls numba, zarr or xarray."""

import re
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


def _api_tasks():
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "_ext"))
    import tetherdyn_docs

    return tetherdyn_docs


def test_the_api_reference_lists_every_name_by_task_and_each_entry_resolves():
    # docs/api: by task; an entry that moved or a td name in no section fails here first
    import importlib

    docs = _api_tasks()
    entries = [n for _k, _t, _w, names, _r in docs.API_TASKS for n in names]
    public = {n for n in tetherdyn.__all__ if not n.startswith("_")}
    assert public <= set(entries), sorted(public - set(entries))
    for entry in entries:
        module, _, name = f"tetherdyn.{entry}".rpartition(".")
        assert getattr(importlib.import_module(module), name) is not None, entry


def test_every_module_has_a_task_in_the_api_reference():
    import pkgutil

    docs = _api_tasks()
    assert docs.api_task("tetherdyn.not_a_package.x") == ""  # the rule can fail
    modules = [m.name for m in pkgutil.walk_packages(tetherdyn.__path__, "tetherdyn.")
               if not any(p.startswith("_") for p in m.name.split("."))
               and not m.name.startswith("tetherdyn.cli")]
    assert len(modules) > 50
    assert not [m for m in modules if docs.api_task(m) == ""]


def test_the_design_module_no_longer_re_exports_and_its_old_names_warn():
    """``tetherdyn.mission.design`` lists only what it defines; each name it used to
    re-export still imports from it until 0.2, with a DeprecationWarning naming its home,
    and is that module's object."""
    import importlib

    from tetherdyn.mission import design as module

    assert set(module.__all__) == {"DEPRECATED_KEYS_NOTE", "MAX_SAMPLES_PER_UNIT",
                                   "RAMP_SAMPLES", "Design", "design"}
    for name, home in module.MOVED.items():
        with pytest.warns(DeprecationWarning, match=rf"design\.{name} is deprecated and will "
                          rf"be removed in tetherdyn 0\.2; import it from {home}$"):
            got = getattr(module, name)
        assert got is getattr(importlib.import_module(home), name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        module.nothing  # noqa: B018


@pytest.mark.parametrize("name", ["tetherdyn.core.equilibria", "tetherdyn.core.laws",
                                  "tetherdyn.dynamics.trajectory", "tetherdyn.explore.app",
                                  "tetherdyn.core.table", "tetherdyn.maps.api",
                                  "tetherdyn.maps.spatial", "tetherdyn.maps.spatial_inputs",
                                  "tetherdyn.mission.design", "tetherdyn.reports.report_page"])
def test_no_module_re_exports_and_each_moved_name_warns_once_with_its_home(name):
    """Issue 24: no re-export facades. A module's ``__all__`` lists only what it defines
    (checked on the parsed source); each name of its ``MOVED`` is not one of its globals,
    imports from it with a DeprecationWarning that names its home, and is the home's."""
    import ast
    import importlib
    from pathlib import Path

    if name.endswith(".app"):
        pytest.importorskip("panel")
    module = importlib.import_module(name)
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    imported = {a.asname or a.name for n in tree.body if isinstance(n, ast.ImportFrom)
                for a in n.names}
    assert not set(getattr(module, "__all__", ())) & imported, name
    for moved, target in vars(module).get("MOVED", {}).items():
        assert moved not in vars(module), moved
        home, _, renamed = target.partition(":")  # "module:new_name": a renamed name
        where = f"use {home}.{renamed}" if renamed else f"import it from {home}"
        with pytest.warns(DeprecationWarning, match=rf"^{name}\.{moved} is deprecated and "
                          rf"will be removed in tetherdyn 0\.2; {where}$"):
            got = getattr(module, moved)
        assert got is getattr(importlib.import_module(home), renamed or moved)


def test_every_folded_module_imports_by_its_old_name_with_a_warning_naming_its_home():
    """Issue 24: modules sized by their concept. A module folded into another has no file
    left, and its old name imports until 0.2, as its home, with a DeprecationWarning; the
    home keeps its own name and spec."""
    import importlib
    import importlib.util
    from pathlib import Path

    from tetherdyn._lazy import MOVED_MODULES

    assert MOVED_MODULES
    package = Path(tetherdyn.__file__).parent
    for old, home in MOVED_MODULES.items():
        sys.modules.pop(old, None)
        assert not (package / (old.removeprefix("tetherdyn.").replace(".", "/") + ".py")).exists()
        with pytest.warns(DeprecationWarning, match=rf"^module {old} is deprecated and will be "
                          rf"removed in tetherdyn 0\.2; import {home}$"):
            module = importlib.import_module(old)
        assert module is importlib.import_module(home)
        assert module.__name__ == module.__spec__.name == home
        sys.modules.pop(old, None)


def _defined_names(path):
    """Top-level names a module defines (def, class, assignment, also under if/try)."""
    import ast

    out = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        for n in ast.walk(node) if isinstance(node, (ast.If, ast.Try)) else [node]:
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                out.add(n.name)
            elif isinstance(n, (ast.Assign, ast.AnnAssign)):
                targets = n.targets if isinstance(n, ast.Assign) else [n.target]
                out.update(e.id for t in targets for e in ast.walk(t) if isinstance(e, ast.Name))
    return out


#: ``from M import names`` statements (one line, or parenthesised), anywhere in a file: in
#: code at any depth and in the scripts the tests run as subprocesses.
IMPORT_FROM = re.compile(r"^[ \t]*from (\.*[\w.]*) import (\([^)]*\)|[^\n]*)", re.M)


def test_every_import_names_what_its_module_defines():
    """Issue 24: no re-export facades. Every ``from tetherdyn.M import name`` in the package,
    the tests, the docs and the benchmarks (relative ones too) takes ``name`` from the module
    that defines it; only a package's ``__init__`` gathers names (and a deprecated name is
    never imported by the project itself)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    src = root / "src"

    def module_file(dotted):
        p = src / dotted.replace(".", "/")
        return None if (p / "__init__.py").exists() else p.with_suffix(".py")

    defined, wrong = {}, []
    files = [f for d in ("src", "tests", "docs", "benchmarks") for f in (root / d).rglob("*.py")
             if not {"_build", "auto_examples", "jupyter_execute"} & set(f.parts)]
    assert len(files) > 200
    for f in files:
        package = (list(f.relative_to(src).parts[:-1]) if f.is_relative_to(src) else None)
        for m in IMPORT_FROM.finditer(f.read_text(encoding="utf-8")):
            target, level = m.group(1).lstrip("."), len(m.group(1)) - len(m.group(1).lstrip("."))
            if level and package is None:
                continue
            base = package[:len(package) - level + 1] if level else []
            module = ".".join(base + ([target] if target else []))
            path = module_file(module) if module.startswith("tetherdyn") else None
            if path is None or not path.exists():
                continue
            if module not in defined:
                defined[module] = _defined_names(path)
            names = defined[module]
            imported = m.group(2).split("#")[0] if "(" not in m.group(2) else m.group(2)
            for item in re.sub(r"#[^\n]*", "", imported).strip("()").split(","):
                name = item.split(" as ")[0].strip()
                if name and name not in names:
                    line = f.read_text(encoding="utf-8")[:m.start()].count("\n") + 1
                    wrong.append(f"{f.relative_to(root)}:{line}: {name} from {module}")
    assert not wrong, "\n".join(wrong)
