"""Sphinx configuration of the tetherdyn documentation.

Build with ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` after
``pip install '.[docs]'``. Every tutorial notebook is executed and every gallery script run
during the build, so a broken example fails it.
"""

from __future__ import annotations

import inspect
import os
import re
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")  # no display on CI or a headless machine

HERE = Path(__file__).resolve().parent


def source_root() -> str:
    """The folder to document, and to run the tutorials from: an installed tetherdyn whose
    files are byte for byte this checkout's (CI's ``pip install .``), so that the tutorials
    load the kernels the test suite compiled into that copy's numba cache instead of
    compiling them all again; otherwise the checkout's ``src`` (an edited tree, an editable
    install, or nothing installed)."""
    import hashlib
    import importlib.util

    src = HERE.parent / "src"
    spec = importlib.util.find_spec("tetherdyn")  # src is not on sys.path yet
    if spec is None or spec.origin is None:
        return str(src)
    installed = Path(spec.origin).resolve().parent
    if installed == (src / "tetherdyn").resolve():
        return str(src)

    def digest(package: Path) -> bytes:
        h = hashlib.blake2b()
        for f in sorted(package.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts:
                h.update(f.relative_to(package).as_posix().encode() + b"\0" + f.read_bytes())
        return h.digest()

    return str(installed.parent) if digest(installed) == digest(src / "tetherdyn") else str(src)


SRC = source_root()
sys.path.insert(0, SRC)
# ... and in the kernels that execute the tutorials
os.environ["PYTHONPATH"] = os.pathsep.join(
    [SRC, *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])
sys.path.insert(0, str(HERE / "_ext"))

from tetherdyn_docs import (  # noqa: E402
    API_TASKS,
    NotebookPool,
    api_task,
    figure_scraper,
    process_docstring,
    unlink_addresses,
)

import tetherdyn  # noqa: E402

project = "tetherdyn"
author = "the tetherdyn developers"
copyright = "2026, the tetherdyn developers"
release = version = tetherdyn.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # each documented function and class links to its highlighted source, in the site
    "sphinx.ext.viewcode",
    # MathJax copied into _static and loaded from there: no CDN, so the math renders offline
    "sphinx-mathjax-offline",
    "numpydoc",
    "myst_nb",
    "sphinx_gallery.gen_gallery",
    "sphinx_click",
]

exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints", "jupyter_execute", "examples",
                    "auto_examples/**.ipynb", "auto_examples/**.py",
                    # sphinx-gallery's timing pages load DataTables from a CDN: not written
                    "sg_execution_times.rst", "auto_examples/sg_execution_times.rst"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"

html_theme = "pydata_sphinx_theme"
html_title = f"tetherdyn {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    # rendered once, not twice (the theme renders a template to see whether it is empty)
    "templates_skip_empty_check": ["sidebar-nav-bs.html", "sidebar-site-nav.html",
                                   "navbar-nav.html"],
}
# The theme's sidebar shows the pages below the current top-level one, so a top-level page
# without children (Theory, Performance, ...) had an empty one: those show the site's
# top-level contents instead (a short list: the whole tree on every page would cost ~40 s).
templates_path = ["_templates"]
TOP_LEVEL_PAGES = ("index", "getting-started", "theory", "cli", "performance", "layout")
html_sidebars = {"**": ["sidebar-nav-bs"], **{p: ["sidebar-site-nav"] for p in TOP_LEVEL_PAGES}}
# Code blocks and long literals scroll or wrap within the text column.
html_static_path = ["_static"]
html_css_files = ["tetherdyn.css"]

# --- autodoc / autosummary / numpydoc -------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc Parameters sections carry types and units
autosummary_generate = False  # the module pages are written below, by write_api_pages
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# sphinx_gallery_conf holds a function (the figure scraper), so Sphinx cannot cache it.
suppress_warnings = ["config.cache"]

# --- myst-nb: tutorials are MyST markdown notebooks, executed at every build ----------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
# Every notebook is executed at every build: into a cache folder made fresh for the build
# (so nothing is reused between builds), two at a time and from the start of the build
# (tetherdyn_docs.NotebookPool), while the gallery runs and the API pages are read.
nb_execution_mode = "cache"
nb_execution_cache_path = tempfile.mkdtemp(prefix="tetherdyn-docs-notebooks-")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# --- sphinx-gallery: one script per figure --------------------------------------------


sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "image_scrapers": (figure_scraper,),
    "within_subsection_order": "FileNameSortKey",
    "remove_config_comments": True,
    "download_all_examples": False,
    "abort_on_example_error": True,
    "show_memory": False,
    "plot_gallery": "True",
    # its timing pages (sg_execution_times) load jQuery and DataTables from CDNs
    "write_computation_times": False,
}

