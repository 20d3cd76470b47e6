"""Sphinx configuration of the tetherdyn documentation.

Build with ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` after
``pip install '.[docs]'``. Every tutorial notebook is executed and every gallery script run
during the build, so a broken example fails it.
"""

from __future__ import annotations

import inspect
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")  # no display on CI or a headless machine

HERE = Path(__file__).resolve().parent
# Document the source tree next to this folder (an installed copy works the same way).
SRC = str(HERE.parent / "src")
sys.path.insert(0, SRC)
# ... and in the kernels that execute the tutorials
os.environ["PYTHONPATH"] = os.pathsep.join(
    [SRC, *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])
sys.path.insert(0, str(HERE / "_ext"))

from tetherdyn_docs import figure_scraper, process_docstring  # noqa: E402

import tetherdyn  # noqa: E402

project = "tetherdyn"
author = "the tetherdyn developers"
copyright = "2026, the tetherdyn developers"
release = version = tetherdyn.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "sphinx_gallery.gen_gallery",
    "sphinx_click",
]

exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints", "jupyter_execute", "examples",
                    "auto_examples/*.ipynb", "auto_examples/*.py"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"

html_theme = "pydata_sphinx_theme"
html_title = f"tetherdyn {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}
html_static_path: list[str] = []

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
nb_execution_mode = "force"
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
}

# --- API pages, generated from the package at build time ------------------------------

#: Modules with a page in the API reference, and the heading of each.
API_MODULES = {
    "tetherdyn.core.model": "Model: right-hand side, tension, energy",
    "tetherdyn.core.laws": "Length laws",
    "tetherdyn.core.equilibria": "Equilibria and their type",
    "tetherdyn.dynamics.trajectory": "Single trajectories",
    "tetherdyn.dynamics.portrait": "Phase portraits and reel-in runs",
    "tetherdyn.core.spatial": "The 3-D dumbbell's model (unit vector, E3, tension)",
    "tetherdyn.dynamics.spatial": "3-D trajectories",
    "tetherdyn.dynamics.spatial_result": "3-D trajectories: the result",
    "tetherdyn.dynamics.spatial_segment": "3-D trajectories: one segment of the length law",
    "tetherdyn.dynamics.amplification": "Out-of-plane amplification",
    "tetherdyn.maps.api": "Retrieval maps",
    "tetherdyn.maps.boundary": "Class boundaries",
    "tetherdyn.maps.outputs": "Map files: formats, checks, write and open",
    "tetherdyn.maps.engines": "Engines: local threads and Dask",
    "tetherdyn.maps.sinks": "Sinks: where the engines put chunks",
    "tetherdyn.maps.store": "The Zarr sink (streamed, resumable)",
    "tetherdyn.maps.schema": "The map Dataset's schema",
    "tetherdyn.maps.spec": "Map and sweep specifications",
    "tetherdyn.maps.inputs": "Map and sweep inputs",
    "tetherdyn.maps.criteria": "Classification criteria",
    "tetherdyn.maps.block": "One block: fast and accuracy passes",
    "tetherdyn.maps.accessor": "The ds.tetherdyn accessor of map Datasets",
    "tetherdyn.maps.units": "Units of the map and sweep summaries",
    "tetherdyn.files.atomic": "Atomic files and output folders",
    "tetherdyn.files.locks": "One writer per output",
    "tetherdyn.maps.kernels": "Compiled kernels",
    "tetherdyn.maps.splitting": "Splitting methods of the fast pass",
    "tetherdyn.maps.reference": "Compiled DOP853 reference",
    "tetherdyn.maps.lawcodes": "Length laws in the kernels",
    "tetherdyn.core.slack": "Exact tension minimum and slack",
    "tetherdyn.core.scaling": "Scaling: SI and nondimensional",
    "tetherdyn.mission.design": "Mission design",
    "tetherdyn.mission.units": "Units at the edge",
    "tetherdyn.mission.unit_tables": "Units of JSON results",
    "tetherdyn.mission.presets": "Mission presets",
    "tetherdyn.mission.config": "Design inputs in layers (preset, config file, flags)",
    "tetherdyn.mission.dispersion": "Monte Carlo dispersions",
    "tetherdyn.mission.dispersion_result": "Dispersions: the results",
    "tetherdyn.mission.dispersion_sampling": "Dispersions: error model and samples",
    "tetherdyn.mission.dispersion_outcomes": "Dispersions: outcomes and statistics",
    "tetherdyn.mission.dispersion_planar": "Dispersions: the planar engine",
    "tetherdyn.mission.dispersion_kernels": "Dispersions: the planar engine's kernels",
    "tetherdyn.mission.dispersion_spatial": "Dispersions: the 3-D engine",
    "tetherdyn.mission.dispersion_spatial_kernels": "Dispersions: the 3-D engine's kernels",
    "tetherdyn.reports.design_report": "Design report: the folder, the PDF",
    "tetherdyn.reports.report_page": "Design report: the page model",
    "tetherdyn.reports.report_sections": "Design report: decision, laws, fastest, dispersion",
    "tetherdyn.reports.rendering": "HTML rendering (Jinja2)",
    "tetherdyn.reports.figures": "The figures job",
    "tetherdyn.fidelity": "Higher-fidelity models",
    "tetherdyn.fidelity.manoeuvre": "Higher fidelity: the manoeuvre in SI units",
    "tetherdyn.fidelity.gravity": "Higher fidelity: gravity with J2",
    "tetherdyn.fidelity.runs": "Higher fidelity: one run and its result",
    "tetherdyn.fidelity.compare": "Higher fidelity: comparison with the dumbbell",
    "tetherdyn.fidelity.inertial": "Higher fidelity: inertial two-mass model (J2)",
    "tetherdyn.fidelity.eccentric": "Higher fidelity: eccentric orbit",
    "tetherdyn.fidelity.elastic": "Higher fidelity: elastic tether",
    "tetherdyn.plots": "Plotting",
    "tetherdyn.plots.design": "Plotting: mission design",
    "tetherdyn.plots.fidelity": "Plotting: higher fidelity",
}


