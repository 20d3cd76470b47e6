"""The text and JSON output of ``tetherdyn design``, checked against the design result's own
numbers (computed here through the library, not parsed from the output): the decision
first, the inputs echoed (the preset's included), every number with its unit at 4-6
significant figures, pass/fail rows per law and per band, no raw dicts, tuples or None."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import pytest
from conftest import invoke_cli

import tetherdyn
from tetherdyn.mission import units
from tetherdyn.mission.bands import Band, Fastest
from tetherdyn.mission.config import PRESETS
from tetherdyn.mission.design import design
from tetherdyn.mission.envelope import design_units, envelope
from tetherdyn.mission.spec import Mission
from tetherdyn.mission.units import format_quantity as fq
from tetherdyn.reports import design_text

#: TSS-1R's preset, in SI as its source gives it (tetherdyn/mission/config.py).
TSS = dict(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
           length_final=2.07e3, duration=3 * 3600.0)
ARGS = ("design", "--preset", "tss-1r", "--amplitude-limit", "10deg", "--stop-ramp", "100s")
#: Keys the JSON had before the presentation work; they must all stay.
OLD_KEYS = ("omega", "period", "reduced_mass", "c", "c_tilde", "tau_reel", "t_reel", "ratio",
            "equilibria_exist", "theta_lower", "theta_upper", "theta0", "omega0",
            "recommended", "state", "amplitude", "tension_min", "tension_max", "slack",
            "slack_intervals", "growth_predicted", "growth_measured", "theta0_window",
            "stop_ramp", "stop_impulse", "stop_slack", "recommended_stop_ramp", "checks",
            "warnings", "mission", "go", "tension_scale")
#: Most significant figures a text number may show (the issue: 4-6 in tables).
MAX_FIGURES = 6


@pytest.fixture(scope="module")
def runs():
    """The nominal and other-law designs by the library, and the CLI's text and JSON of the
    same mission (the CLI's designs are these two, checked to be of the mission the flags
    give, so that each design is computed once)."""
    m = Mission(**TSS, amplitude_limit=math.radians(10), stop_ramp=100.0)
    done = {law: design(replace(m, law=law)) for law in ("exponential", "uniform")}

    def same(mission, **kwargs):
        assert replace(mission, hold=None) == replace(m, law=mission.law), mission
        return done[mission.law]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("tetherdyn.mission.design.design", same)
        mp.setattr("tetherdyn.mission.decision.design", same)
        text = invoke_cli(*ARGS, "--compare-laws", check_rc=0).stdout
        out = json.loads(invoke_cli(*ARGS, "--compare-laws", "--json", check_rc=0).stdout)
    return done["exponential"], done["uniform"], text, out


def significant(number: str) -> int:
    digits = number.lstrip("-").replace(".", "").lstrip("0")
    return len(digits.split("e")[0])


def test_text_leads_with_one_decision_from_the_design_numbers(runs):
    d, other, text, _ = runs
    first = text.splitlines()[0]
    # the law with the larger amplitude margin among those that pass every check
    good = {x.mission.law: x.mission.amplitude_limit - x.amplitude for x in (d, other)
            if x.go}
    assert good, "the fixture mission must pass with one law at least"
    law = max(good, key=good.get)
    assert first.startswith(f"decision: GO, fly the {law} law for t_r = {fq(10800.0, 's')}")
    assert f"margin {fq(good[law], 'rad')}" in first
    assert text.count("decision:") == 1


def test_text_echoes_inputs_with_their_source(runs):
    _, _, text, _ = runs
    inputs = text[text.index("inputs (preset"):text.index("nominal design")]
    rows = {line.split("   ")[0].strip(): line for line in inputs.splitlines()}
    assert "preset tss-1r: Stone & Bonifazi" in text
    for label, key, unit in (("final length L_f", "length_final", "m"),
                             ("reel-in time t_r", "duration", "s"),
                             ("end mass b", "mass_b", "kg")):
        assumed = " (assumed)" if key in ("length_final", "duration") else ""  # no flight
        assert fq(TSS[key], unit) in rows[label]
        assert rows[label].endswith("preset tss-1r" + assumed)
    assert "2070 m" in rows["final length L_f"] and "(3 h)" in rows["reel-in time t_r"]
    assert rows["amplitude limit"].endswith("flags") and "(10°)" in rows["amplitude limit"]
    assert rows["stop ramp"].endswith("flags")


def test_text_numbers_have_units_and_few_figures(runs):
    d, _, text, _ = runs
    for value, unit in ((d.orbit_rate, "rad/s"), (d.period, "s"), (d.tension_min, "N"),
                        (d.tension_max, "N"), (d.amplitude, "rad"), (d.reduced_mass, "kg"),
                        (d.rate, "1/s"), (d.stop_impulse, "N*s")):
        assert fq(value, unit) in text, (value, unit)
    assert fq(d.theta0_window[0], "rad") in text and fq(d.theta0_window[1], "rad") in text
    body = text.replace(tetherdyn.__version__, "")
    for number in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", body):
        assert significant(number) <= MAX_FIGURES, number
    for raw in ("None", "{", "}", "[", "]", "True", "False", "nan"):
        assert raw not in text, raw
    assert re.search(r"\(\d", text.split("checks")[0].split("nominal design")[1]) is None or \
        "rad (" in text  # parentheses only around a second unit, never a tuple


def test_text_rows_per_law(runs):
    d, other, text, _ = runs
    table = text[text.index("length laws at t_r"):]
    for x in (d, other):
        row = next(line for line in table.splitlines() if line.startswith(x.mission.law))
        assert ("GO" if x.go else "NO-GO") in row.split()
        assert fq(x.tension_min, "N") in row and fq(x.amplitude, "rad") in row


def test_json_keeps_old_keys_and_adds_version_inputs_decision_units(runs):
    d, _, _, out = runs
    assert set(OLD_KEYS) <= set(out)
    assert out["tetherdyn_version"] == tetherdyn.__version__
    assert out["c"] == out["rate"] == pytest.approx(d.rate, rel=1e-15)
    assert out["inputs"]["preset"] == "tss-1r"
    assert out["inputs"]["source"]["length_final"] == "preset tss-1r"
    assert out["inputs"]["source"]["amplitude_limit"] == "flags"
    layers = {x["layer"]: x["values"] for x in out["inputs"]["layers"]}
    assert layers["preset tss-1r"]["length_final"] == "2.07 km"
    assert out["decision"]["basis"] == "compare_laws" and out["decision"]["go"]
    assert units.missing_units(out, design_units()) == []
    assert out["units"]["t_reel"] == "s" and out["units"]["tension_min"] == "N"
    assert out["units"]["compare_laws.exponential.tension_min"] == "N"
    assert "slack_intervals" in out["units"] or not out["slack_intervals"]


def test_render_is_the_cli_text(runs):
    """The CLI prints the library's rendering of its own JSON object, nothing else."""
    _, _, text, out = runs
    assert design_text.render(out) == text.rstrip("\n")


