"""The design report's content (no browser): the numbers on the page are the design's, each
with its unit; the PDF is a real multi-page PDF; the figures index shows PDF figures through
PNG previews, with human titles, a table of contents and rounded parameters.

The page is read back with the standard library's HTML parser and every number parsed from
its text: a value printed with 4 significant figures is within half a unit of its last digit
of the design's float, i.e. a relative 5e-4 (the tolerance used below); the degrees shown
beside an angle (3 significant figures) within 5e-3 of ``math.degrees`` of it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from html.parser import HTMLParser
from importlib import resources

import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.mission.bands import Band, Fastest
from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission

#: Relative agreement of a number printed with 4 significant figures.
PRINTED_RTOL = 5e-4
#: ... and of the degrees (3 significant figures) printed beside an angle.
DEGREES_RTOL = 5e-3
MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                  length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10),
                  name="TSS test", stop_ramp=0.0)  # the abrupt stop: the report's FAIL rows
#: The field of Fastest that holds the dimensional rate c (1/s): ``c``, or ``rate`` with
#: ``c`` as its property.
_RATE = "rate" if "rate" in {f.name for f in dataclasses.fields(Fastest)} else "c"
#: A fastest-search result made by hand: the report's job is to show it, not to find it.
FASTEST = Fastest(c_tilde=0.31234567, **{_RATE: 3.6134e-4}, t_reel=6372.3456,
                  angle_error=0.0174533,
                  worst_amplitude=0.15, amplitude_margin=0.0245329, next_c_tilde=0.3123467,
                  tension_min=2.345678, evaluations=12345, starts=65,
                  bands=[Band(0.02, 0.1, 19900.0, 99500.0, 0.17, 0.1, 1.5, 0.667, True),
                         Band(0.25, 0.31234567, 6372.3456, 7961.3, 0.1745, 0.16, 2.345678,
                              0.111, False)])


class _Tables(HTMLParser):
    """Rows of text cells of every table, grouped by the id of the enclosing <section>."""

    def __init__(self) -> None:
        super().__init__()
        self.sections: dict[str, list[list[str]]] = {}
        self.section = ""
        self.row: list[str] | None = None
        self.cell: list[str] | None = None
        self.title = ""
        self._in_title = False
        self.images: list[str] = []
        self.text: list[str] = []
        self.section_text: dict[str, str] = {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.section = a.get("id", "")
        elif tag == "tr":
            self.row = []
        elif tag in ("td", "th"):
            self.cell = []
        elif tag == "title":
            self._in_title = True
        elif tag == "img":
            self.images.append(a["src"])

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.row is not None:
            self.row.append("".join(self.cell).strip())
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.sections.setdefault(self.section, []).append(self.row)
            self.row = None
        elif tag == "title":
            self._in_title = False

    def handle_data(self, data):
        self.text.append(data)
        self.section_text[self.section] = self.section_text.get(self.section, "") + data
        if self.cell is not None:
            self.cell.append(data)
        if self._in_title:
            self.title += data


def _parse(text: str) -> _Tables:
    p = _Tables()
    p.feed(text)
    return p


def _number(text: str, unit: str) -> float:
    """The number printed before ``unit`` in ``text`` (e.g. '3.485 N' -> 3.485)."""
    m = re.search(r"(-?[0-9.]+(?:e-?[0-9]+)?)\s?" + re.escape(unit) + r"(?![A-Za-z])", text)
    assert m, (text, unit)
    return float(m.group(1))


def _table(p: _Tables, section: str) -> dict[str, list[str]]:
    return {r[0]: r[1:] for r in p.sections[section]}


@pytest.fixture(scope="module")
def designs():
    return design(MISSION), design(dataclasses.replace(MISSION, law="uniform"))


@pytest.fixture(scope="module")
def report(designs, tmp_path_factory):
    from tetherdyn.reports.design_report import write_report

    d, d2 = designs
    out = tmp_path_factory.mktemp("report") / "rep"
    page = write_report(d, out, dpi=50, map_grid=30, compare=[d2], fastest=FASTEST,
                        given={"altitude": "flag", "mass_a": "preset tss-1r"})
    return d, d2, out, page.read_text(encoding="utf-8")


def test_the_template_is_package_data():
    root = resources.files("tetherdyn.reports").joinpath("templates")
    for name in ("design_report.html.j2", "figures_index.html.j2", "_print.css.j2"):
        assert root.joinpath(name).is_file(), name


def test_title_decision_and_checks_match_the_design(report):
    d, _, _, text = report
    p = _parse(text)
    verdict = "GO" if d.go else "NO-GO"
    assert p.title.startswith("Retrieval design: TSS test") and p.title.endswith(verdict)
    checks = _table(p, "checks")
    assert len(checks) == len(d.checks) + 1  # a header row
    names = {"no_spin": "No spin-up", "no_stop_slack": "No push at the stop of the reel",
             "amplitude_within_limit": "Final amplitude within the limit"}
    for key, name in names.items():
        assert checks[name][-1] == ("PASS" if d.checks[key] else "FAIL")
    # the abrupt stop of this mission needs a push (test_design's doctest): it fails
    assert checks["No push at the stop of the reel"][-1] == "FAIL" and not d.go
    impulse = _number(checks["No push at the stop of the reel"][1], "N·s")
    assert impulse == pytest.approx(d.stop_impulse, rel=PRINTED_RTOL)
    # --fastest leads the decision with the duration of the plan rendered (the CLI renders
    # the answer's design; this report is of d) and its verdict
    decision = " ".join(p.section_text["decision"].split())
    assert "Fastest safe reel-in (NO-GO)" in decision
    assert _number(decision.split("t_r = ")[1], "s") == pytest.approx(d.t_reel,
                                                                      rel=PRINTED_RTOL)
    # the advice names the CLI flag, with the design's shortest safe stop
    assert "--stop-ramp" in decision
    stop = _number(decision.split("at least ")[1], "s")
    assert stop == pytest.approx(d.recommended_stop_ramp, rel=PRINTED_RTOL)


def test_inputs_and_results_carry_units_and_the_design_numbers(report):
    d, _, _, text = report
    p = _parse(text)
    inputs = _table(p, "inputs")
    assert inputs["Orbit altitude (circular)"] == ["300 km", "flag"]
    assert inputs["End mass a"] == ["100000 kg", "preset tss-1r"]
    assert inputs["End mass b"] == ["500 kg", "default"]
    assert _number(inputs["Reel-in duration t_r"][0], "s") == 10800 and "(3 h)" in \
        inputs["Reel-in duration t_r"][0]
    assert "10°" in inputs["Largest final libration amplitude"][0]
    out = _table(p, "results")
    expect = {"Orbital rate Ω": (d.orbit_rate, "rad/s"), "Orbital period": (d.period, "s"),
              "Reduced mass m̄": (d.reduced_mass, "kg"), "Reel rate c": (d.rate, "1/s"),
              "Least tension": (d.tension_min, "N"), "Greatest tension": (d.tension_max, "N"),
              "Final libration amplitude": (d.amplitude, "rad"),
              "Start angle θ₀ flown": (d.theta0, "rad"),
              "Shortest safe smooth stop": (d.recommended_stop_ramp, "s")}
    for label, (value, unit) in expect.items():
        assert _number(out[label][0], unit) == pytest.approx(value, rel=PRINTED_RTOL), label
    # an angle also in degrees, a long time also in minutes
    amp = out["Final libration amplitude"][0]
    assert _number(amp, "°") == pytest.approx(math.degrees(d.amplitude), rel=DEGREES_RTOL)
    assert _number(out["Orbital period"][0], "min") == pytest.approx(d.period / 60,
                                                                      rel=DEGREES_RTOL)
    assert float(out["Nondimensional reel rate c̃ = c/Ω"][0]) == pytest.approx(
        d.c_tilde, rel=PRINTED_RTOL)
    lo, hi = out["Start window within the amplitude limit"][0].split(" to ")
    assert _number(lo, "rad") == pytest.approx(d.theta0_window[0], rel=PRINTED_RTOL)
    assert _number(hi, "rad") == pytest.approx(d.theta0_window[1], rel=PRINTED_RTOL)
    # no float shown at full precision anywhere (4-6 significant figures in tables)
    body = "".join(p.section_text[k] for k in ("decision", "inputs", "checks", "results"))
    for number in re.findall(r"[0-9]+\.[0-9]+", body):
        digits = number.replace(".", "").lstrip("0")
        assert len(digits) <= 6, f"unrounded number {number}"
    assert "None" not in "".join(p.text)


def test_compare_laws_and_fastest_bands_tables(report):
    d, d2, _, text = report
    p = _parse(text)
    laws = _table(p, "compare-laws")
    for x in (d, d2):
        row = laws[x.mission.law]
        assert row[0] == x.state and row[-1] == ("GO" if x.go else "NO-GO")
        assert _number(row[2], "N") == pytest.approx(x.tension_min, rel=PRINTED_RTOL)
    rows = p.sections["fastest"]
    summary = {r[0]: r[1:] for r in rows if len(r) == 2}
    assert _number(summary["Reel-in time t_r"][0], "s") == pytest.approx(FASTEST.t_reel,
                                                                         rel=PRINTED_RTOL)
    assert _number(summary["Amplitude margin"][0], "rad") == pytest.approx(
        FASTEST.amplitude_margin, rel=PRINTED_RTOL)
    head, *bands = [r for r in rows if len(r) == 9]
    assert head[0] == "Band" and head[-1] == "Verdict"
    assert [b[0] for b in bands] == ["1", "2"]
    assert bands[0][1].startswith("open, ≤ ") and bands[0][7] == "open"  # towards slow rates
    assert bands[1][-1] == "PASS (fastest)"
    assert float(bands[1][2]) == pytest.approx(FASTEST.bands[1].c_tilde_high, rel=PRINTED_RTOL)
    assert _number(bands[1][6], "N") == pytest.approx(2.345678, rel=PRINTED_RTOL)


def test_figures_captions_method_and_pdf(report):
    d, _, out, text = report
    p = _parse(text)
    assert p.images == ["history.png", "map.png", "window.png"]
    for name in p.images:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert text.count("<figcaption>") == 3
    method = _table(p, "method")
    integ = method["Trajectory integrator"][0]
    assert d.simulation.method in integ and "rtol = 1e-10" in integ and "atol = 1e-12" in integ
    assert "tetherdyn 0.1.0" in method["Software"][0]
    pdf = (out / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    # summary pages (2: this much text) and one page per figure
    assert len(re.findall(rb"/Type\s*/Page\b", pdf)) >= 2 + 3
    assert b"/Creator (tetherdyn 0.1.0)" in pdf and b"/Title" in pdf  # its metadata


def test_print_css_keeps_tables_and_figures_whole(report):
    text = report[3]
    css = text[text.index("<style>"):text.index("</style>")]
    assert "@page" in css and "size: A4" in css
    for rule in ("table, figure", "tr, img"):
        block = css[css.index(rule):]
        assert "break-inside: avoid" in block[:block.index("}")], rule


def test_cli_report_refuses_a_full_folder_and_names_the_flag(tmp_path):
    from conftest import DESIGN_FLAGS

    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "notes.txt").write_text("mine")
    r = CliRunner().invoke(cli, ["design", *DESIGN_FLAGS, "--report", str(rep)])
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "pass --force" in lines[0] and "force=True" not in lines[0]
    assert sorted(p.name for p in rep.iterdir()) == ["notes.txt"]


def test_figures_index_previews_titles_contents_and_rounding(tmp_path):
    from matplotlib.figure import Figure

    from tetherdyn.reports.figures import TITLES, Written, _save, write_index

    fig = Figure(figsize=(2, 1.5))
    fig.add_subplot().plot([0, 1], [0, 1])
    _save(fig, tmp_path / "fig6_map.pdf", 50)
    _save(fig, tmp_path / "fig6_map.preview.png", 50)
    w = Written("fig6_map", "fig6_map.pdf", "A map.", {"R": 10.0, "fast step": 0.2,
                                                       "c~": 0.123456789},
                TITLES["fig6_map"], "fig6_map.preview.png")
    page = write_index(tmp_path, [w], {"format": "pdf", "c~": 0.30000000000000004}).read_text()
    p = _parse(page)
    assert p.images == ["fig6_map.preview.png"]
    assert 'href="fig6_map.pdf"' in page and f'href="#fig6_map">{TITLES["fig6_map"]}<' in page
    assert "Contents" in page and "<h2>1. Retrieval map" in page
    params = {r[0]: r[1] for r in p.sections["fig6_map"]}
    assert params == {"R": "10", "fast step": "0.2", "c~": "0.1235"}
    assert "0.30000000000000004" not in page and ">0.3<" in page


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_cli_preset_report_names_the_mission_and_compares_laws(tmp_path):
    rep = tmp_path / "rep"
    # a 0.5 deg start error: the 10 deg window at 3 h is 1.6 deg wide (1 deg would not fit)
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit", "10deg",
                                 "--angle-error", "0.5deg", "--stop-ramp", "2min",
                                 "--compare-laws", "--json", "--report", str(rep)])
    assert r.exit_code == 0, r.output
    p = _parse((rep / "index.html").read_text(encoding="utf-8"))
    # the report leads with the decision of the JSON (and of the text output)
    dec = json.loads(r.stdout)["decision"]
    decision = " ".join(p.section_text["decision"].split())
    assert dec["basis"] == "compare_laws" and f"fly the {dec['law']} law" in decision
    assert _number(decision.split("t_r = ")[1], "s") == pytest.approx(dec["t_reel"],
                                                                      rel=PRINTED_RTOL)
    assert _number(decision.split("amplitude margin ")[1], "rad") == pytest.approx(
        dec["amplitude_margin"], rel=PRINTED_RTOL)
    assert p.title.startswith("Retrieval design: TSS-1R — ")
    inputs = _table(p, "inputs")
    assert inputs["Initial tether length L_i"] == ["20.7 km", "preset tss-1r"]
    assert inputs["Smooth stop of the reel"] == ["120 s (2 min)", "flag"]
    assert inputs["Exponential reel rate c"] == ["from the duration", "derived"]
    assert inputs["Start angle θ₀"][1] == "default"
    assert set(_table(p, "compare-laws")) == {"Law", "exponential", "uniform"}
    assert (rep / "report.pdf").read_bytes().startswith(b"%PDF-")


@pytest.mark.slow  # ~40 s: the whole band scan of --fastest
def test_cli_fastest_report_leads_with_the_fastest_answer(tmp_path):
    rep = tmp_path / "rep"
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit", "25deg",
                                 "--fastest", "--angle-error", "1deg", "--json",
                                 "--report", str(rep)])
    assert r.exit_code == 0, r.output
    f = json.loads(r.stdout)["fastest"]
    p = _parse((rep / "index.html").read_text(encoding="utf-8"))
    decision = " ".join(p.section_text["decision"].split())
    assert decision.startswith("Decision Fastest safe reel-in")
    assert _number(decision.split("t_r = ")[1], "s") == pytest.approx(f["t_reel"],
                                                                      rel=PRINTED_RTOL)
    bands = [row for row in p.sections["fastest"] if len(row) == 9][1:]
    assert len(bands) == len(f["bands"]) and bands[-1][-1] == "PASS (fastest)"


def test_compare_accepts_the_json_rows_as_well_as_designs(designs, monkeypatch):
    from tetherdyn.core import limits
    from tetherdyn.mission import decision
    from tetherdyn.mission.decision import compare_laws
    from tetherdyn.reports.report_page import report_context

    d, d2 = designs
    # compare_laws flies the other law: that is the fixture's second design (deterministic;
    # asserted to be the same mission), so it is not computed again
    def other_law(m, **kw):
        assert m == d2.mission and kw == {"max_steps": limits.SIMULATE_MAX_STEPS,
                                          "angle_error": d.angle_error}, (m, kw)
        return d2

    monkeypatch.setattr(decision, "design", other_law)
    rows = compare_laws(d)  # design --json's compare_laws object
    by_designs = report_context(d, compare=[d2])
    by_rows = report_context(d, compare=rows)
    assert by_rows["compare"] == by_designs["compare"]
    assert by_rows["decision"] == by_designs["decision"]
    assert [r["law"] for r in by_rows["compare"]["rows"]] == ["exponential", "uniform"]
    assert by_rows["decision"]["basis"] == "compare_laws"