#: Packages whose page only links to the members' own module pages.
LINK_ONLY = {"tetherdyn.fidelity"}


def _public(module) -> list[tuple[str, object]]:
    """Functions and classes defined in ``module`` (or listed in its ``__all__``)."""
    names = getattr(module, "__all__", None)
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
    for modname, title in API_MODULES.items():
        mod = importlib.import_module(modname)
        members = _public(mod)
        short = modname.removeprefix("tetherdyn.")
        lines = [f"``{short}``: {title}", "=" * (len(short) + len(title) + 6), "",
                 f".. currentmodule:: {modname}", "",
                 f".. automodule:: {modname}", "   :no-members:", ""]
        linked = modname in LINK_ONLY
        if members and linked:
            lines += [f"- :py:obj:`{name} <{obj.__module__}.{name}>`: {_summary(obj)}"
                      for name, obj in members]
            lines += [""]
        elif members:
            lines += [".. autosummary::", "   :nosignatures:", ""]
            lines += [f"   {name}" for name, _ in members]
            lines += [""]
        for name, obj in members if not linked else []:
            kind = "autoclass" if inspect.isclass(obj) else "autofunction"
            # plots re-exports its functions: they are documented under tetherdyn.plots,
            # which is how users import them
            lines += [f".. {kind}:: {modname}.{name}", ""]
        text = "\n".join(lines)
        page = out / f"{modname}.rst"
        if not page.exists() or page.read_text() != text:
            page.write_text(text)
        pages.append(modname)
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


def setup(app) -> None:
    app.connect("builder-inited", write_api_pages)
    app.connect("missing-reference", resolve_reexports)
    # before numpydoc (priority 500), on the raw docstring
    app.connect("autodoc-process-docstring", process_docstring, priority=100)