def test_preset_list_shows_every_parameter_and_source():
    text = invoke_cli("design", "--preset", "list", check_rc=0).stdout
    for name, p in PRESETS.items():
        block = text[text.index(f"{name}: "):]
        block = block.split("\n\n")[0]
        assert p["source"] in block
        for key, value in p.items():
            if key != "source":
                assert value in block, (name, key)
    assert "20700 m" in text and "10800 s (3 h)" in text


def fake_fastest() -> Fastest:
    """A search result with two bands (the search itself is tested in test_fastest.py)."""
    ln_r, omega = math.log(10.0), 1.1568736e-3
    bands = [Band(c_tilde_low=0.02, c_tilde_high=0.101234, t_reel_low=ln_r / (0.101234 * omega),
                  t_reel_high=ln_r / (0.02 * omega), worst_amplitude=0.16,
                  mid_amplitude=0.12, tension_min=2.5, relative_width=0.66, open_low=True),
             Band(c_tilde_low=0.2, c_tilde_high=0.2345678, t_reel_low=ln_r / (0.2345678 * omega),
                  t_reel_high=ln_r / (0.2 * omega), worst_amplitude=0.1745,
                  mid_amplitude=0.15, tension_min=1.25, relative_width=0.0796, open_low=False)]
    return Fastest(c_tilde=0.2345678, rate=0.2345678 * omega, t_reel=bands[1].t_reel_low,
                   angle_error=math.radians(1), worst_amplitude=0.1700,
                   amplitude_margin=math.radians(10) - 0.17, next_c_tilde=0.2345688,
                   tension_min=1.25, evaluations=1000, bands=bands, starts=33)


