"""HTML rendering shared by the reports: tetherdyn's Jinja2 environment and the design page.

The templates are package data in ``tetherdyn/reports/templates``: the design report's
(``design_report.html.j2``) and the figures index (``figures_index.html.j2``,
:func:`tetherdyn.reports.figures.write_index`).
"""

from __future__ import annotations

from typing import Any

from tetherdyn.mission.units import format_quantity as q

#: The template, in the package data folder ``tetherdyn/reports/templates``.
TEMPLATE = "design_report.html.j2"
TEMPLATE_DIR = "templates"


def environment() -> Any:
    """The Jinja2 environment of tetherdyn's HTML templates (autoescaped), with the filter
    ``quantity`` (:func:`tetherdyn.mission.units.format_quantity`)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("tetherdyn.reports", TEMPLATE_DIR),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             trim_blocks=False, keep_trailing_newline=True)
    env.filters["quantity"] = q
    return env


def render_html(ctx: dict[str, Any]) -> str:
    """The report page of the page model ``ctx``
    (:func:`tetherdyn.reports.report_page.report_context`)."""
    return str(environment().get_template(TEMPLATE).render(**ctx))

