"""The decision of ``design --fastest`` (and ``--p-spin-max``) agrees with the nominal checks
at the duration it chooses, flown with the stop ramp it designed (issues 22/23).

The band search is replaced here by its known answer for TSS-1R, 25 deg, 1 deg (the top edge
of the highest band with the stop designed; tests/mission/test_fastest.py checks it against an
independent integration with the stop ramp), so that each test runs only the nominal designs
(a few seconds). The independent reference for the abrupt stop is the model notes' impulse:
for the exponential law the rigid tether must give -c~/R (units m_bar Omega L_i) as the reel
stops, a push whatever c~ (notes section 4), so an abrupt stop can never be GO; the answer's
designed ramp removes it.
"""

import json
import math

import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.mission.bands import Band, Fastest

# The answer of the band search for TSS-1R, limit 25 deg, error 1 deg (stop designed).
C_TILDE, T_REEL = 0.5779714668153102, 3443.6847580953217
STOP_RAMP, THETA0 = 469.602986056607, 0.42302246335431526
WORST = 0.4363303334449456  # the window's worst, at its ends: the limit to 2e-6 rad
OMEGA = 1.1568736e-3  # Omega at 300 km, rad/s (test_design.py works it by hand)
R = 10.0
LIMIT, ERROR = math.radians(25.0), math.radians(1.0)
BASE = ["design", "--preset", "tss-1r", "--amplitude-limit", "25deg"]


def _answer() -> Fastest:
    band = Band(c_tilde_low=0.02, c_tilde_high=C_TILDE, t_reel_low=T_REEL,
                t_reel_high=99517.57654429399, worst_amplitude=WORST,
                mid_amplitude=0.17709434919065797, tension_min=0.24520467670176527,
                relative_width=0.9331071761449874, open_low=True)
    return Fastest(c_tilde=C_TILDE, rate=C_TILDE * OMEGA, t_reel=T_REEL, angle_error=ERROR,
                   worst_amplitude=WORST, amplitude_margin=LIMIT - WORST,
                   next_c_tilde=0.5779724433778102, tension_min=0.24520467670176527,
                   evaluations=0, bands=[band], starts=35, stop_ramp=STOP_RAMP,
                   theta0=THETA0)


@pytest.fixture
def known_search(monkeypatch):
    monkeypatch.setattr("tetherdyn.mission.search.fastest", lambda m, err, **kw: _answer())


@pytest.fixture(scope="module")
def designs_once():
    """Each nominal design computed once in this module: the JSON and the text run of one
    command, and :func:`at_duration`, need the same designs, and
    :func:`~tetherdyn.mission.design.design` is deterministic (a frozen Mission in, the
    same Design out; its own checks: tests/mission/test_design.py)."""
    import functools

    from tetherdyn.mission import decision
    from tetherdyn.mission import design as design_module

    once = functools.cache(design_module.design)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(design_module, "design", once)  # the CLI's nominal design
        mp.setattr(decision, "design", once)  # nominal_checks' designs
        yield once