def test_fastest_text_leads_with_the_decision_and_a_row_per_band(monkeypatch, runs):
    f = fake_fastest()
    monkeypatch.setattr("tetherdyn.mission.search.fastest", lambda m, err, **kw: f)
    # the design rendered is the answer's: here the fixture's, at the answer's duration
    monkeypatch.setattr("tetherdyn.mission.design.design",
                        lambda m, **kw: replace(runs[0], t_reel=m.duration))
    # the answer's own nominal checks pass here (their NO-GO:
    # tests/mission/test_fastest_decision.py)
    monkeypatch.setattr("tetherdyn.mission.decision.nominal_checks",
                        lambda *a, **kw: {"go": True, "failed": []})
    text = invoke_cli(*ARGS, "--fastest", check_rc=0).stdout
    first = text.splitlines()[0]
    assert first.startswith(f"decision: GO, fly the exponential law for t_r = "
                            f"{fq(f.t_reel, 's')}")
    # the margin at the edge of feasibility: the window's worst amplitude (the search's)
    assert f"margin {fq(f.amplitude_margin, 'rad')}" in first
    assert f"tolerates a {fq(math.radians(1), 'rad')} start error" in first
    table = text[text.index("reel rates c~ by band"):].split("\n\n")[0].splitlines()
    # a band is two lines (its slow edge, then "to" its fast one): each record joined
    starts = [k for k, line in enumerate(table) if line.startswith(("pass", "fail"))]
    rows = [" ".join(table[a:b]) for a, b in zip(starts, [*starts[1:], len(table)],
                                                 strict=True)]
    assert len(rows) == 3 and rows[1].startswith("pass (chosen)") and rows[2].startswith("fail")
    assert max(len(line) for line in text.splitlines()
               if not line.startswith(("decision:", "the answer", "start at"))) <= 100
    assert fq(0.2345678, "", 6) in rows[1] and fq(0.2345688, "", 6) in rows[2]
    assert fq(f.bands[1].t_reel_low, "s") in rows[1] and "±7.96 %" in rows[1]
    out = json.loads(invoke_cli(*ARGS, "--fastest", "--json", check_rc=0).stdout)
    assert out["decision"]["basis"] == "fastest"
    assert out["decision"]["t_reel"] == pytest.approx(f.t_reel, rel=1e-15)
    assert out["fastest"]["c"] == out["fastest"]["rate"] == pytest.approx(f.rate, rel=1e-15)
    assert out["units"]["fastest.bands.t_reel_low"] == "s"
    assert units.missing_units(out, design_units()) == []


def test_no_go_decision_says_what_failed_and_what_to_change(runs):
    """A stop that needs a push fails the mission (model notes: the stop's impulse); the
    decision says so and names the shortest safe ramp the design found."""
    d = replace(runs[0], checks={**runs[0].checks, "no_stop_slack": False})
    first = design_text.render(envelope(d.summary(), layers=[("flags", {})])).splitlines()[0]
    assert first.startswith("decision: NO-GO") and "stop needs no push failed" in first
    assert f"{d.recommended_stop_ramp:.4g} s (--stop-ramp)" in first
    # a failing amplitude adds the advice to slow down or search with --fastest
    d = replace(d, checks={**d.checks, "amplitude_within_limit": False})
    first = design_text.render(envelope(d.summary(), layers=[("flags", {})])).splitlines()[0]
    assert "final amplitude within the limit" in first and "--fastest" in first
