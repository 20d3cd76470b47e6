"""Build helpers of the tetherdyn docs: a figure scraper and plain-text docstring fixes.

Kept in a module (not in ``conf.py``) so that Sphinx can pickle the configuration.
"""

from __future__ import annotations

import re
from typing import Any

# --- sphinx-gallery -------------------------------------------------------------------

_SAVED: set[int] = set()


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Save the matplotlib Figures an example made.

    tetherdyn's plotting functions build :class:`matplotlib.figure.Figure` objects directly
    (no pyplot, so no GUI backend), which the default scraper cannot see: this one saves
    every Figure bound to a variable of the example that it has not saved yet.
    """
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    figs = [v for v in block_vars["example_globals"].values()
            if isinstance(v, Figure) and id(v) not in _SAVED]
    paths = []
    for fig, path in zip(figs, block_vars["image_path_iterator"], strict=False):
        fig.savefig(path, dpi=110)
        _SAVED.add(id(fig))
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


# --- docstrings -----------------------------------------------------------------------

#: numpydoc section names: their content is numpydoc's to parse, and left as it is.
NUMPYDOC_SECTIONS = {"parameters", "returns", "yields", "receives", "raises", "warns",
                     "other parameters", "attributes", "methods", "see also", "notes",
                     "references", "examples", "warnings"}
_LIST_ITEM = re.compile(r"^(\s*)([-*+]|\d+\.|\(\w\))\s+")
_LITERAL = re.compile(r"(``.*?``|`[^`]*`_?|:\w+:`[^`]*`)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape(line: str) -> str:
    """Escape ``|`` (a substitution in reST, an absolute value in these docstrings) outside
    inline literals and roles."""
    parts = _LITERAL.split(line)
    return "".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def plain_text_blocks(lines: list[str]) -> list[str]:  # noqa: C901, PLR0915 (one line scanner: its state is the loop's)
    """Make the plain-text docstrings of the package valid reST without changing them.

    Many docstrings show equations as an indented block under a sentence (``x1' = x2``,
    tables of coefficients). In reST that is a block quote, which warns when its lines are
    not evenly indented and renders ``|x|`` or ``x*`` as markup. Such a block becomes a
    literal block (the sentence gets a ``::``), list continuations stay as they are, and
    ``|`` is escaped elsewhere. numpydoc sections (Parameters, Examples, ...) are left alone.
    """
    out: list[str] = []
    in_section = in_examples = False
    context = 0          # indentation of the running paragraph or list item text
    in_literal = False
    literal_indent = 0
    prev_blank = True
    for k, line in enumerate(lines):
        nxt = lines[k + 1] if k + 1 < len(lines) else ""
        stripped = line.strip()
        if stripped and re.fullmatch(r"-{3,}|={3,}", nxt.strip()) and not in_literal:
            in_section = stripped.lower() in NUMPYDOC_SECTIONS
            in_examples = stripped.lower() == "examples"
        if in_section:
            out.append(line if in_examples else _escape(line))
            continue
        if not stripped:
            out.append(line)
            prev_blank = True
            continue
        ind = _indent(line)
        if in_literal:
            if ind >= literal_indent:
                out.append(line)
                prev_blank = False
                continue
            in_literal = False
        if ind > context and out:
            # an indented display block: make it literal
            j = len(out) - 1
            while j >= 0 and not out[j].strip():
                j -= 1
            if j >= 0 and not out[j].rstrip().endswith("::"):
                out[j] = out[j].rstrip() + (":" if out[j].rstrip().endswith(":") else " ::")
            if not prev_blank:
                out.append("")
            in_literal, literal_indent = True, ind
            out.append(line)
            prev_blank = False
            continue
        m = _LIST_ITEM.match(line)
        if m:
            context = m.end()
        elif prev_blank or ind < context:
            context = ind
        if stripped.endswith("::"):
            # an explicit literal block follows
            out.append(_escape(line))
            j = k + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j < len(lines) and _indent(lines[j]) > ind:
                in_literal, literal_indent = True, _indent(lines[j])
            prev_blank = False
            continue
        out.append(_escape(line))
        prev_blank = False
    return out


def process_docstring(app: Any, what: str, name: str, obj: Any, options: Any,
                      lines: list[str]) -> None:
    lines[:] = plain_text_blocks(lines)


# --- the API reference by task --------------------------------------------------------

#: The API reference's sections, in order: (key, title, what it is for, the entry points
#: shown as a summary table (names after ``tetherdyn.``: ``simulate`` is ``td.simulate``;
#: a subpackage's own export where it has one, which outlives a move inside it),
#: the modules' rules (a regular expression on the name after ``tetherdyn.``)). Every name
#: of ``tetherdyn.__all__`` is in one section; a module goes to the first section whose
#: rule it matches, then to its package's default (:data:`API_PACKAGE_DEFAULT`).
API_TASKS: list[tuple[str, str, str, list[str], str]] = [
    ("simulate", "Simulate a run",
     "One reel-in (and hold) with events, exact tension and slack; the length laws it flies; "
     "the model's right-hand side, energy and amplitude on plain floats.",
     ["simulate", "SimulationResult", "make_law", "register_law", "unregister_law",
      "LengthLaw", "ExponentialLaw",
      "UniformLaw", "rhs", "tension", "energy", "amplitude",
      "dynamics.SpatialSimulationResult", "dynamics.phase_portrait"],
     r"dynamics(\.(trajectory|trajectory_result|portrait|spatial))?"
     r"|core\.(model|spatial|slack|laws|table|scaling)"),
    ("equilibria", "Equilibria",
     "The retrieval's equilibria, their true type, nullclines, and the out-of-plane motion "
     "linearised about them.",
     ["equilibria", "Equilibrium", "classify", "omega_nullcline", "theta_nullcline",
      "dynamics.amplification.amplification"],
     r"core\.(equilibria|linear)|dynamics\.amplification"),
    ("maps", "Maps and sweeps",
     "Which starts end oscillating: theta0-c~ maps, sweeps over R and omega0 (planar and "
     "3-D), class boundaries; the engines, local or on Dask.",
     ["retrieval_map", "sweep", "boundaries", "maps.spatial_map", "maps.phi_map"],
     r"maps(\.(?!control).*)?"),
    ("design", "Design and decision",
     "A mission in SI units, its design (start, stop, checks), the one decision to fly, the "
     "fastest safe reel-in, presets, units, and the design report.",
     ["Mission", "Design", "design", "fastest", "mission.preset",
      "mission.decision.decide"],
     r"mission(\.(design|spec|start_stop|search|bands|decision|envelope|config|"
     r"units))?|reports\.(design_report|report_page|"
     r"design_text|rendering)"),
    ("dispersions", "Dispersions",
     "Monte Carlo dispersions of a design: P(success) with Wilson intervals, percentiles, "
     "the fastest reel-in for a required P(fail); planar and 3-D engines.",
     ["dispersion", "Sigmas"],
     r"mission\.dispersion.*"),
    ("fidelity", "Fidelity checks",
     "The dumbbell against higher-fidelity models: inertial two-mass (J2, 3-D), eccentric "
     "orbit, elastic tether, a massive bead tether, the fidelity-gap map.",
     ["fidelity.Manoeuvre", "fidelity.compare.compare", "fidelity.simulate_inertial",
      "fidelity.simulate_elastic", "fidelity.simulate_beads", "fidelity.gap_map"],
     r"fidelity(\..*)?|reports\.validate_text"),
    ("control", "Closed-loop control",
     "Feedback laws (Rupp's tension law, rate damping): their linearisation, controlled runs "
     "and maps, closed-loop designs and their dispersions.",
     ["core.control.linearise", "maps.control.fly_controlled", "maps.control.control_map",
      "mission.control_design.design_controlled"],
     r"core\.control|maps\.control.*|mission\.control_.*|plots\.control"),
    ("optimal", "Optimal profiles",
     "The time-optimal reel-in by direct collocation, its profile table and its re-flight.",
     ["mission.optimize.optimize", "mission.optimize.verify",
      "mission.optimize.write_profile"],
     r"mission\.optimize"),
    ("files", "Files",
     "What tetherdyn writes and reads: maps and stores, time series, length tables, reel "
     "command tables, ephemerides (CCSDS OEM, CZML), atomic files and locks.",
     ["open_map", "write_map", "files.length_table.read_table",
      "reports.commands.write_commands", "reports.ephemeris.write_oem"],
     r"files(\..*)?|reports\.(commands|ephemeris)"),
    ("figures", "Figures",
     "Every figure (matplotlib, loaded lazily) and the ``figures`` command's job.",
     ["plots", "reports.make_figures"],
     r"plots(\..*)?|reports(\.figures)?"),
    ("explorer", "The browser explorer",
     "``tetherdyn explore``: the Panel + Bokeh app, what its server answers and refuses.",
     [], r"explore(\..*)?"),
    ("inputs", "Inputs, checks and limits",
     "Input parsing and validation shared by every entry point, and every cap on work.",
     [], r"core(\.(checks|limits|search))?"),
]
#: Where a module no rule names goes, by its first component (``model`` and ``numerics``:
#: the packages issue 24 plans for the physics on floats and the compiled kernels).
API_PACKAGE_DEFAULT = {"core": "simulate", "model": "simulate", "numerics": "maps",
                       "dynamics": "simulate", "maps": "maps",
                       "mission": "design", "fidelity": "fidelity", "files": "files",
                       "plots": "figures", "reports": "figures", "explore": "explorer"}


def api_task(modname: str) -> str:
    """The key of the API section that lists module ``modname`` (``tetherdyn.x.y``); ``""``
    if neither a rule nor a package default names it (the section "Other modules")."""
    short = modname.removeprefix("tetherdyn.")
    for key, _title, _what, _names, rule in API_TASKS:
        if re.fullmatch(rule, short):
            return key
    return API_PACKAGE_DEFAULT.get(short.split(".")[0], "")


# --- links that are not links ---------------------------------------------------------

#: URI schemes docutils turns into links in plain text that no browser opens: a Dask
#: scheduler's ``tcp://HOST:PORT`` in a docstring or a ``--help`` text is an address.
NOT_WEB = re.compile(r"(tcp|tls|ucx|inproc)://", re.I)


def unlink_addresses(app: Any, doctree: Any) -> None:
    """Render ``tcp://HOST:PORT`` (and the other non-web schemes) as code, not as a link."""
    from docutils import nodes

    for ref in list(doctree.findall(nodes.reference)):
        if NOT_WEB.match(ref.get("refuri", "")):
            ref.replace_self(nodes.literal(ref.astext(), ref.astext()))