@pytest.fixture(scope="module")
def at_duration(designs_once):
    """``design --duration T --stop-ramp D`` (the answer's T and D, the same angle error):
    the nominal verdict to agree with."""
    res = CliRunner().invoke(cli, [*BASE, "--duration", f"{T_REEL!r}s", "--stop-ramp",
                                   f"{STOP_RAMP!r}s", "--angle-error", "1deg", "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_fastest_decision_agrees_with_the_nominal_checks(known_search, at_duration,
                                                         designs_once):
    # flown with its designed ramp, the answer passes every check (issue 22)
    assert at_duration["go"] is True and at_duration["decision"]["failed"] == []
    assert at_duration["stop_impulse"] == 0.0  # a smooth stop needs no push
    assert at_duration["theta0"] == pytest.approx(THETA0, abs=1e-9)
    res = CliRunner().invoke(cli, [*BASE, "--fastest", "--angle-error", "1deg", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    d = out["decision"]
    assert d["basis"] == "fastest" and d["go"] is True and out["go"] is True
    assert d["failed"] == at_duration["decision"]["failed"] == [] and d["advice"] == ""
    assert out["checks"] == at_duration["checks"]  # the answer's design is rendered
    assert out["t_reel"] == pytest.approx(T_REEL, rel=1e-12)
    assert out["stop_ramp"] == pytest.approx(STOP_RAMP, rel=1e-12)
    nc = out["fastest"]["nominal_checks"]
    assert nc["t_reel"] == pytest.approx(T_REEL, rel=1e-12)
    assert nc["stop_ramp"] == pytest.approx(STOP_RAMP, rel=1e-12)
    assert nc["checks"] == out["checks"] and nc["go"] is True
    for k in ("c_tilde", "t_reel", "worst_amplitude", "tension_min", "bands", "stop_ramp",
              "theta0"):
        assert k in out["fastest"]  # every old key kept, the ramp and start added
    assert out["units"]["fastest.stop_ramp"] == "s"
    from tetherdyn.mission import units
    from tetherdyn.mission.envelope import design_units

    assert units.missing_units(out, design_units()) == []
    text = CliRunner().invoke(cli, [*BASE, "--fastest", "--angle-error", "1deg"])
    assert text.exit_code == 0, text.output
    first = text.stdout.splitlines()[0]
    assert first.startswith("decision: GO, fly the exponential law") and "stop ramp" in first


def test_abrupt_stop_at_the_answer_is_no_go(designs_once):
    # independent: the abrupt exponential stop needs the push -c~/R < 0, so the answer's
    # duration flown with --stop-ramp 0 is NO-GO, whatever else passes
    res = CliRunner().invoke(cli, [*BASE, "--duration", f"{T_REEL!r}s", "--stop-ramp", "0s",
                                   "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert -C_TILDE / R < 0.0 and out["stop_impulse"] < 0.0
    assert out["go"] is False and "no_stop_slack" in out["decision"]["failed"]
    assert out["slack"] is True  # slack means slack everywhere, the stop included
    assert "--stop-ramp auto" in out["decision"]["advice"]


def test_short_stop_ramp_advice_names_the_ramp():
    res = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit",
                                   "10deg", "--stop-ramp", "84s", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    d = out["decision"]
    assert d["go"] is False and set(d["failed"]) <= {
        "no_slack", "tension_above_limit", "window_tension_above_limit",
        "window_covers_angle_error"}  # the default --angle-error applies to the design
    rec = out["recommended_stop_ramp"]
    # sized for the start +- the default angle error (103.9 s), longer than the 84 s flown
    assert 84.0 < rec < 110.0
    assert f"lengthen --stop-ramp to at least {rec:.4g} s" in d["advice"]
    # the ramp is the first advice (the window's own advice may follow)
    assert d["advice"].startswith("lengthen --stop-ramp")


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_fastest_text_reports_the_margin_at_the_edge(known_search):
    res = CliRunner().invoke(cli, [*BASE, "--fastest", "--angle-error", "1deg"])
    assert res.exit_code == 0, res.output
    from tetherdyn.mission.units import format_quantity

    f = _answer()
    note = " ".join(res.stdout.split())
    assert "the fastest feasible point, so it has no margin in the rate" in note
    # the margin at the answer, from the limit given (25 deg) and the worst amplitude
    assert f"worst amplitude is {format_quantity(LIMIT - f.worst_amplitude, 'rad')} below" in note
    assert f"least tension {format_quantity(f.tension_min, 'N')} above it" in note
    assert "not a margin at the answer" in note and "--angle-error" in note
    assert "rate tolerance" not in note
    out = json.loads(CliRunner().invoke(
        cli, [*BASE, "--fastest", "--angle-error", "1deg", "--json"]).stdout)
    # at the edge of feasibility the decision's margins are the error window's (limit 0 N)
    assert out["decision"]["tension_margin"] == pytest.approx(f.tension_min, rel=1e-12)


def test_presets_mark_the_assumed_values():
    from tetherdyn.mission.config import PRESETS

    res = CliRunner().invoke(cli, ["design", "--preset", "list"])
    assert res.exit_code == 0, res.output
    blocks = res.stdout.split("\n\n")
    assert len([b for b in blocks if b.split(":")[0] in PRESETS]) == len(PRESETS)
    for b in blocks:
        if b.split(":")[0] not in PRESETS:
            continue
        rows = {line.split("  ")[0]: line for line in b.splitlines()[3:]}
        # no flight retrieved its tether: L_f and t_r are the example retrieval's
        for label in ("final length L_f", "reel-in time t_r"):
            assert rows[label].endswith("assumed (example retrieval)")
        for label in ("altitude", "end mass a", "end mass b", "initial length L_i"):
            # TSS-1R's tether broke: its length planned, and the one flown (issue 29)
            flown = ": planned; ~19.7 km flown" if (b.startswith("tss-1r") and
                                                     label == "initial length L_i") else ""
            assert rows[label].endswith("flight (source)" + flown), rows[label]
    res = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--stop-ramp", "100s",
                                   "--json"])
    out = json.loads(res.stdout)
    assert sorted(out["inputs"]["preset_assumed"]) == ["duration", "length_final"]
    text = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--stop-ramp", "100s"])
    lines = {line.split("  ")[0]: line for line in text.stdout.splitlines()}
    assert lines["final length L_f"].endswith("preset tss-1r (assumed)")
    assert lines["initial length L_i"].endswith("preset tss-1r (planned; ~19.7 km flown)")
    help_text = " ".join(CliRunner().invoke(cli, ["design", "--help"]).stdout.split())
    assert "A flown mission to start from" not in help_text
    assert "assumed example retrieval" in help_text


def test_design_help_states_defaults_and_required_inputs():
    res = CliRunner().invoke(cli, ["design", "--help"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.stdout.split())

    assert "[default: (exponential, or the --config one)]" in text
    assert "TOML file of the same keys (flags override it) [default: none]" in text
    assert "[default: none, the --angle-error search]" in text
    assert "Give exactly one of --duration and --rate" in text
    assert "Required (or --radius) unless --preset or --config gives it" in text  # altitude
    for what in ("End mass a", "End mass b", "Initial tether length", "Final tether length"):
        block = text.split(what, 1)[1][:80]
        assert "Required unless --preset or --config gives it" in block


def test_long_steps_report_progress_on_stderr_only(known_search, designs_once):
    # the decision test's command with --compare-laws: only the other law's design is new
    # (with --fastest no nominal design of the mission as given is run: the answer's is)
    args = [*BASE, "--compare-laws", "--fastest", "--angle-error", "1deg", "--json"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    json.loads(res.stdout)  # stdout is the JSON alone
    for step in ("fastest: the design at the answer",
                 "compare-laws: the design with the other law"):
        assert step in res.stderr and step not in res.stdout


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_p_spin_decision_agrees_with_the_nominal_checks(monkeypatch, designs_once):
    from tetherdyn.mission.dispersion_result import FastestPSpin

    # a P(spin) answer at the same duration (its search is tested in test_dispersion*.py);
    # it has no ramp of its own, so the answer is flown with the mission's (auto)
    answer = FastestPSpin(c_tilde=C_TILDE, c=C_TILDE * OMEGA, t_reel=T_REEL, p_spin_max=1e-3,
                          samples=4000, p_spin=0.0, p_spin_ci=(0.0, 9.6e-4),
                          next_c_tilde=C_TILDE + 1e-6, rows=10)
    monkeypatch.setattr("tetherdyn.mission.dispersion.fastest_p_spin",
                        lambda *a, **kw: answer)
    res = CliRunner().invoke(cli, [*BASE, "--fastest", "--p-spin-max", "1e-3",
                                   "--sigma-theta", "1deg", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    d = out["decision"]
    assert d["basis"] == "fastest_p_spin" and d["go"] is out["go"] is True
    assert d["failed"] == [] and out["stop_ramp_designed"] is True
    assert out["t_reel"] == pytest.approx(T_REEL, rel=1e-12)
    assert out["fastest"]["nominal_checks"]["checks"] == out["checks"]
    assert "--p-spin-max is deprecated" in res.stderr
    text = CliRunner().invoke(cli, [*BASE, "--fastest", "--p-spin-max", "1e-3",
                                    "--sigma-theta", "1deg"])
    assert text.stdout.startswith("decision: GO, fly"), text.output
