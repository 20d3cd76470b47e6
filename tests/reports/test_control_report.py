"""``design --control NAME --gain K=V --report DIR`` (issue 25): the controlled design
report, in-process. Its linear stability is checked against the roots of the issue's
characteristic polynomials (np.roots, not the package's differenced Jacobian), its figures
against the JSON of the same run."""

import html
import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.mission.units import format_quantity

#: The Jacobian is differenced at a relative step 1e-6 (its error O(h^2) ~ 1e-12 of its
#: entries), so its eigenvalues agree with the polynomial's roots to ~1e-9: 1e-7 allows for
#: the eigen-solver's conditioning on these well-separated roots.
EIG_TOL = 1e-7


def _report(tmp_path, *args):
    out = tmp_path / "rep"
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit",
                                 "10deg", *args, "--report", str(out), "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    return doc, (out / "index.html").read_text(encoding="utf-8"), out


def _eigenvalues(page: str) -> np.ndarray:
    pairs = re.findall(r'data-re="([^"]+)" data-im="([^"]+)"', page)
    return np.array([complex(float(a), float(b)) for a, b in pairs])


def _same_roots(got: np.ndarray, want: np.ndarray) -> None:
    assert got.size == want.size
    for z in want:  # every root has its eigenvalue
        assert np.min(np.abs(got - z)) < EIG_TOL, (z, got)


def _shown(z: complex) -> str:
    """The page's text of an eigenvalue, written here: 4 figures, re +/- im i."""
    re_part = f"{z.real:.4g}"
    return re_part if z.imag == 0 else f"{re_part} {'+' if z.imag > 0 else '−'} " \
                                       f"{abs(z.imag):.4g}i"


def _page(control: str, gains: dict) -> tuple[dict, str]:
    """The plan's JSON summary and its report page (the page model rendered, no figures)."""
    from tetherdyn.mission.config import mission_from, preset
    from tetherdyn.mission.control_design import design_controlled
    from tetherdyn.reports.control_report import control_context, render_control_html

    tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
    d = design_controlled(tss, control, gains, angle_error=math.radians(1.0))
    return d.summary(), render_control_html(control_context(d))


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_rupp_report_shows_the_polynomials_roots_and_the_plans_figures():
    a, b = 6.0, 2.0
    doc, page = _page("rupp", {"a": a, "b": b})
    text = html.unescape(page)
    # the polynomial s^4 + b s^3 + (a+4) s^2 + 3b s + 3(a-3), its roots by np.roots
    roots = np.roots([1.0, b, a + 4.0, 3.0 * b, 3.0 * (a - 3.0)])
    _same_roots(_eigenvalues(page), roots)
    for z in roots:
        assert _shown(z) in text, _shown(z)
    zeta = min(-z.real / abs(z) for z in roots)
    assert f'id="damping-ratio">{zeta:.4g}<' in page
    assert "s^4 + 2 s^3 + 10 s^2 + 6 s + 9" in text  # (a+4) = 10, 3b = 6, 3(a-3) = 9
    assert ">yes<" in page.split("Stable")[1][:120]  # a > 3 and b > 0: Routh-Hurwitz
    assert "a > 3 and b > 0" in text
    # the plan's numbers, each with its unit
    for value, unit in ((doc["t_reel"], "s"), (doc["length_end"], "m"),
                        (doc["length_final"], "m"), (doc["tension_saturated"], "s"),
                        (doc["tension_min"], "N"), (doc["tension_max"], "N"),
                        (doc["reel_speed_max"], "m/s"), (doc["reel_accel_max"], "m/s^2"),
                        (doc["reel_speed_range"][0], "m/s"),
                        (doc["reel_speed_range"][1], "m/s"),
                        (doc["reel_accel_range"][0], "m/s^2")):
        assert format_quantity(value, unit) in text, (value, unit)
    assert f"τ = {doc['t_reel'] * _tss_omega():.4g}" in text  # tau_reel = Omega t_reel
    assert ("GO" if doc["go"] else "NO-GO") in page.split("</h1>")[0]
    for name in ("a", "b", "t_min"):
        assert f"Gain {name}:" in text
    assert 'src="controlled_run.png"' in page and 'src="stability_region.png"' in page


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_an_unstable_gain_is_reported_unstable():
    _, page = _page("rupp", {"a": 2.5, "b": 1.0})  # a < 3: a root in the right half
    roots = np.roots([1.0, 1.0, 6.5, 3.0, 3.0 * (2.5 - 3.0)])
    assert max(z.real for z in roots) > 0
    _same_roots(_eigenvalues(page), roots)
    assert ">no<" in page.split("Stable")[1][:120]


@pytest.mark.slow  # ~10 s under load: the figures (a 61 x 61 stability grid) and the PDF
def test_design_control_report_writes_the_page_figures_and_pdf(tmp_path):
    doc, page, out = _report(tmp_path, "--control", "rupp", "--gain", "a=6", "--gain", "b=2")
    assert {p.name for p in out.iterdir()} == {"index.html", "report.pdf",
                                                "controlled_run.png", "stability_region.png"}
    assert doc["report"] == str(out / "index.html")
    assert all((out / f).stat().st_size > 5000 for f in ("report.pdf", "controlled_run.png",
                                                          "stability_region.png"))
    assert format_quantity(doc["t_reel"], "s") in html.unescape(page)
    _same_roots(_eigenvalues(page), np.roots([1.0, 2.0, 10.0, 6.0, 9.0]))


def _tss_omega() -> float:
    """The preset's orbital rate Omega (rad/s), from its altitude."""
    from tetherdyn.core import scaling
    from tetherdyn.mission.config import mission_from, preset

    return scaling.orbital_rate_at_altitude(mission_from(preset("tss-1r")).altitude)


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_rate_damping_report_is_linearised_about_the_retrieval():
    k = 0.6
    doc, page = _page("rate-damping", {"k": k})
    c = doc["rate"]
    # s^2 + 2 (k - c~) s + 3 cos 2 theta*, sin 2 theta* = 4 c~ / 3 (the issue)
    roots = np.roots([1.0, 2.0 * (k - c), 3.0 * math.cos(math.asin(4.0 * c / 3.0))])
    _same_roots(_eigenvalues(page), roots)
    assert f"the retrieval equilibrium at c~ = {c:.4g}" in html.unescape(page)
    assert "k > c~" in html.unescape(page)


def test_a_bad_report_folder_is_refused_before_any_work(tmp_path):
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x.txt").write_text("mine")
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--control", "rupp",
                                 "--report", str(tmp_path / "full")])
    assert r.exit_code == 2 and "--force" in r.output and "Traceback" not in r.output
    assert [p.name for p in (tmp_path / "full").iterdir()] == ["x.txt"]