# --- notebooks executed two at a time -------------------------------------------------


#: The notebooks that take longest (started first).
SLOW_NOTEBOOKS = ("dispersions", "time-optimal", "designing-a-retrieval")


class NotebookPool:
    """Execute the tutorial notebooks two at a time in the background, from the start of
    the build, into myst-nb's cache, so that they run while Sphinx runs the gallery and
    reads the API pages, instead of one after the other when it reaches each tutorial.

    myst-nb (``nb_execution_mode = "cache"``, on a cache folder made fresh for every
    build, so every notebook is still executed at every build) finds each one executed
    when it reads it (:meth:`wait`, on ``source-read``). A notebook whose run failed is not
    cached: myst-nb executes it again itself and fails the build with its traceback.
    """

    def __init__(self, workers: int = 2) -> None:
        self.workers = workers
        self.futures: dict[str, Any] = {}
        self.pool: Any = None
        self.cache: Any = None

    def start(self, app: Any) -> None:
        from concurrent.futures import ThreadPoolExecutor
        from pathlib import Path

        if app.config.nb_execution_mode != "cache" or not app.config.nb_execution_cache_path:
            return
        from jupyter_cache import get_cache
        from jupyter_cache.executors.utils import single_nb_execution
        from myst_nb.core.read import myst_nb_reader_plugin

        self.cache = get_cache(app.config.nb_execution_cache_path)
        self.pool = ThreadPoolExecutor(self.workers, thread_name_prefix="notebook")
        timeout = app.config.nb_execution_timeout
        src = Path(app.srcdir)
        # the longest first, so that the two workers finish together
        for path in sorted(src.rglob("*.md"), key=lambda p: (p.stem not in SLOW_NOTEBOOKS, p)):
            rel = path.relative_to(src)
            if rel.parts[0].startswith("_") or rel.parts[0] in ("jupyter_execute",
                                                                 "auto_examples"):
                continue
            if "file_format: mystnb" not in path.read_text("utf-8"):
                continue
            docname = rel.with_suffix("").as_posix()
            nb = myst_nb_reader_plugin(str(path))
            self.futures[docname] = (path, nb, self.pool.submit(
                single_nb_execution, nb, cwd=str(path.parent), timeout=timeout,
                allow_errors=False, meta_override=True))

    def wait(self, app: Any, docname: str, source: list[str]) -> None:
        """Before myst-nb reads ``docname``: its run finished, and cached if it passed."""
        from jupyter_cache.base import CacheBundleIn
        from sphinx.util import logging

        if docname not in self.futures:
            return
        path, nb, future = self.futures.pop(docname)
        result = future.result()
        log = logging.getLogger(__name__)
        if result.err is not None:
            log.info(f"{path}: the background run failed; myst-nb runs it again")
            return
        self.cache.cache_notebook_bundle(
            CacheBundleIn(nb, str(path), data={"execution_seconds": result.time}),
            check_validity=False, overwrite=True)
        log.info(f"{path}: executed in the background in {result.time:.2f} seconds")

    def finish(self, app: Any, exception: Exception | None) -> None:
        import shutil

        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
        if app.config.nb_execution_cache_path:
            shutil.rmtree(app.config.nb_execution_cache_path, ignore_errors=True)
