"""The mission-design report: one HTML page with inputs, outputs and figures."""

from __future__ import annotations

import html
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn import __version__
from tetherdyn.files import atomic as io
from tetherdyn.mission.design import Design

from .figures import check_out_dir


def _fmt(key: str, value: Any) -> str:
    if isinstance(value, float):
        if key.startswith("theta") or key in ("amplitude", "amplitude_limit"):
            return f"{value:.6g} rad ({math.degrees(value):.4f} deg)"
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], float) and \
            key.startswith("theta"):
        return " .. ".join(f"{v:.6g} rad ({math.degrees(v):.4f} deg)" for v in value)
    return html.escape(str(value))


def write_report(d: Design, out: str | os.PathLike[str], *, dpi: int = 200,
                 map_grid: int = 300, force: bool = False, dispersion: Any = None) -> Path:
    """Write ``out/index.html`` and its figures for design ``d``; returns the page's path.

    A non-empty ``out`` needs ``force``; the files are made in a temporary folder beside
    ``out`` and moved there at the end, so a failure leaves ``out`` as it was.
    ``dispersion``: a :class:`tetherdyn.mission.dispersion.Dispersion` of the same mission, whose
    histograms and sampled starts the page then shows.
    """
    check_out_dir(out, force=force, flag="--report")
    with io.staging_dir(out) as tmp:
        _write_report(d, tmp, dpi=dpi, map_grid=map_grid, dispersion=dispersion)
    return Path(out) / "index.html"


def _write_report(d: Design, out_dir: Path, *, dpi: int, map_grid: int,
                  dispersion: Any = None) -> None:
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.plots.design import plot_design_map, plot_history, plot_window

    th = np.linspace(-math.pi / 2, math.pi / 2, map_grid)
    cs = np.linspace(0.75 / map_grid, 0.75, map_grid)
    ds = retrieval_map(th, cs, d.ratio, d.omega0 / d.omega, law=d.mission.law,
                       stop_ramp=d.stop_ramp * d.omega)
    figs = {"history.png": plot_history(d), "map.png": plot_design_map(ds, d),
            "window.png": plot_window(d)}
    disp_html = ""
    if dispersion is not None:
        from tetherdyn.plots.dispersion import dispersion_section, start_grid

        local = retrieval_map(*start_grid(dispersion), d.ratio, d.omega0 / d.omega,
                              law=d.mission.law, stop_ramp=d.stop_ramp * d.omega)
        disp_figs, disp_html = dispersion_section(local, d, dispersion)
        figs.update(disp_figs)
    for name, fig in figs.items():
        with io.atomic_path(out_dir / name) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    summary = d.summary()
    inputs = "".join(f"<tr><td>{html.escape(k)}</td><td>{_fmt(k, v)}</td></tr>"
                     for k, v in summary.pop("mission").items())
    outputs = "".join(f"<tr><td>{html.escape(k)}</td><td>{_fmt(k, v)}</td></tr>"
                      for k, v in summary.items())
    verdict = "GO" if d.go else "NO-GO"
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>tetherdyn design report</title>
<style>body{{font-family:serif;max-width:900px;margin:2em auto}} td{{padding:2px 8px;
border-bottom:1px solid #ddd;vertical-align:top}} img{{max-width:100%}}</style></head><body>
<h1>Retrieval design: {html.escape(d.mission.name or 'mission')} &mdash; {verdict}</h1>
<p>{html.escape(d.recommended)}. Checks: {html.escape(str(d.checks))}.</p>
<p>Errors in the start grow by about R = {d.ratio:g} over the reel-in (measured
{d.growth_measured:.3g}); the start window that still ends within the amplitude limit is
{_fmt('theta0_window', d.theta0_window) if d.theta0_window else 'empty'}.</p>
{''.join(f'<p><b>warning:</b> {html.escape(w)}</p>' for w in d.warnings)}
<h2>Inputs (SI)</h2><table>{inputs}</table>
<h2>Outputs (SI: rad, s, N, kg)</h2><table>{outputs}</table>
<h2>Angle and tension against time</h2><img src="history.png" alt="history">
<h2>The map at R = {d.ratio:g}, this mission marked</h2><img src="map.png" alt="map">
<p>{map_grid} x {map_grid} cells, c~ in (0, 0.75], theta0 in [-pi/2, pi/2], omega0 =
{d.omega0 / d.omega:.4g} (nondimensional).</p>
<h2>Sensitivity window</h2><img src="window.png" alt="window">
{disp_html}<p>tetherdyn {__version__}, {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}.</p>
</body></html>
"""
    with io.atomic_path(out_dir / "index.html") as tmp:
        tmp.write_text(page)