# --- API pages, generated from the package at build time ------------------------------

#: Modules left out of the API reference, with the reason.
API_EXCLUDE = {
    "tetherdyn.__main__": "``python -m tetherdyn``: the CLI, documented on the CLI page",
    # Its commands are documented from click on the CLI page (cli.rst); its classes are click
    # plumbing whose inherited click docstrings are not reST. (With its submodules.)
    "tetherdyn.cli": "the command line: the CLI page",
}


def _title(module) -> str:
    """A module page's heading: the first line of its docstring (without the full stop);
    a first line that runs on into the next is cut at its first ": "."""
    lines = (module.__doc__ or "").strip().splitlines()
    if not lines:
        raise ValueError(f"{module.__name__} has no docstring: the API reference needs one")
    first = lines[0].strip()
    continues = len(lines) > 1 and lines[1].strip() != ""
    if continues and ": " in first and not first.endswith("."):
        first = first.split(": ", 1)[0]
    package = module.__name__ if hasattr(module, "__path__") else (
        module.__name__.rpartition(".")[0])
    return _full_relative(first.rstrip("."), package)


def api_modules() -> list[tuple[str, bool]]:
    """(name, is a package) of every public module of tetherdyn, found by walking the
    package: a split or a new module gets its page without an edit here. A name with a
    component starting with "_" is private and has none."""
    import pkgutil

    found = [(m.name, m.ispkg) for m in pkgutil.walk_packages(tetherdyn.__path__, "tetherdyn.")
             if not any(part.startswith("_") for part in m.name.split("."))
             and not any(m.name == x or m.name.startswith(x + ".") for x in API_EXCLUDE)]
    return sorted(found)


def _public(module, package: bool) -> list[tuple[str, object]]:
    """Functions and classes of ``module``: for a package, those in its ``__all__`` (each
    documented on its own module's page); for a module, those defined in it (its
    ``__all__`` may re-export names documented elsewhere)."""
    names = getattr(module, "__all__", None) if package else None
    out = []
    for name, obj in vars(module).items() if names is None else (
            (n, getattr(module, n)) for n in names):
        # numba's compiled functions are dispatchers that wrap the Python function
        func = getattr(obj, "py_func", obj)
        if name.startswith("_") or not (inspect.isfunction(func) or inspect.isclass(obj)):
            continue
        if names is None and getattr(func, "__module__", None) != module.__name__:
            continue
        out.append((name, obj))
    return out


def _summary(obj: object) -> str:
    doc = inspect.getdoc(getattr(obj, "py_func", obj)) or ""
    line = doc.strip().split("\n\n")[0].replace("\n", " ")
    return line.replace("|", "\\|")


def write_api_pages(app) -> None:
    import importlib

    out = HERE / "api" / "generated"
    out.mkdir(parents=True, exist_ok=True)
    pages = []
    for modname, package in api_modules():
        mod = importlib.import_module(modname)
        title = _title(mod)
        members = _public(mod, package)
        short = modname.removeprefix("tetherdyn.")
        lines = [f"``{short}``: {title}", "=" * (len(short) + len(title) + 6), "",
                 f".. currentmodule:: {modname}", "",
                 f".. automodule:: {modname}", "   :no-members:", ""]
        linked = package  # a package's page links to its members' module pages
        # A list of links with each first line (an autosummary table per page cost ~10 s
        # of the build, for the same content).
        if members:
            lines += [f"- :py:obj:`{name} <{obj.__module__ if linked else modname}.{name}>`: "
                      f"{_summary(obj)}" for name, obj in members]
            lines += [""]
        for name, obj in members if not linked else []:
            kind = "autoclass" if inspect.isclass(obj) else "autofunction"
            lines += [f".. {kind}:: {modname}.{name}", ""]
        text = "\n".join(lines)
        page = out / f"{modname}.rst"
        if not page.exists() or page.read_text() != text:
            page.write_text(text)
        pages.append(modname)
    # The sections by task (api/index.rst includes them): each its entry points, as an
    # autosummary table, and the pages of its modules.
    text = "\n".join(api_sections(pages))
    page = out / "tasks.rst.inc"
    if not page.exists() or page.read_text() != text:
        page.write_text(text)
    for stale in out.glob("tetherdyn.*.rst"):  # a module removed or renamed
        if stale.stem not in pages:
            stale.unlink()
    # The package's own namespace: what ``import tetherdyn as td`` gives.
    rows = []
    for name in tetherdyn.__all__:
        if name.startswith("_"):
            continue
        obj = getattr(tetherdyn, name)
        # a subpackage (td.plots) links to its own page
        target = obj.__name__ if inspect.ismodule(obj) else f"{obj.__module__}.{name}"
        rows.append(f"   * - :py:obj:`td.{name} <{target}>`\n"
                    f"     - {_summary(obj)}")
    index = ["The ``tetherdyn`` namespace", "===========================", "",
             "``import tetherdyn as td`` gives these names; each links to its page.", "",
             ".. list-table::", "   :widths: 25 75", "   :header-rows: 1", "",
             "   * - name", "     - what it is", *rows, ""]
    text = "\n".join(index)
    page = out / "namespace.rst"
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


