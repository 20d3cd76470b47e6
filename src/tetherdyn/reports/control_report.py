"""The closed-loop design report (``design --control NAME --gain K=V --report DIR``).

:func:`write_control_report` writes into a folder the page ``index.html`` (the Jinja2
template ``reports/templates/control_report.html.j2``, sharing the design report's print
CSS), its figures (PNG) and ``report.pdf`` (the same text and figures,
:mod:`tetherdyn.plots.document`), from the page model :func:`control_context` of a
:class:`~tetherdyn.mission.control_design.ControlledDesign`:

- the decision and the checks of the plan (every start of the window);
- the law and its gains, and its linear stability
  (:func:`tetherdyn.core.control.linearise`: about station-keeping for a tension law, about
  the retrieval equilibrium at the commanded c~ for rate damping): the eigenvalues, the
  characteristic polynomial, the least damping ratio and the closed-form condition;
- the results with their units: the reel-in time tau_reel, the length at the reel's stop
  (``length_end``) and at the end, the tensions and the time at a tension limit
  (``tension_saturated``), the reel speed and acceleration extremes;
- figures: the controlled run against the open-loop one from the nominal start
  (:func:`tetherdyn.plots.control.plot_controlled_run`), and the law's stability region
  (:func:`tetherdyn.plots.control.plot_stability_region`).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

from tetherdyn import __version__
from tetherdyn.core import control as _control
from tetherdyn.core import scaling
from tetherdyn.files import atomic as io
from tetherdyn.mission.units import format_quantity as q

from .figures import check_out_dir
from .report_page import row, span

__all__ = ["CONTROL_TEMPLATE", "control_context", "eigenvalue_text", "render_control_html",
           "write_control_report"]

#: The page's template, in the package data folder ``tetherdyn/reports/templates``.
CONTROL_TEMPLATE = "control_report.html.j2"
#: Resolution of the PNG figures, dots per inch (as the open-loop report's).
DPI = 200
#: Significant figures of an eigenvalue's parts on the page.
EIGEN_DIGITS = 4
#: The closed-form stability condition of each law (:mod:`tetherdyn.core.control`).
CONDITIONS = {"rupp": "a > 3 and b > 0 (Routh–Hurwitz)",
              "saturated": "a > 3 and b > 0 while unsaturated (Routh–Hurwitz)",
              "kissel": "a > 3, b > 0 and g < 2 (Routh–Hurwitz)",
              "rate-damping": "k > c~ (the libration is damped)"}
#: What each check of a controlled plan requires.
REQUIREMENTS = {"ends_librating": "every start ends librating (E < 3/2)",
                "amplitude_within_limit": "final amplitude ≤ {amplitude}",
                "tension_above_limit": "least tension ≥ {tension} and > 0",
                "reel_stopped": "the reel reaches L_f (a rate law)",
                "length_reached": "length at the end within 1 % of L_f",
                "stop_needs_no_push": "a rate law's stop needs a ramp",
                "tension_below_max": "greatest tension ≤ {tension_max}",
                "reel_speed_within_max": "greatest reel speed ≤ {speed_max}",
                "reel_accel_within_max": "greatest reel acceleration ≤ {accel_max}"}


def eigenvalue_text(z: complex, digits: int = EIGEN_DIGITS) -> str:
    """An eigenvalue as the page shows it: ``re ± im i`` (per unit tau), ``digits``
    significant figures each.

    >>> eigenvalue_text(complex(-0.0625, 2.3456789)), eigenvalue_text(complex(-1.5, 0.0))
    ('-0.0625 + 2.346i', '-1.5')
    """
    re_part = f"{z.real:.{digits}g}"
    if z.imag == 0.0:
        return re_part
    return f"{re_part} {'+' if z.imag > 0 else '−'} {abs(z.imag):.{digits}g}i"


def _polynomial_text(coef: Any) -> str:
    """``s^4 + 1 s^3 + ...`` of the coefficients, highest power first, 4 figures."""
    n = len(coef) - 1
    terms = []
    for k, a in enumerate(coef):
        p = n - k
        power = "" if p == 0 else "s" if p == 1 else f"s^{p}"
        value = f"{float(a):.4g}"
        terms.append(power if (value == "1" and p > 0) else f"{value} {power}".strip())
    return " + ".join(terms).replace("+ -", "− ")


def _plan(d: Any) -> dict[str, float]:
    """The plan's nondimensional figures: Omega (rad/s), R, theta0' and the hold (tau)."""
    m = d.mission
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    return {"omega": omega, "ratio": m.length_initial / m.length_final,
            "omega0": m.omega0 / omega,
            "hold": 2.0 * math.pi if m.hold is None else m.hold * omega}


def _stability(d: Any) -> dict[str, Any]:
    """The law linearised (about station-keeping, or the retrieval at the commanded c~)."""
    ctl = _control.get_controller(d.control)
    c = d.c_tilde if ctl.kind == _control.RATE else 0.0
    lin = _control.linearise(d.control, d.gains, c=c)
    about = ("station-keeping at the vertical (L~ = L~c, L~' = 0)" if lin.about ==
             "station-keeping" else f"the retrieval equilibrium at c~ = {c:.4g}")
    return {"about": about, "stable": lin.stable, "damping_ratio": lin.damping_ratio,
            "damping_text": f"{lin.damping_ratio:.4g}",
            "polynomial": _polynomial_text(lin.polynomial),
            "condition": CONDITIONS[d.control], "saturated": lin.saturated,
            "eigenvalues": [{"text": eigenvalue_text(complex(z)), "re": repr(float(z.real)),
                             "im": repr(float(z.imag))} for z in lin.eigenvalues]}


def _checks(d: Any) -> list[dict[str, Any]]:
    m = d.mission
    fill = {"amplitude": q(m.amplitude_limit, "rad"), "tension": q(m.tension_limit, "N"),
            "tension_max": q(m.tension_max, "N"), "speed_max": q(m.reel_speed_max, "m/s"),
            "accel_max": q(m.reel_accel_max, "m/s^2")}
    return [{"name": name.replace("_", " "),
             "required": REQUIREMENTS.get(name, name).format(**fill), "ok": ok}
            for name, ok in d.checks.items()]


def _results(d: Any, plan: dict[str, float]) -> list[dict[str, Any]]:
    tau_reel = d.t_reel * plan["omega"]
    return [row("Reel-in time τ_reel (the reel's stop, the command's end for a tension law)",
                f"{q(d.t_reel, 's')}; τ = {tau_reel:.4g} ({tau_reel / (2 * math.pi):.3g} "
                "orbits)"),
            row("Commanded reel rate c~", q(d.c_tilde, "1")),
            row("Start θ₀ (window ± error)", f"{q(d.theta0, 'rad')} ± "
                f"{q(d.angle_error, 'rad')}"),
            row("Stop ramp", q(d.stop_ramp, "s")),
            row("Final libration amplitude (worst start)", q(d.amplitude_end, "rad")),
            row("Amplitude margin", q(d.amplitude_margin, "rad")),
            row("Length at the reel's stop, length_end", q(d.length_end, "m")),
            row("Length at the end of the run", q(d.length_final, "m")),
            row("Least tension", q(d.tension_min, "N")),
            row("Greatest tension", q(d.tension_max, "N")),
            row("Time at a tension limit, tension_saturated", q(d.tension_saturated, "s")),
            row("Reel speed dL/dt, least to greatest", span(d.reel_speed_range, "m/s")),
            row("Greatest reel speed |dL/dt|", q(d.reel_speed_max, "m/s")),
            row("Reel acceleration d²L/dt², least to greatest",
                span(d.reel_accel_range, "m/s^2")),
            row("Greatest reel acceleration |d²L/dt²|", q(d.reel_accel_max, "m/s^2"))]


def control_context(d: Any) -> dict[str, Any]:
    """Everything the controlled report shows, as text with units (the template's and the
    PDF's input).

    Parameters
    ----------
    d : ControlledDesign
        The plan (:func:`tetherdyn.mission.control_design.design_controlled`).

    Returns
    -------
    dict
        ``title``, ``verdict``, ``go``, ``subtitle``, ``decision``, ``law`` (rows),
        ``stability``, ``checks``, ``results``, ``figures``, ``method``, ``toc``.

    Examples
    --------
    >>> from tetherdyn.mission.config import mission_from
    >>> from tetherdyn.mission.control_design import design_controlled
    >>> from tetherdyn.mission.config import preset
    >>> tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
    >>> ctx = control_context(design_controlled(tss, "rate-damping", {"k": 0.6}))
    >>> ctx["verdict"], ctx["stability"]["polynomial"]  # s^2 + 2 (k - c~) s + 3 cos 2 theta*
    ('GO', 's^2 + 0.8314 s + 2.908')
    >>> [e["text"] for e in ctx["stability"]["eigenvalues"]]
    ['-0.4157 + 1.654i', '-0.4157 − 1.654i']
    """
    m = d.mission
    plan = _plan(d)
    verdict = "GO" if d.go else "NO-GO"
    name = m.name or ""
    ctl = _control.get_controller(d.control)
    headline = (f"{verdict}: the {d.control} law, gains "
                + ", ".join(f"{k} = {v:g}" for k, v in d.gains.items())
                + f", brings the tether from {q(m.length_initial / 1e3, 'km')} to "
                f"{q(m.length_final / 1e3, 'km')} in {q(d.t_reel, 's')}")
    details = ([f"Every check passes from each of the {len(d.starts)} start(s) of the "
                "window."] if d.go else
               [f"Fails: {', '.join(n.replace('_', ' ') for n in d.failed)}."])
    law = [row("Law", f"{d.control}: {ctl.doc}"),
           row("Kind", "tension law (the length a state)" if ctl.kind == _control.TENSION
               else "reel-rate law (the reel in-time state dependent)"),
           *[row(f"Gain {g.name}: {g.doc}", f"{d.gains[g.name]:g}") for g in ctl.gains]]
    ctx: dict[str, Any] = {
        "title": f"Closed-loop retrieval design: {name}" if name else
        "Closed-loop retrieval design",
        "verdict": verdict, "go": d.go, "version": __version__,
        "created": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "subtitle": (f"The {d.control} law flies the {m.law} command from "
                     f"{q(m.length_initial / 1e3, 'km')} to {q(m.length_final / 1e3, 'km')} "
                     f"at {q(m.altitude / 1e3, 'km')} altitude"),
        "decision": {"headline": headline, "details": details},
        "law": law, "stability": _stability(d), "checks": _checks(d),
        "results": _results(d, plan),
        "figures": [
            {"id": "fig-run", "file": "controlled_run.png",
             "title": "Controlled against open-loop retrieval",
             "caption": f"θ, L~ = L / L_i and T~ = T / (m̄ Ω² L_i) against τ = Ω t from the "
                        f"nominal start θ₀ = {q(d.theta0, 'rad')}: the {d.control} law (the "
                        f"mission's law its command; dots: its integrator's accepted "
                        f"steps, joined by straight lines) and the open-loop law itself."},
            {"id": "fig-region", "file": "stability_region.png",
             "title": f"Stability region of the {d.control} law",
             "caption": "The least damping ratio of the law linearised over two of its "
                        "parameters, unstable hatched, the closed-form boundary drawn and "
                        "the chosen gains starred."}],
        "method": [row("Model", "the planar dumbbell on a circular orbit (model notes), the "
                       "law's feedback closing the loop (tetherdyn.core.control)"),
                   row("Integration", "adaptive DOP853 (compiled), tight tolerance for a "
                       "run, the least tension located inside every step"),
                   row("Start window", f"{len(d.starts)} start(s) from "
                       f"{q(min(d.starts), 'rad')} to {q(max(d.starts), 'rad')}"),
                   row("Orbital rate Ω", q(plan["omega"], "rad/s")),
                   row("Linearisation", "the Jacobian of the law's own equations by "
                       "central differences; its characteristic polynomial and eigenvalues")],
    }
    toc = [("decision", "Decision"), ("law", "Law and gains"),
           ("stability", "Linear stability"), ("checks", "Checks"), ("results", "Results"),
           ("figures", "Figures"), ("method", "How this was computed")]
    ctx["toc"] = [{"id": i, "title": t} for i, t in toc]
    return ctx


def _sections(ctx: dict[str, Any]) -> list[dict[str, Any]]:
    """The page's text as sections of :func:`tetherdyn.plots.document.text_pages`."""
    def table(rows: list[dict[str, Any]]) -> list[list[str]]:
        return [[r["label"], r["value"]] for r in rows]

    s = ctx["stability"]
    return [{"title": "Decision", "paragraphs": [ctx["decision"]["headline"],
                                                 *ctx["decision"]["details"]]},
            {"title": "Law and gains", "head": ["", ""], "rows": table(ctx["law"])},
            {"title": "Linear stability", "paragraphs": [f"Linearised about {s['about']}."],
             "head": ["Quantity", "Value"],
             "rows": [["Stable", "yes" if s["stable"] else "no"],
                      ["Least damping ratio ζ", s["damping_text"]],
                      ["Characteristic polynomial", s["polynomial"]],
                      ["Closed-form condition", s["condition"]],
                      *[[f"Eigenvalue {k} (per unit τ)", e["text"]]
                        for k, e in enumerate(s["eigenvalues"], 1)]]},
            {"title": "Checks", "head": ["Check", "Requirement", "Verdict"],
             "rows": [[c["name"], c["required"], "PASS" if c["ok"] else "FAIL"]
                      for c in ctx["checks"]]},
            {"title": "Results", "head": ["Quantity", "Value"], "rows": table(ctx["results"])},
            {"title": "How this was computed", "head": ["", ""],
             "rows": table(ctx["method"])}]


def write_control_report(d: Any, out: str | os.PathLike[str], *, dpi: int = DPI,
                         force: bool = False) -> Path:
    """Write ``out/index.html``, its figures and ``out/report.pdf`` for the plan ``d``.

    Parameters
    ----------
    d : ControlledDesign
        The plan.
    out : str or os.PathLike
        The report folder; a non-empty one needs ``force`` (the files are made beside it
        and moved in at the end: a failure leaves it as it was).
    dpi : int
        Resolution of the PNG figures.
    force : bool
        Replace the files of a report in a non-empty folder.

    Returns
    -------
    pathlib.Path
        ``out/index.html``.
    """
    check_out_dir(out, force=force, flag="--report")
    with io.staging_dir(out) as tmp:
        _write(d, tmp, dpi)
    return Path(out) / "index.html"


def _write(d: Any, out_dir: Path, dpi: int) -> None:
    import tetherdyn as td
    from tetherdyn.maps.control import fly_controlled
    from tetherdyn.plots import WIDE, figure, save
    from tetherdyn.plots.control import plot_controlled_run, plot_stability_region
    from tetherdyn.plots.document import figure_page, text_pages, write_pdf

    m, plan = d.mission, _plan(d)
    ramp = d.stop_ramp * plan["omega"]
    _, closed = fly_controlled(d.c_tilde, plan["ratio"], d.theta0, d.control, d.gains,
                               omega0=plan["omega0"], law=m.law, stop_ramp=ramp,
                               hold=plan["hold"])
    open_loop = td.simulate(d.c_tilde, plan["ratio"], d.theta0, plan["omega0"],
                            hold=plan["hold"], law=m.law, stop_ramp=ramp)
    ctl = _control.get_controller(d.control)
    c_mark = d.c_tilde if ctl.kind == _control.RATE else 0.0
    title = f"{d.control} against the open-loop {m.law} law"
    def run(f: Any) -> None:
        plot_controlled_run(closed, open_loop, title, fig=f)
        for ax in f.axes[:3]:  # the closed loop at its accepted steps, joined by lines
            ax.lines[1].set(marker=".", markersize=2.5)

    figs = {"controlled_run.png": (run, (WIDE, 5.6)),
            "stability_region.png": (lambda f: plot_stability_region(
                d.control, d.gains, c=c_mark, ax=f.add_subplot()), (6.0, 3.8))}
    ctx = control_context(d)
    for file, (draw, size) in figs.items():
        fig = figure(*size)
        draw(fig)
        with io.atomic_path(out_dir / file) as tmp:
            save(fig, tmp, format="png", dpi=dpi)
    head = f"{ctx['title']} — {ctx['verdict']}"
    pages = text_pages(ctx["title"], [ctx["subtitle"], f"tetherdyn {__version__} · "
                                      f"{ctx['created']}"], _sections(ctx),
                       verdict=ctx["verdict"])
    for k, f in enumerate(ctx["figures"], 1):
        draw, size = figs[f["file"]]
        pages.append(figure_page(draw, size, f"Figure {k}. {f['title']}. {f['caption']}",
                                 head, len(pages) + 1))
    with io.atomic_path(out_dir / "report.pdf") as tmp:
        write_pdf(tmp, pages, title=head, creator=f"tetherdyn {__version__}")
    with io.atomic_path(out_dir / "index.html") as tmp:
        tmp.write_text(render_control_html(ctx), encoding="utf-8")


def render_control_html(ctx: dict[str, Any]) -> str:
    """The report's page of the page model ``ctx`` (:func:`control_context`)."""
    from .rendering import environment

    return str(environment().get_template(CONTROL_TEMPLATE).render(**ctx))