def api_sections(pages: list[str]) -> list[str]:
    """reST of the API reference by task (:data:`tetherdyn_docs.API_TASKS`): per task, a
    heading, what it is for, an autosummary table of its entry points (``td.NAME`` for the
    package's own names) and a toctree of its modules' pages. Every name of
    ``tetherdyn.__all__`` must be in a task: one that is not fails the build."""
    listed = {n for _k, _t, _w, names, _r in API_TASKS for n in names}
    missing = sorted(n for n in tetherdyn.__all__ if not n.startswith("_") and n not in listed)
    if missing:
        raise ValueError(f"tetherdyn.{missing[0]} is in no section of the API reference: add "
                         "it to API_TASKS in docs/_ext/tetherdyn_docs.py")
    by_task: dict[str, list[str]] = {}
    for name in pages:
        by_task.setdefault(api_task(name), []).append(name)
    lines = [".. currentmodule:: tetherdyn", ""]
    sections = [(k, t, w, n) for k, t, w, n, _r in API_TASKS]
    sections.append(("", "Other modules", "Modules no section names yet.", []))
    for key, title, what, names in sections:
        modules = by_task.get(key, [])
        if not modules and not names:
            continue
        lines += [f".. _api-{key or 'other'}:", "", title, "-" * len(title), "", what, ""]
        if names:
            lines += [".. autosummary::", "   :nosignatures:", "",
                      *(f"   {n}" for n in names), ""]
        if modules:
            lines += ["Modules:", "", ".. toctree::", "   :maxdepth: 1", "",
                      *(f"   generated/{m}" for m in modules), ""]
    return lines


def resolve_reexports(app, env, node, contnode):
    """Link ``tetherdyn.NAME`` (and ``tetherdyn.plots.NAME``, ...) to where NAME is
    documented: its defining module's page."""
    import importlib

    target = node.get("reftarget", "")
    if node.get("refdomain") != "py" or not target.startswith("tetherdyn."):
        return None
    modname, _, name = target.rpartition(".")
    try:
        obj = getattr(importlib.import_module(modname), name)
    except (ImportError, AttributeError):
        return None
    home = getattr(getattr(obj, "py_func", obj), "__module__", modname)
    if home == modname:
        return None
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node.get("refdoc"), app.builder, node["reftype"],
                               f"{home}.{name}", node, contnode)


_RELATIVE_MOD = re.compile(r":mod:`(~?)\.([A-Za-z_][A-Za-z0-9_.]*)`")


def _full_relative(text: str, package: str) -> str:
    """``:mod:`.x``` in ``text`` written out as ``:mod:`~package.x``` where that module
    exists."""
    import importlib.util

    def full(m: re.Match) -> str:
        target = f"{package}.{m.group(2)}"
        try:
            found = importlib.util.find_spec(target) is not None
        except (ImportError, ValueError):
            found = False
        return f":mod:`{m.group(1) or '~'}{target}`" if found else m.group(0)

    return _RELATIVE_MOD.sub(full, text) if package else text


def relative_modules(app, what, name, obj, options, lines) -> None:
    """``:mod:`.x``` in a docstring means module x of the same package, as a relative import
    does: write it out in full (``.x`` alone is a suffix search in Sphinx, ambiguous once
    two packages have an ``x``, e.g. ``core.search`` and ``mission.search``)."""
    module = name if what == "module" else getattr(obj, "__module__", None) or ""
    package = module if what == "module" and hasattr(obj, "__path__") else (
        module.rpartition(".")[0])
    lines[:] = [_full_relative(line, package) for line in lines]


def setup(app) -> None:
    notebooks = NotebookPool(workers=2)
    # before sphinx-gallery runs the gallery (priority 500), so that both run together
    app.connect("builder-inited", notebooks.start, priority=100)
    app.connect("source-read", notebooks.wait)
    app.connect("build-finished", notebooks.finish)
    app.connect("builder-inited", write_api_pages)
    app.connect("doctree-read", unlink_addresses)
    app.connect("missing-reference", resolve_reexports)
    # before numpydoc (priority 500), on the raw docstring
    app.connect("autodoc-process-docstring", process_docstring, priority=100)
    app.connect("autodoc-process-docstring", relative_modules, priority=90)
